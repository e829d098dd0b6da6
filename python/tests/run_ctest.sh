#!/usr/bin/env bash
# ctest's python.pytest: installs the package into a virtual environment in the build
# folder, exactly as a user would (offline, over Debian's numpy), and runs pytest.
#   run_ctest.sh SOURCE_DIR BUILD_DIR MAREY_CLI SHARED_DIR [SANITIZE CC]
# With SANITIZE 1 (a -DMAREY_SANITIZE=ON build, whose archives hold ASan/UBSan code) the
# extension is compiled by CC with the same sanitizers and pytest runs with their
# runtimes preloaded (the interpreter itself is not instrumented). Leak checking is off:
# CPython keeps its own allocations at exit; the reference-count and memory test is what
# watches for leaks.
# Exits 77 (skipped) when no Python with numpy, pytest, venv and the headers is found,
# or when some tests skipped; with MAREY_FORBID_SKIPS=1 either fails instead.
set -uo pipefail
src=$1 build=$2 cli=$3 shared=$4 sanitize=${5:-0} cc=${6:-cc}
. "$src/tests/cli/lib.sh"

# The first interpreter that has what the build needs: $MAREY_PYTHON, Debian's, then PATH's.
py=
for cand in "${MAREY_PYTHON:-}" /usr/bin/python3 "$(command -v python3 || true)"; do
    [ -n "$cand" ] && [ -x "$cand" ] || continue
    if "$cand" - <<'PY' 2>/dev/null; then py=$cand; break; fi
import ensurepip, os, sysconfig, numpy, pytest, setuptools, venv
assert os.path.exists(os.path.join(sysconfig.get_paths()["include"], "Python.h"))
PY
done
[ -n "$py" ] || skip "no python3 with numpy, pytest, setuptools, venv and Python.h" \
    "(Debian: python3-dev python3-numpy python3-pytest python3-venv python3-setuptools)"

venv=$build/python/venv
stage=$build/python/src
rm -rf "$stage" && mkdir -p "$stage" || exit 1
# Built from a copy, so that setuptools' build folders stay out of the source tree.
cp -r "$src/python/setup.py" "$src/python/pyproject.toml" "$src/python/marey" "$stage/" || exit 1
if [ ! -x "$venv/bin/python" ]; then
    "$py" -m venv --system-site-packages "$venv" || { echo "FAIL: python3 -m venv"; exit 1; }
fi
preload= build_env=()
if [ "$sanitize" = 1 ]; then
    case "$("$cc" --version 2>/dev/null | head -1)" in
    *clang*) skip "a sanitized build with clang: the preloaded runtime is GCC's libasan here" ;;
    esac
    preload="$("$cc" -print-file-name=libasan.so) $("$cc" -print-file-name=libubsan.so)"
    build_env=(CC="$cc" LDSHARED="$cc -shared"
        MAREY_PY_CFLAGS="-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer"
        MAREY_PY_LDFLAGS="-fsanitize=address,undefined")
fi
echo "installing marey into $venv with $py${preload:+ (sanitized)}"
if ! env "${build_env[@]}" MAREY_BUILD_DIR="$build" MAREY_SOURCE_DIR="$src" \
        "$venv/bin/pip" install -q --no-build-isolation --no-index --force-reinstall --no-deps "$stage" >"$build/python/pip.log" 2>&1; then
    cat "$build/python/pip.log"
    echo "FAIL: pip install"
    exit 1
fi
cd "$build/python" || exit 1
# The interpreter itself does not free everything at exit (interned objects, module
# state), so LeakSanitizer is off for it, last so that it wins over a detect_leaks=1 the
# caller set; the extension's own leaks are caught by the reference-count and memory
# tests, and ASan's other checks stay on.
LD_PRELOAD=$preload ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0 \
MAREY_PYTEST_CTEST=1 MAREY_BUILD_DIR=$build MAREY_CLI=$cli MAREY_SHARED=$shared \
    "$venv/bin/python" -m pytest -q -rs -p no:cacheprovider "$src/python/tests"
