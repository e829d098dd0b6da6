#!/usr/bin/env bash
# The WebAssembly build's JavaScript API (web/marey_api.js) gives the same numbers as the
# native tool: tests/web/sample_test.mjs loads every shared glTF model and BVH file through
# it in Node and compares world matrices and skinned vertices with `marey sample`, solves an
# IK chain, and checks that broken files throw the loader's message.
set -u
marey=$1
shared=$2
here=$(cd "$(dirname "$0")" && pwd)
. "$here/lib.sh"
[ -d "$shared/models" ] && [ -d "$shared/mocap" ] || skip "$shared/models or mocap is absent; this test needs ../shared"
command -v emcc >/dev/null 2>&1 || [ -n "${MAREY_WEB_BUILD:-}" ] ||
    skip "emcc (Debian's emscripten) is not installed: the web build cannot be made"
command -v node >/dev/null 2>&1 || skip "node is not installed: the JavaScript API cannot run"
web=$(bash "$here/../web/build_web.sh") || { echo "FAIL: the web build (make web) failed"; exit 1; }
node "$here/../web/sample_test.mjs" "$web" "$marey" "$shared"
rc=$?
[ $rc -eq 0 ] || echo "FAIL: tests/web/sample_test.mjs exited $rc"
finish $((rc != 0))
