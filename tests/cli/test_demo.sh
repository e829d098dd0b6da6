#!/usr/bin/env bash
# marey demo: with no input it writes the film, the chronophotograph and the curve figures,
# prints each path, and exits 0; bad usage exits 2. A tiny, slow-frame-rate film keeps it
# quick. Skips (77) when no EGL/OpenGL ES device can be opened.
# Usage: test_demo.sh /path/to/marey [shared-dir]
set -u
MAREY=${1:?usage: test_demo.sh /path/to/marey}
dir=$(mktemp -d "${TMPDIR:-/tmp}/marey-demo-XXXXXX")
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
. "$(dirname "$0")/lib.sh"

# 1. GIF film, chronophotograph, still and figures; every path printed
out=$("$MAREY" demo -o "$dir/a" --size 96x54 --fps 2 --format gif --still 1 --quiet 2>"$dir/err")
rc=$?
if [ $rc -ne 0 ] && no_device "$dir/err"; then
    skip "no EGL/OpenGL ES device: $(cat "$dir/err")"
fi
[ $rc -eq 0 ] || fail "demo exited $rc: $(cat "$dir/err")"
for f in demo.gif chrono.png still.png curves_interpolation.svg curves_easing.svg; do
    [ -s "$dir/a/$f" ] || fail "no $f written"
    printf '%s\n' "$out" | grep -qx "$dir/a/$f" || fail "$f not printed (printed: $out)"
done
head -c 6 "$dir/a/demo.gif" | grep -q "GIF89a" || fail "demo.gif is not a GIF"
head -c 8 "$dir/a/chrono.png" | grep -q "PNG" || fail "chrono.png is not a PNG"
ls "$dir/a" | grep -q '\.tmp' && fail "a temporary file was left behind"

# 2. the default format: MP4 when ffmpeg runs, else a GIF with a message saying so
out=$("$MAREY" demo -o "$dir/b" --size 64x36 --fps 1 2>"$dir/err") || fail "demo exited $?"
if command -v ffmpeg >/dev/null; then
    [ -s "$dir/b/demo.mp4" ] || fail "ffmpeg is installed but no demo.mp4"
else
    [ -s "$dir/b/demo.gif" ] || fail "no demo.gif without ffmpeg"
    grep -q "ffmpeg" "$dir/err" || fail "no message about ffmpeg: $(cat "$dir/err")"
fi

# 3. bad usage: exit 2 with a message, nothing written
"$MAREY" demo -o "$dir/c" --fps 0 2>"$dir/err"; rc=$?
[ $rc -eq 2 ] || fail "--fps 0 exited $rc"
grep -q "fps" "$dir/err" || fail "no message for --fps 0"
"$MAREY" demo --style chalk 2>/dev/null; [ $? -eq 2 ] || fail "--style chalk not refused"
"$MAREY" demo --size 10 2>/dev/null; [ $? -eq 2 ] || fail "--size 10 not refused"
"$MAREY" demo extra-argument 2>/dev/null; [ $? -eq 2 ] || fail "an extra argument not refused"
[ -e "$dir/c" ] && fail "a bad usage created the output folder"
"$MAREY" demo --help | grep -q "chrono.png" || fail "--help does not list the outputs"
echo "ok"
