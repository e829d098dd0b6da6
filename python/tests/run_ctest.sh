#!/usr/bin/env bash
# ctest's python.pytest: installs the package into a virtual environment in the build
# folder, exactly as a user would (offline, over Debian's numpy), and runs pytest.
#   run_ctest.sh SOURCE_DIR BUILD_DIR MAREY_CLI SHARED_DIR
# Exits 77 (skipped) when no Python with numpy, pytest, venv and the headers is found,
# or when some tests skipped; with MAREY_FORBID_SKIPS=1 either fails instead.
set -uo pipefail
src=$1 build=$2 cli=$3 shared=$4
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
echo "installing marey into $venv with $py"
if ! MAREY_BUILD_DIR=$build MAREY_SOURCE_DIR=$src "$venv/bin/pip" install -q --no-build-isolation \
        --no-index --force-reinstall --no-deps "$stage" >"$build/python/pip.log" 2>&1; then
    cat "$build/python/pip.log"
    echo "FAIL: pip install"
    exit 1
fi
cd "$build/python" || exit 1
MAREY_PYTEST_CTEST=1 MAREY_BUILD_DIR=$build MAREY_CLI=$cli MAREY_SHARED=$shared \
    "$venv/bin/python" -m pytest -q -rs -p no:cacheprovider "$src/python/tests"
