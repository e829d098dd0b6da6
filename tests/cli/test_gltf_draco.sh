#!/usr/bin/env bash
# KHR_draco_mesh_compression on files made at run time from the shared Fox, CesiumMan and
# AnimatedMorphCube by glTF-Transform (`gltf-transform draco IN OUT`, installed by npm into
# a temporary folder; skipped for real when npm cannot reach its registry). Each copy must
# sample like the original (tests/cli/compare_compressed.py):
#   node world matrices within 1e-5: Draco compresses geometry only, the animation and the
#   inverse bind matrices are copied as they were;
#   skinned (and morphed) surfaces within Draco's quantisation: glTF-Transform's defaults
#   are 14 bits for positions over the bounding box, a step of 1/16383 of the largest
#   side, so at most half a step per axis, sqrt(3)/2/16383 = 5.3e-5 of the size; weights
#   are a generic attribute of 12 bits (steps of 1/4095), which moves a skinned vertex by
#   up to 4 x 1/8190 of the distance between the places its joints take it (nothing in
#   the bind pose, little where neighbouring joints move together); morph targets are not
#   in the Draco stream and keep their floats. 2e-4 x size covers both; the figures
#   printed below are what they come to.
# Then broken copies: a cut stream, flipped bytes, an accessor count that lies and a
# point count that lies in the stream (bit flips in the counts claim more than the memory
# limit allows); each a named error (the JSON path of the
# extension's bufferView or of the accessor), exit status 1, never a crash.
# usage: bash test_gltf_draco.sh /path/to/marey /path/to/shared
set -u
MAREY=$1
SHARED=${2:-}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/lib.sh"
[ -n "$SHARED" ] && [ -f "$SHARED/models/Fox/Fox.glb" ] || skip "../shared is absent (the models to compress)"
command -v python3 > /dev/null || skip "python3 is not installed"
# compare_compressed.py's distances take seconds with numpy and most of an hour without:
# the first Python 3 that has it (a virtual environment's may not; the system's has
# python3-numpy).
PY=python3
for p in python3 /usr/bin/python3; do
    if "$p" -c "import numpy" 2> /dev/null; then
        PY=$p
        break
    fi
done
command -v npm > /dev/null 2>&1 || skip "npm is not installed (glTF-Transform makes the Draco files)"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

N=$T/npm
mkdir -p "$N"
if ! (cd "$N" && timeout 300 npm install --no-audit --no-fund --silent @gltf-transform/cli > "$T/npm.log" 2>&1); then
    skip "npm could not install @gltf-transform/cli (registry unreachable?): $(tail -n 2 "$T/npm.log" | tr '\n' ' ')"
fi
GT=$N/node_modules/.bin/gltf-transform

sample() { "$MAREY" sample -q "$1" --clip all -o "$2"; }

# One Draco file first: a build without libdraco refuses it by name, and this test skips.
"$GT" draco "$SHARED/models/Fox/Fox.glb" "$T/Fox.draco.glb" > "$T/gt.log" 2>&1 || {
    cat "$T/gt.log"
    fail "gltf-transform draco Fox"
    finish $fails
}
if ! "$MAREY" info "$T/Fox.draco.glb" > "$T/info.txt" 2> "$T/info.err"; then
    if grep -q "requires extension KHR_draco_mesh_compression" "$T/info.err"; then
        skip "this marey was built without libdraco (MAREY_DRACO=OFF): $(cat "$T/info.err")"
    fi
    fail "marey info Fox.draco.glb: $(cat "$T/info.err")"
fi

for model in Fox CesiumMan AnimatedMorphCube; do
    src=$(ls "$SHARED/models/$model/$model".gl* 2> /dev/null | head -n 1)
    [ -n "$src" ] || { skip_part "$model is absent"; continue; }
    out=$T/$model.draco.glb
    [ -f "$out" ] || "$GT" draco "$src" "$out" > "$T/gt.log" 2>&1 || { cat "$T/gt.log"; fail "gltf-transform draco $model"; continue; }
    python3 - "$out" << 'EOF' || fail "$model.draco.glb has no Draco primitive (the test would not test it)"
import json, struct, sys
d = open(sys.argv[1], "rb").read()
j = json.loads(d[20:20 + struct.unpack("<I", d[12:16])[0]])
assert "KHR_draco_mesh_compression" in j.get("extensionsRequired", [])
prims = [p for m in j["meshes"] for p in m["primitives"]]
assert all("KHR_draco_mesh_compression" in p.get("extensions", {}) for p in prims)
EOF
    sample "$src" "$T/$model.json" || { fail "sample $model"; continue; }
    sample "$out" "$T/$model.draco.json" || { fail "sample $model.draco.glb"; continue; }
    "$PY" "$HERE/compare_compressed.py" "$T/$model.json" "$T/$model.draco.json" 1e-5 2e-4 \
        "gltf-transform draco $model" || fails=$((fails + 1))
    echo "$model: $(stat -c %s "$src") bytes; Draco $(stat -c %s "$out") bytes"
done

# Broken copies of the Fox's Draco file. mutate.py MODE IN OUT rewrites the GLB.
cat > "$T/mutate.py" << 'EOF'
import json, struct, sys
mode, src, dst = sys.argv[1:4]
d = bytearray(open(src, "rb").read())
n = struct.unpack("<I", d[12:16])[0]
j = json.loads(d[20:20 + n])
bin_at = 20 + n + 8
prim = j["meshes"][0]["primitives"][0]
view = j["bufferViews"][prim["extensions"]["KHR_draco_mesh_compression"]["bufferView"]]
at = bin_at + view.get("byteOffset", 0)
if mode == "cut":  # the stream ends at a third of its length
    view["byteLength"] = view["byteLength"] // 3
elif mode == "flip":  # the bytes after the header inverted
    for k in range(at + 16, at + view["byteLength"]):
        d[k] ^= 0xFF
elif mode == "count":  # the POSITION accessor claims one vertex more
    j["accessors"][prim["attributes"]["POSITION"]]["count"] += 1
elif mode == "magic":
    d[at:at + 5] = b"DRACX"
text = json.dumps(j).encode()
text += b" " * (-len(text) % 4)
body = d[20 + n:]
out = struct.pack("<III", 0x46546C67, 2, 12 + 8 + len(text) + len(body))
out += struct.pack("<II", len(text), 0x4E4F534A) + text + body
open(dst, "wb").write(out)
EOF
for mode in cut flip count magic; do
    python3 "$T/mutate.py" $mode "$T/Fox.draco.glb" "$T/bad_$mode.glb" || { fail "mutate $mode"; continue; }
    "$MAREY" info "$T/bad_$mode.glb" > /dev/null 2> "$T/err.txt"
    rc=$?
    msg=$(cat "$T/err.txt")
    echo "$mode: exit $rc: $msg"
    [ $rc -eq 1 ] || fail "$mode: exit status $rc, expected 1"
    echo "$msg" | grep -q "bad_$mode.glb" || fail "$mode: the message does not name the file"
    case $mode in
    count) want="decodes [0-9]* points" ;;
    magic) want="KHR_draco_mesh_compression.bufferView: Draco: corrupt stream" ;;
    *) want="KHR_draco_mesh_compression.bufferView: Draco: \(corrupt\|truncated\|over the memory limit\)" ;;
    esac
    echo "$msg" | grep -q "$want" || fail "$mode: the message does not say \"$want\""
done
finish $fails
