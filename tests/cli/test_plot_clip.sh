#!/usr/bin/env bash
# marey plot on the clips of real assets: SVG and PNG, joint/channel selection, errors.
set -u
marey=$1
shared=$2
model="$shared/models/InterpolationTest/InterpolationTest.gltf"
. "$(dirname "$0")/lib.sh"
[ -f "$model" ] || skip "$model is absent; this test needs ../shared"
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }

"$marey" plot "$model" --clip 4 -o "$tmp/rot.svg" >/dev/null || fail "plot of clip 4"
grep -q "<svg" "$tmp/rot.svg" || fail "no SVG written"
grep -q "rotation" "$tmp/rot.svg" || fail "the legend does not name the rotation channel"
# a clip by name, and a channel filter that matches nothing on that joint
"$marey" plot "$model" --clip "CubicSpline Rotation" -o "$tmp/byname.svg" >/dev/null || fail "clip by name"
"$marey" plot "$model" --clip 4 --channel scale -o "$tmp/none.svg" 2>"$tmp/err" && fail "a missing channel must fail"
grep -q "no scale track" "$tmp/err" || fail "message for a missing channel: $(cat "$tmp/err")"
[ ! -e "$tmp/none.svg" ] || fail "an output file was left behind"
# usage errors exit 2
"$marey" plot "$model" --clip 99 -o "$tmp/x.svg" 2>/dev/null; [ $? -eq 2 ] || fail "a bad clip must exit 2"
"$marey" plot "$model" --joint nosuchjoint -o "$tmp/x.svg" 2>/dev/null; [ $? -eq 2 ] || fail "a bad joint must exit 2"
"$marey" plot "$model" --channel velocity 2>/dev/null; [ $? -eq 2 ] || fail "a bad channel must exit 2"
# a PNG through rsvg-convert when it is installed
if command -v rsvg-convert >/dev/null; then
  "$marey" plot "$model" --clip 4 -o "$tmp/rot.png" >/dev/null || fail "PNG plot"
  head -c 8 "$tmp/rot.png" | od -An -tx1 | grep -q "89 50 4e 47" || fail "not a PNG"
else
  skip_part "rsvg-convert is not installed; PNG plots are not tried"
fi
echo "plot of clips: ok"
finish 0
