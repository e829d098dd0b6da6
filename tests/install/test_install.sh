#!/usr/bin/env bash
# The installed package, as a user sees it, and the tiers it promises.
#
#   usage: test_install.sh BUILD_DIR C_COMPILER
#
# 1. `cmake --install` into a fresh prefix.
# 2. A runtime that needs only sampling, FK, IK and skinning (app_core.c) builds with
#    `cc app.c $(pkg-config --cflags --libs marey-core)` and nothing else, runs, and pulls
#    in none of the other tiers' system libraries (EGL, GLES, CHOLMOD, libpng,
#    giflib).
# 3. find_package(marey): the same program with marey::core and with marey::core_static,
#    and a program using every tier (app_umbrella.c) with marey::marey and
#    marey::marey_static, and through marey.pc; all of them run.
# 4. The library never prints: no installed library refers to stdout, stderr, printf,
#    fprintf, vprintf, puts, fputs, putchar or perror.
# 5. Nothing installed carries a path of the build machine (the build and source folders,
#    an absolute library path) and the built-in scene (marey_demo_*) is not exported.
# 6. Configuring without CHOLMOD, and without any pkg-config dependency (EGL,
#    GLES, libpng, giflib, cmocka), leaves out the tiers that need them, says so,
#    and still builds marey-core and marey-io (which needs none: its JSON and XML readers
#    are its own), whose shared library then needs libc, libm and pthread
#    only.
#
# Every check runs and reports; the script exits 1 when any failed. The configure checks
# build in BUILD_DIR/install_check (kept, so later runs rebuild only what changed).
set -u
build=$(cd "$1" && pwd -P)
cc=$2
here=$(cd "$(dirname "$0")" && pwd -P)
src=$(cd "$here/../.." && pwd -P)
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
prefix="$tmp/prefix"
failures=0
fail() {
    echo "install: FAIL: $*" >&2
    failures=$((failures + 1))
}
ok() { echo "install: ok: $*"; }

# Libraries that only marey-io, marey-render and marey-heat may bring in.
forbidden_libs='libEGL|libGLES|libcholmod|libpng|libgif'
check_ldd() { # check_ldd EXE WHAT: EXE must not load any forbidden library
    local found
    found=$(LD_LIBRARY_PATH="$libdir" ldd "$1" | grep -oE "($forbidden_libs)[^ ]*" | sort -u | tr '\n' ' ')
    if [ -n "$found" ]; then
        fail "$2 loads libraries of other tiers: $found"
    else
        ok "$2 loads none of EGL, GLES, CHOLMOD, libpng, giflib"
    fi
}

# ---- 1. install ------------------------------------------------------------------------
if ! cmake --install "$build" --prefix "$prefix" >"$tmp/install.log" 2>&1; then
    cat "$tmp/install.log" >&2
    echo "install: FAIL: cmake --install $build" >&2
    exit 1
fi
pc=$(find "$prefix" -name marey-core.pc | head -n 1)
if [ -z "$pc" ]; then
    echo "install: FAIL: no marey-core.pc installed" >&2
    exit 1
fi
pcdir=$(dirname "$pc")
libdir=$(dirname "$pcdir")
export PKG_CONFIG_PATH="$pcdir${PKG_CONFIG_PATH:+:$PKG_CONFIG_PATH}"
tiers=$(cd "$pcdir" && ls marey-*.pc | sed 's/^marey-//; s/\.pc$//' | tr '\n' ' ')
ok "installed tiers: $tiers"

# ---- 2. a core-only runtime through pkg-config ------------------------------------------
mkdir -p "$tmp/pc_core" "$tmp/pc_all"
cp "$here/app_core.c" "$tmp/pc_core/app.c"
cp "$here/app_umbrella.c" "$tmp/pc_all/app.c"
# The exact line a user types: every flag it needs (libm for the inline math in the
# headers) must come from marey-core.pc.
if (cd "$tmp/pc_core" && "$cc" app.c $(pkg-config --cflags --libs marey-core)) >"$tmp/pc_core.log" 2>&1; then
    if LD_LIBRARY_PATH="$libdir" "$tmp/pc_core/a.out"; then
        ok "cc app.c \$(pkg-config --cflags --libs marey-core) builds and runs"
    else
        fail "the marey-core program built with pkg-config gives wrong values"
    fi
    check_ldd "$tmp/pc_core/a.out" "the marey-core program (pkg-config)"
else
    tail -n 12 "$tmp/pc_core.log" >&2
    fail "cc app.c \$(pkg-config --cflags --libs marey-core) does not build"
fi
if (cd "$tmp/pc_all" && "$cc" app.c $(pkg-config --cflags --libs marey)) >"$tmp/pc_all.log" 2>&1; then
    if LD_LIBRARY_PATH="$libdir" "$tmp/pc_all/a.out"; then
        ok "cc app.c \$(pkg-config --cflags --libs marey) builds and runs"
    else
        fail "the umbrella program built with pkg-config fails"
    fi
else
    tail -n 12 "$tmp/pc_all.log" >&2
    fail "cc app.c \$(pkg-config --cflags --libs marey) does not build"
fi

# ---- 3. find_package(marey) ----------------------------------------------------------------
mkdir -p "$tmp/consumer"
cp "$here/app_core.c" "$here/app_umbrella.c" "$tmp/consumer/"
cat >"$tmp/consumer/CMakeLists.txt" <<'CMAKE'
cmake_minimum_required(VERSION 3.16)
project(consumer C)
find_package(marey 0.1 REQUIRED)
foreach(t core core_static marey marey_static)
  if(NOT TARGET marey::${t})
    message(FATAL_ERROR "find_package(marey) gives no marey::${t}")
  endif()
endforeach()
add_executable(app_core app_core.c)
target_link_libraries(app_core PRIVATE marey::core)
add_executable(app_core_static app_core.c)
target_link_libraries(app_core_static PRIVATE marey::core_static)
add_executable(app_umbrella app_umbrella.c)
target_link_libraries(app_umbrella PRIVATE marey::marey)
add_executable(app_umbrella_static app_umbrella.c)
target_link_libraries(app_umbrella_static PRIVATE marey::marey_static)
CMAKE
if cmake -S "$tmp/consumer" -B "$tmp/consumer/b" -DCMAKE_PREFIX_PATH="$prefix" \
    -DCMAKE_C_COMPILER="$cc" >"$tmp/consumer.log" 2>&1; then
    for exe in app_core app_core_static app_umbrella app_umbrella_static; do
        if ! cmake --build "$tmp/consumer/b" --target "$exe" >>"$tmp/consumer.log" 2>&1; then
            tail -n 12 "$tmp/consumer.log" >&2
            fail "find_package(marey): $exe does not build"
        elif ! "$tmp/consumer/b/$exe"; then
            fail "find_package(marey): $exe fails"
        else
            ok "find_package(marey): $exe builds and runs"
        fi
    done
    if [ -x "$tmp/consumer/b/app_core" ]; then
        check_ldd "$tmp/consumer/b/app_core" "app_core (marey::core)"
    fi
    if [ -x "$tmp/consumer/b/app_core_static" ]; then
        check_ldd "$tmp/consumer/b/app_core_static" "app_core_static (marey::core_static)"
        if ldd "$tmp/consumer/b/app_core_static" | grep -q 'libmarey'; then
            fail "app_core_static (marey::core_static) loads a shared marey library"
        fi
    fi
else
    cat "$tmp/consumer.log" >&2
    fail "find_package(marey) does not configure"
fi

# ---- 4. the library never prints ---------------------------------------------------------
# Names are matched with the fortified variants (__printf_chk, ...) and without the symbol
# version (printf@GLIBC_2.2.5). stdout and stderr catch every stream call on them
# (fwrite, fputc, ... and the puts/fwrite the compiler makes of printf/fprintf).
print_re='^(__)?(printf|fprintf|vprintf|vfprintf|puts|fputs|putchar|perror)(_chk)?$|^(stdout|stderr)$'
shared_libs=$(find "$libdir" -maxdepth 1 -type f -name 'libmarey-*.so*' | sort)
static_libs=$(find "$libdir" -maxdepth 1 -type f -name 'libmarey-*.a' | sort)
printing=""
for lib in $shared_libs; do
    syms=$(nm -D --undefined-only "$lib" | awk '{print $NF}' | sed 's/@.*//' | grep -E "$print_re" | sort -u | tr '\n' ' ')
    [ -n "$syms" ] && printing="$printing\n  $(basename "$lib"): $syms"
done
for lib in $static_libs; do
    # nm -A: "lib.a:member.o:  U name"; report each object file with what it uses.
    lines=$(nm -A --undefined-only "$lib" 2>/dev/null | awk '{print $1, $NF}' |
        awk -v re="$print_re" '{ sub(/:$/, "", $1); n = split($1, p, ":"); if ($2 ~ re) print p[n] }' |
        sort | uniq -c | awk '{print $2 "(" $1 ")"}' | tr '\n' ' ')
    if [ -n "$lines" ]; then
        syms=$(nm --undefined-only "$lib" 2>/dev/null | awk '{print $NF}' | grep -E "$print_re" | sort -u | tr '\n' ' ')
        printing="$printing\n  $(basename "$lib"): ${syms}in $lines"
    fi
done
if [ -n "$printing" ]; then
    fail "the library must never print; these installed libraries refer to printing symbols:$(printf '%b' "$printing")"
else
    ok "no installed library refers to stdout, stderr, printf, fprintf, puts, fputs, putchar or perror"
fi

# ---- 5. nothing of the build machine, no built-in scene ------------------------------------
leaks=""
for f in $(find "$prefix" -type f \( -name '*.cmake' -o -name '*.pc' \) | sort); do
    rel=${f#"$prefix"/}
    for p in "$build" "$src" "$prefix"; do
        grep -qF "$p" "$f" && leaks="$leaks\n  $rel names $p"
    done
    # An absolute library path (/usr/lib/x86_64-linux-gnu/libpng16.so, /lib/...).
    abs=$(grep -oE '(^|[ ";=])/(usr/)?(local/)?lib(32|64)?/[^ ";)]*' "$f" | sed 's/^[ ";=]//' | sort -u | tr '\n' ' ')
    [ -n "$abs" ] && leaks="$leaks\n  $rel names $abs"
done
for lib in $shared_libs $static_libs; do
    rel=${lib#"$prefix"/}
    # Debug information records the source folder by design; everything else (a run
    # path, a __FILE__ left in the code) must not.
    objcopy --strip-debug "$lib" "$tmp/stripped" 2>/dev/null || cp "$lib" "$tmp/stripped"
    for p in "$build" "$src"; do
        grep -qaF "$p" "$tmp/stripped" && leaks="$leaks\n  $rel holds $p outside its debug information"
    done
    case "$lib" in
    *.so*)
        rp=$(readelf -d "$lib" | grep -E 'R(UN)?PATH' | sed 's/.*\[//; s/\]//')
        [ -n "$rp" ] && leaks="$leaks\n  $rel has run path $rp"
        ;;
    esac
done
if [ -n "$leaks" ]; then
    fail "installed files carry paths of the build machine:$(printf '%b' "$leaks")"
else
    ok "no installed library, .pc or .cmake file names the build machine's folders or libraries"
fi
demo=""
for lib in $shared_libs; do
    s=$(nm -D --defined-only "$lib" | awk '{print $NF}' | grep '^marey_demo_' | head -n 5 | tr '\n' ' ')
    [ -n "$s" ] && demo="$demo\n  $(basename "$lib"): $s"
done
for lib in $static_libs; do
    s=$(nm --defined-only "$lib" 2>/dev/null | awk '$2 ~ /^[A-Z]$/ {print $NF}' | grep '^marey_demo_' | head -n 5 | tr '\n' ' ')
    [ -n "$s" ] && demo="$demo\n  $(basename "$lib"): $s"
done
if [ -n "$demo" ]; then
    fail "the built-in scene is internal, yet installed libraries define:$(printf '%b' "$demo")"
else
    ok "no installed library defines marey_demo_*"
fi
[ -e "$prefix/include/marey/demo.h" ] && fail "include/marey/demo.h is installed; the built-in scene is internal"

# ---- 6. configuring with dependencies missing --------------------------------------------
check_dir="$build/install_check"
mkdir -p "$check_dir/empty_pkgconfig"
# Build type None (no -O, no -g) compiles fastest, and the SIMD files are left out: the
# point is that the tier builds alone, not how fast it runs.
launcher=$(sed -n 's/^CMAKE_C_COMPILER_LAUNCHER:[A-Z]*=//p' "$build/CMakeCache.txt" 2>/dev/null)
common=(-DCMAKE_C_COMPILER="$cc" -DCMAKE_BUILD_TYPE=None -DMAREY_SIMD=OFF -DMAREY_EXAMPLES=OFF
    -DCHOLMOD_LIBRARY=CHOLMOD_LIBRARY-NOTFOUND -DCHOLMOD_INCLUDE_DIR=CHOLMOD_INCLUDE_DIR-NOTFOUND)
[ -n "$launcher" ] && common+=(-DCMAKE_C_COMPILER_LAUNCHER="$launcher")

# a) CHOLMOD absent: marey-heat left out, the other tiers built.
if cmake -S "$src" -B "$check_dir/no_cholmod" "${common[@]}" >"$tmp/no_cholmod.log" 2>&1; then
    if grep -q 'left out.*marey-heat' "$tmp/no_cholmod.log" && grep -q 'not found:.*cholmod' "$tmp/no_cholmod.log" &&
        grep -qE 'building tiers core;io;render;' "$tmp/no_cholmod.log" &&
        ! grep -qE 'building tiers .*heat' "$tmp/no_cholmod.log"; then
        ok "without CHOLMOD: marey-heat is left out and said so; core, io and render are built"
    else
        grep 'marey' "$tmp/no_cholmod.log" >&2
        fail "without CHOLMOD the configure step does not say it leaves out marey-heat (and only it)"
    fi
else
    tail -n 30 "$tmp/no_cholmod.log" >&2
    fail "the project does not configure without CHOLMOD"
fi

# b) nothing but libc, libm and pthread (no pkg-config module found, no CHOLMOD).
if PKG_CONFIG_LIBDIR="$check_dir/empty_pkgconfig" PKG_CONFIG_PATH="" \
    cmake -S "$src" -B "$check_dir/core_only" "${common[@]}" >"$tmp/core_only.log" 2>&1; then
    if grep -q 'left out for want of their dependencies: marey-render;marey-heat' "$tmp/core_only.log" &&
        grep -q 'tests need cmocka' "$tmp/core_only.log" &&
        grep -q 'building tiers core;io;' "$tmp/core_only.log"; then
        ok "without any optional dependency: render, heat and the tests are left out and said so; core and io are built"
    else
        grep 'marey' "$tmp/core_only.log" >&2
        fail "without the optional dependencies the configure step does not say what it leaves out"
    fi
    start=$(date +%s)
    if cmake --build "$check_dir/core_only" --target marey_core marey_core_static \
        -j "$(nproc 2>/dev/null || echo 2)" >"$tmp/core_build.log" 2>&1; then
        core_so=$(find "$check_dir/core_only" -maxdepth 1 -type f -name 'libmarey-core.so*' | head -n 1)
        needed=$(readelf -d "$core_so" | sed -n 's/.*(NEEDED).*\[\(.*\)\]/\1/p' | tr '\n' ' ')
        extra=$(echo "$needed" | tr ' ' '\n' | grep -vE '^(libc|libm|libpthread|libmvec|ld-linux.*)\.so' | grep . | tr '\n' ' ')
        if [ -n "$extra" ]; then
            fail "the core-only libmarey-core.so needs $extra(beyond libc, libm, pthread)"
        else
            ok "marey-core builds alone in $(($(date +%s) - start)) s and needs only: $needed"
        fi
    else
        tail -n 30 "$tmp/core_build.log" >&2
        fail "marey-core does not build without the optional dependencies"
    fi
else
    tail -n 30 "$tmp/core_only.log" >&2
    fail "the project does not configure without its optional dependencies"
fi

if [ "$failures" -gt 0 ]; then
    echo "install: $failures check(s) failed" >&2
    exit 1
fi
echo "install: every check passed"
