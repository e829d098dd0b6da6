#!/usr/bin/env bash
# Builds (or brings up to date) the WebAssembly build for the web tests and prints its
# folder: $MAREY_WEB_BUILD when set (a build made elsewhere, used as it is), else the
# repository's build-web/ through `make web`. Tests run in parallel share one build-web/,
# so the build holds a lock (build-web/.lock) while it runs. Exits 77 when emcc is absent,
# 1 when the build fails (its log on stderr).
set -u
repo=$(cd "$(dirname "$0")/../.." && pwd)
if [ -n "${MAREY_WEB_BUILD:-}" ]; then
    [ -f "$MAREY_WEB_BUILD/marey.js" ] || { echo "MAREY_WEB_BUILD=$MAREY_WEB_BUILD has no marey.js" >&2; exit 1; }
    echo "$MAREY_WEB_BUILD"
    exit 0
fi
command -v emcc >/dev/null 2>&1 || exit 77
mkdir -p "$repo/build-web"
log=$(mktemp)
if ! flock "$repo/build-web/.lock" make -C "$repo" web >"$log" 2>&1; then
    cat "$log" >&2
    rm -f "$log"
    exit 1
fi
rm -f "$log"
echo "$repo/build-web"
