#!/usr/bin/env bash
# marey render: frames of a file and of the built-in scene, chronophotographs, the
# formats, cameras from the file, usage errors, and no output left behind on failure.
set -u
marey=$1
shared=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
. "$(dirname "$0")/lib.sh"
is_png() { head -c 8 "$1" | od -An -tx1 | grep -q "89 50 4e 47"; }
is_gif() { head -c 6 "$1" | grep -q "GIF89a"; }

# The built-in scene needs no input.
"$marey" render --size 160x90 --fps 2 --quiet -o "$tmp/scene.gif" 2>"$tmp/err"
rc=$?
if [ $rc -ne 0 ] && no_device "$tmp/err"; then
  skip "no EGL/OpenGL ES device: $(cat "$tmp/err")"
fi
[ $rc -eq 0 ] || fail "built-in scene: exit $rc: $(cat "$tmp/err")"
is_gif "$tmp/scene.gif" || fail "built-in scene: not a GIF"
"$marey" render --chrono 5 --size 160x90 --quiet -o "$tmp/lamp.png" || fail "built-in chronophotograph"
is_png "$tmp/lamp.png" || fail "built-in chronophotograph: not a PNG"

# Usage errors exit 2 and write nothing.
"$marey" render --size 10x10 -o "$tmp/x.gif" 2>/dev/null; [ $? -eq 2 ] || fail "--size 10x10 must exit 2"
"$marey" render --style toon -o "$tmp/x.gif" 2>/dev/null; [ $? -eq 2 ] || fail "--style toon must exit 2"
"$marey" render --chrono 4 -o "$tmp/x.gif" 2>/dev/null; [ $? -eq 2 ] || fail "--chrono to a .gif must exit 2"
"$marey" render --camera az=1,eye=0 -o "$tmp/x.gif" 2>/dev/null; [ $? -eq 2 ] || fail "bad --camera must exit 2"
"$marey" render "$tmp/missing.glb" -o "$tmp/x.gif" 2>"$tmp/err"; [ $? -eq 1 ] || fail "a missing file must exit 1"
grep -q "missing.glb" "$tmp/err" || fail "the message names the file: $(cat "$tmp/err")"
"$marey" render --size 160x90 -o "$tmp/x.xyz" 2>/dev/null; [ $? -ne 0 ] || fail "an unknown output format must fail"
[ ! -e "$tmp/x.gif" ] && [ ! -e "$tmp/x.xyz" ] || fail "an output was left behind by a failed run"
ls "$tmp" | grep -q "tmp" && fail "a temporary file was left behind: $(ls "$tmp")"

# A camera from the file: a triangle seen by a perspective camera whose node slides along
# +X over one second (positions, then the two key times, then the two translations).
buf="data:application/octet-stream;base64,AACAvwAAAAAAAAAAAACAPwAAAAAAAAAAAAAAAAAAwD8AAAAAAAAAAAAAgD8AAAAAAAAAPwAAQEAAAAA/AAAAPwAAQEA="
cat >"$tmp/cam.gltf" <<EOF
{"asset":{"version":"2.0"},"scene":0,"scenes":[{"nodes":[0,1]}],
 "buffers":[{"uri":"$buf","byteLength":68}],
 "bufferViews":[{"buffer":0,"byteLength":36},{"buffer":0,"byteOffset":36,"byteLength":8},
                {"buffer":0,"byteOffset":44,"byteLength":24}],
 "accessors":[{"bufferView":0,"componentType":5126,"count":3,"type":"VEC3","min":[-1,0,0],"max":[1,1.5,0]},
              {"bufferView":1,"componentType":5126,"count":2,"type":"SCALAR","min":[0],"max":[1]},
              {"bufferView":2,"componentType":5126,"count":2,"type":"VEC3"}],
 "meshes":[{"primitives":[{"attributes":{"POSITION":0}}]}],
 "cameras":[{"type":"perspective","perspective":{"yfov":0.7,"znear":0.05}}],
 "nodes":[{"mesh":0},{"name":"cam","camera":0,"translation":[0,0.5,3]}],
 "animations":[{"samplers":[{"input":1,"output":2}],
                "channels":[{"sampler":0,"target":{"node":1,"path":"translation"}}]}]}
EOF
# The same file without its camera.
grep -v '"cameras"' "$tmp/cam.gltf" | sed 's/"camera":0,//' >"$tmp/nocam.gltf"
grep -q camera "$tmp/nocam.gltf" && fail "the camera-less copy still has a camera"
"$marey" render "$tmp/cam.gltf" --camera file --size 160x90 --fps 4 --quiet -o "$tmp/cam.gif" \
  || fail "--camera file"
is_gif "$tmp/cam.gif" || fail "--camera file: not a GIF"
"$marey" render "$tmp/cam.gltf" --camera file:0 --chrono 3 --size 160x90 --quiet -o "$tmp/cam.png" \
  || fail "--camera file:0 --chrono"
is_png "$tmp/cam.png" || fail "--camera file:0: not a PNG"
"$marey" render "$tmp/cam.gltf" --size 160x90 --fps 2 -o "$tmp/auto.gif" 2>"$tmp/err" \
  || fail "a file with a camera, framed automatically"
grep -q "framing automatically" "$tmp/err" || fail "no note about the file's camera: $(cat "$tmp/err")"
"$marey" render "$tmp/cam.gltf" --camera file:5 -o "$tmp/x.gif" 2>"$tmp/err"
[ $? -eq 2 ] || fail "--camera file:5 with one camera must exit 2"
grep -q "file:5: the file has 1 camera" "$tmp/err" || fail "--camera file:5 message: $(cat "$tmp/err")"
"$marey" render "$tmp/nocam.gltf" --camera file -o "$tmp/x.gif" 2>"$tmp/err"
[ $? -eq 2 ] || fail "--camera file without a camera must exit 2"
grep -q "no camera" "$tmp/err" || fail "--camera file without a camera: $(cat "$tmp/err")"
"$marey" render "$tmp/cam.gltf" --camera file:x -o "$tmp/x.gif" 2>/dev/null; [ $? -eq 2 ] || fail "--camera file:x must exit 2"
[ ! -e "$tmp/x.gif" ] || fail "an output was left behind by a camera usage error"

fox="$shared/models/Fox/Fox.glb"
if [ -f "$fox" ]; then
  "$marey" render "$fox" --clip Walk --size 160x90 --quiet -o "$tmp/fox_%03d.png" || fail "Fox frames"
  n=$(ls "$tmp"/fox_*.png | wc -l)
  [ "$n" -ge 20 ] || fail "Fox Walk (0.71 s at 30 fps) gave $n frames"
  "$marey" render "$fox" --clip Run --chrono 4 --size 160x90 --quiet -o "$tmp/foxc.png" || fail "Fox chronophotograph"
  for s in lbs dqs gpu; do
    "$marey" render "$fox" --clip Run --skinning $s --style ink --skeleton --onion 1 --size 160x90 --fps 8 \
      --quiet -o "$tmp/fox_$s.gif" || fail "Fox with --skinning $s"
  done
  "$marey" render "$fox" --clip Nope -o "$tmp/x.gif" 2>/dev/null; [ $? -eq 2 ] || fail "an unknown clip must exit 2"
  "$marey" render "$fox" --trail NoSuchJoint --chrono 3 -o "$tmp/x.png" 2>/dev/null; [ $? -ne 0 ] || fail "an unknown trail joint must fail"
  if ! command -v ffmpeg >/dev/null; then
    "$marey" render "$fox" --size 160x90 -o "$tmp/fox.mp4" 2>"$tmp/err" || fail "MP4 without ffmpeg must fall back"
    grep -q "ffmpeg" "$tmp/err" && [ -f "$tmp/fox.gif" ] || fail "no GIF fallback or no message"
  else
    "$marey" render "$fox" --size 160x90 --quiet -o "$tmp/fox.mp4" || fail "MP4 through ffmpeg"
    [ -s "$tmp/fox.mp4" ] || fail "empty MP4"
  fi
else
  skip_part "$fox is absent; the file cases were not run"
fi
echo "render: ok"
finish 0
