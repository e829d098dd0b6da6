#!/usr/bin/env bash
# marey render with materials: --style unlit draws a glTF's texture (a PNG written here, in
# a data: URI) to the pixel, orthographic cameras from the file frame by their ymag whatever
# their distance, ink fills take the texture's colours, and GPU skinning draws the textured
# CesiumMan as CPU skinning does.
set -u
marey=$1
shared=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; exit 1; }
. "$(dirname "$0")/lib.sh"
px="$(dirname "$0")/pngpixels.py"

# quad.py OUT.gltf CAMERA_Z YMAG: the quad [-1, 1]² at z = 0 with a 2 × 2 NEAREST checker
# (red, green / blue, white; uv (0, 0) at the top-left) as its base colour texture, and an
# orthographic camera on +z at CAMERA_Z looking at it.
cat >"$tmp/quad.py" <<'EOF'
import base64, json, struct, sys, zlib
out, cam_z, ymag = sys.argv[1], float(sys.argv[2]), float(sys.argv[3])
def png(w, h, rows):
    def chunk(kind, body):
        return struct.pack(">I", len(body)) + kind + body + struct.pack(">I", zlib.crc32(kind + body))
    raw = b"".join(b"\0" + bytes(r) for r in rows)
    return (b"\x89PNG\r\n\x1a\n" + chunk(b"IHDR", struct.pack(">IIBBBBB", w, h, 8, 2, 0, 0, 0))
            + chunk(b"IDAT", zlib.compress(raw)) + chunk(b"IEND", b""))
image = png(2, 2, [[255, 0, 0, 0, 255, 0], [0, 0, 255, 255, 255, 255]])
pos = struct.pack("<12f", -1, -1, 0, 1, -1, 0, 1, 1, 0, -1, 1, 0)
uv = struct.pack("<8f", 0, 1, 1, 1, 1, 0, 0, 0)
idx = struct.pack("<6H", 0, 1, 2, 0, 2, 3) + b"\0\0"
buf = pos + uv + idx
uri = lambda mime, data: "data:%s;base64,%s" % (mime, base64.b64encode(data).decode())
gltf = {
    "asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0, 1]}],
    "nodes": [{"mesh": 0}, {"camera": 0, "translation": [0, 0, cam_z]}],
    "cameras": [{"type": "orthographic",
                 "orthographic": {"xmag": ymag, "ymag": ymag, "znear": 0.01, "zfar": 100}}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0, "TEXCOORD_0": 1}, "indices": 2, "material": 0}]}],
    "materials": [{"pbrMetallicRoughness": {"baseColorTexture": {"index": 0}}}],
    "textures": [{"source": 0, "sampler": 0}],
    "samplers": [{"magFilter": 9728, "minFilter": 9728}],
    "images": [{"uri": uri("image/png", image)}],
    "buffers": [{"uri": uri("application/octet-stream", buf), "byteLength": len(buf)}],
    "bufferViews": [{"buffer": 0, "byteLength": 48}, {"buffer": 0, "byteOffset": 48, "byteLength": 32},
                    {"buffer": 0, "byteOffset": 80, "byteLength": 12}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3",
                   "min": [-1, -1, 0], "max": [1, 1, 0]},
                  {"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC2"},
                  {"bufferView": 2, "componentType": 5123, "count": 6, "type": "SCALAR"}]}
open(out, "w").write(json.dumps(gltf))
EOF
# pixel.py PNG X Y: "R G B" of one pixel.
cat >"$tmp/pixel.py" <<EOF
import sys
sys.path.insert(0, "$(dirname "$px")")
import pngpixels
rows = pngpixels.read(sys.argv[1])
print(*rows[int(sys.argv[3])][int(sys.argv[2])][:3])
EOF
pixel() { python3 "$tmp/pixel.py" "$@"; }

python3 "$tmp/quad.py" "$tmp/near.gltf" 3 1 || fail "writing the quad"
"$marey" render "$tmp/near.gltf" --camera file --style unlit --size 64x64 --clip none -o "$tmp/near.png" \
  2>"$tmp/err"
rc=$?
if [ $rc -ne 0 ] && no_device "$tmp/err"; then
  skip "no EGL/OpenGL ES device: $(cat "$tmp/err")"
fi
[ $rc -eq 0 ] || fail "unlit orthographic render: exit $rc: $(cat "$tmp/err")"

# ymag 1: the quad fills the view; each texel covers a 32 × 32 quarter, in its exact colour.
failures=0
check() { # PNG X Y "R G B"
  got=$(pixel "$1" "$2" "$3")
  [ "$got" = "$4" ] || { echo "FAIL: $1 ($2, $3) is ($got), not ($4)"; failures=$((failures + 1)); }
}
check "$tmp/near.png" 8 8 "255 0 0"
check "$tmp/near.png" 56 8 "0 255 0"
check "$tmp/near.png" 8 56 "0 0 255"
check "$tmp/near.png" 56 56 "255 255 255"
check "$tmp/near.png" 31 31 "255 0 0"
check "$tmp/near.png" 32 32 "255 255 255"

# Orthographic: the same picture from 10 units away, and a ymag of 2 halves the quad (it
# covers the middle 32 × 32 pixels; the default background around it).
python3 "$tmp/quad.py" "$tmp/far.gltf" 10 1 || fail "writing the far quad"
"$marey" render "$tmp/far.gltf" --camera file --style unlit --size 64x64 --clip none --quiet -o "$tmp/far.png" \
  || fail "the far camera"
python3 "$px" diff "$tmp/near.png" "$tmp/far.png" >"$tmp/diff" 2>&1 || true
cmp -s "$tmp/near.png" "$tmp/far.png" || fail "an orthographic view changed with the distance: $(cat "$tmp/diff")"
python3 "$tmp/quad.py" "$tmp/wide.gltf" 3 2 || fail "writing the wide quad"
"$marey" render "$tmp/wide.gltf" --camera file --style unlit --size 64x64 --clip none --quiet -o "$tmp/wide.png" \
  || fail "the wide camera"
check "$tmp/wide.png" 20 20 "255 0 0"
check "$tmp/wide.png" 44 44 "255 255 255"
check "$tmp/wide.png" 4 4 "$(pixel "$tmp/wide.png" 60 60)"
bg=$(pixel "$tmp/wide.png" 4 4)
[ "$bg" != "255 0 0" ] && [ "$bg" != "255 255 255" ] || fail "ymag 2: the corner ($bg) is not background"

# Ink fills take the texture's colours: the red quarter is a red tone.
"$marey" render "$tmp/near.gltf" --camera file --style ink --size 64x64 --clip none --quiet -o "$tmp/ink.png" \
  || fail "ink"
read -r r g b <<<"$(pixel "$tmp/ink.png" 12 12)"
[ "$r" -gt 150 ] && [ "$g" -lt 40 ] && [ "$b" -lt 40 ] || fail "ink: the red quarter is ($r $g $b)"

# gpu_like_lbs LABEL LBS.png GPU.png: the GPU-skinned picture is the CPU-skinned one up to
# the rasterisation of the few pixels where float rounding moves an edge: at most 1% of the
# pixels more than 40 levels apart in a channel.
gpu_like_lbs() {
  python3 - "$2" "$3" "$1" <<EOF
import sys
sys.path.insert(0, "$(dirname "$px")")
import pngpixels
a, b = pngpixels.read(sys.argv[1]), pngpixels.read(sys.argv[2])
over = sum(1 for ra, rb in zip(a, b) for pa, pb in zip(ra, rb) if max(abs(x - y) for x, y in zip(pa[:3], pb[:3])) > 40)
total = len(a) * len(a[0])
print("%s: pixels over 40 levels apart: %d of %d" % (sys.argv[3], over, total))
sys.exit(0 if over <= total * 0.01 else 1)
EOF
}

cesium="$shared/models/CesiumMan/CesiumMan.glb"
if [ -f "$cesium" ]; then
  # GPU skinning with the textured material: the picture of CPU skinning (LBS both).
  for s in lbs gpu; do
    "$marey" render "$cesium" --skinning $s --size 160x120 --clip 0 --start 0.5 --duration 0 --quiet \
      -o "$tmp/cesium_$s.png" || fail "CesiumMan --skinning $s"
  done
  gpu_like_lbs "CesiumMan" "$tmp/cesium_lbs.png" "$tmp/cesium_gpu.png" \
    || fail "CesiumMan: GPU skinning differs from LBS"
else
  skip_part "$cesium is absent; the GPU skinning case was not run"
fi
fox="$shared/models/Fox/Fox.glb"
if [ -f "$fox" ]; then
  # Fox has no NORMAL: both paths light its faces flat (as glTF asks), and a range of frames
  # is framed by the bounds of the CPU-skinned poses in both (GPU skinning stops the CPU's
  # vertices from following the pose only after they are taken). Frames 0 to 2 of 0.5 s.
  for s in lbs gpu; do
    "$marey" render "$fox" --clip Run --skinning $s --size 240x135 --fps 4 --start 0 --duration 0.5 \
      --quiet -o "$tmp/fox_$s.%02d.png" || fail "Fox --skinning $s"
  done
  for f in 00 01 02; do
    gpu_like_lbs "Fox frame $f" "$tmp/fox_lbs.$f.png" "$tmp/fox_gpu.$f.png" \
      || fail "Fox frame $f: GPU skinning differs from LBS"
  done
else
  skip_part "$fox is absent; the GPU skinning case without normals was not run"
fi
[ $failures -eq 0 ] || fail "$failures pixel check(s)"
echo "render materials: ok"
finish 0
