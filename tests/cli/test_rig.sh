#!/usr/bin/env bash
# marey rig: a cylinder OBJ written here, rigged to a JSON skeleton and to a BVH one with
# each weights method; outputs checked by loading them back with marey info; errors name
# their file and leave the output as it was. With ../shared: what the input carries besides
# its shape is kept (AnimatedMorphCube's morph targets and tangents, Fox's material,
# texture, sampler and image bytes).
# usage: bash test_rig.sh /path/to/marey [/path/to/shared]
set -u
MAREY=$1
SHARED=${2:-}
HERE=$(cd "$(dirname "$0")" && pwd)
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

. "$(dirname "$0")/lib.sh"
cylinder_obj "$T/arm.obj"

cat > "$T/arm.json" <<'JSON'
{"joints": [
  {"name": "shoulder", "parent": null, "translation": [0, 0.1, 0]},
  {"name": "elbow", "parent": "shoulder", "translation": [0, 0.9, 0]},
  {"name": "wrist", "parent": 1, "translation": [0, 0.9, 0], "rotation": [0, 0, 0, 1]}
]}
JSON

# ---- usage errors ----
expect 0 "help" -- "$MAREY" rig --help
out_has "usage: marey rig"
expect 2 "no arguments" -- "$MAREY" rig
expect 2 "no skeleton" -- "$MAREY" rig "$T/arm.obj" -o "$T/a.glb"
err_has "needs --skeleton"
expect 2 "no output" -- "$MAREY" rig "$T/arm.obj" --skeleton "$T/arm.json"
err_has "needs -o"
expect 2 "bad method" -- "$MAREY" rig "$T/arm.obj" --skeleton "$T/arm.json" --weights harmonic -o "$T/a.glb"
err_has "euclid, heat or geodesic"
expect 2 "bad influences" -- "$MAREY" rig "$T/arm.obj" --skeleton "$T/arm.json" --max-influences 0 -o "$T/a.glb"
expect 2 "bad output format" -- "$MAREY" rig "$T/arm.obj" --skeleton "$T/arm.json" -o "$T/a.fbx"
err_has "must be .glb or .gltf"
[ ! -e "$T/a.glb" ] || fail "an output was written after a usage error"

# ---- each method, OBJ + JSON skeleton ----
for m in euclid heat geodesic; do
    expect 0 "rig $m" -- "$MAREY" rig "$T/arm.obj" --skeleton "$T/arm.json" --weights $m -o "$T/arm_$m.glb"
    err_has "$m weights: 254 vertices"
    expect 0 "info $m" -- "$MAREY" info "$T/arm_$m.glb"
    out_has "skins: 1"
    out_has "3 joints"
    out_has "254 vertices, 4 influences"
done
# .gltf output, 8 influences: two JOINTS/WEIGHTS sets (glTF stores them 4 by 4)
expect 0 "rig gltf k=8" -- "$MAREY" rig "$T/arm.obj" --skeleton "$T/arm.json" --max-influences 8 -q -o "$T/arm.gltf"
[ ! -s "$T/err" ] || fail "-q printed: $(head -c 200 "$T/err")"
expect 0 "info gltf" -- "$MAREY" info "$T/arm.gltf"
out_has "8 influences"
# glTF input (the rig just written) re-rigged
expect 0 "rig glb input" -- "$MAREY" rig "$T/arm_heat.glb" --skeleton "$T/arm.json" -o "$T/again.glb"
expect 0 "info again" -- "$MAREY" info "$T/again.glb"
out_has "254 vertices"

# ---- BVH skeleton with motion: the clip comes along ----
arm_bvh "$T/arm.bvh"
expect 0 "rig bvh" -- "$MAREY" rig "$T/arm.obj" --skeleton "$T/arm.bvh" -o "$T/bvh.glb"
expect 0 "info bvh rig" -- "$MAREY" info "$T/bvh.glb"
out_has "clips: 1"
out_has "3 joints"

# ---- input errors: named, exit 1, the output left as it was ----
echo "keep me" > "$T/keep.glb"
expect 1 "missing mesh" -- "$MAREY" rig "$T/none.obj" --skeleton "$T/arm.json" -o "$T/keep.glb"
err_has "none.obj"
expect 1 "missing skeleton" -- "$MAREY" rig "$T/arm.obj" --skeleton "$T/none.json" -o "$T/keep.glb"
err_has "none.json"
cat > "$T/bad.json" <<'JSON'
{"joints": [{"name": "a"}, {"name": "b", "parent": "c"}]}
JSON
expect 1 "bad parent" -- "$MAREY" rig "$T/arm.obj" --skeleton "$T/bad.json" -o "$T/keep.glb"
err_has "bad.json"
err_has "joints\[1\].parent"
err_has 'no joint named "c"'
echo '{"joints": [{"name": "a", "rotation": [0, 0, 0, 2]}]}' > "$T/badq.json"
expect 1 "bad rotation" -- "$MAREY" rig "$T/arm.obj" --skeleton "$T/badq.json" -o "$T/keep.glb"
err_has "joints\[0\].rotation"
echo '{"joints": [' > "$T/trunc.json"
expect 1 "truncated json" -- "$MAREY" rig "$T/arm.obj" --skeleton "$T/trunc.json" -o "$T/keep.glb"
err_has "trunc.json"
err_has "\(not valid\|invalid\) JSON"
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n' > "$T/badidx.obj"
expect 1 "bad obj" -- "$MAREY" rig "$T/badidx.obj" --skeleton "$T/arm.json" -o "$T/keep.glb"
err_has "badidx.obj"
[ "$(cat "$T/keep.glb")" = "keep me" ] || fail "a failed rig changed the output file"
expect 1 "unwritable output" -- "$MAREY" rig "$T/arm.obj" --skeleton "$T/arm.json" -o "$T/no/such/dir.glb"
err_has "dir.glb"

# ---- what the input carries besides its shape ----
if [ -z "$SHARED" ] || [ ! -d "$SHARED/models" ]; then
    skip_part "../shared is absent (AnimatedMorphCube and Fox)"
elif ! command -v python3 > /dev/null 2>&1; then
    skip_part "python3 is not installed"
else
    # A node turned and scaled by 100: targets and tangents are moved into world space.
    expect 0 "rig morph cube" -- "$MAREY" rig "$SHARED/models/AnimatedMorphCube/AnimatedMorphCube.gltf" \
        --skeleton "$T/arm.json" -q -o "$T/cube.glb"
    python3 - "$T/cube.glb" > "$T/cube.txt" << 'PY' || fail "cube.glb: $(cat "$T/cube.txt")"
import json, struct, sys
raw = open(sys.argv[1], "rb").read()
doc = json.loads(raw[20:20 + struct.unpack_from("<I", raw, 12)[0]])
p = doc["meshes"][0]["primitives"][0]
assert "TANGENT" in p["attributes"] and "NORMAL" in p["attributes"], p["attributes"]
assert [sorted(t) for t in p["targets"]] == [["NORMAL", "POSITION", "TANGENT"]] * 2, p["targets"]
assert doc["meshes"][0]["weights"] == [0, 0], doc["meshes"][0]
m = doc["materials"][p["material"]]
assert m["name"] == "Material" and m["pbrMetallicRoughness"]["roughnessFactor"] == 0.5, m
PY
    # Fox on its own skeleton: the material, texture, sampler and PNG come through as they are.
    expect 0 "rig fox" -- "$MAREY" rig "$SHARED/models/Fox/Fox.glb" --skeleton "$SHARED/models/Fox/Fox.glb" \
        -q -o "$T/fox.glb"
    python3 "$HERE/gltf_images.py" "$SHARED/models/Fox/Fox.glb" > "$T/fox_in.txt"
    python3 "$HERE/gltf_images.py" "$T/fox.glb" > "$T/fox_out.txt" || fail "reading fox.glb's images"
    cmp -s "$T/fox_in.txt" "$T/fox_out.txt" || fail "fox.glb: the image differs: $(cat "$T/fox_out.txt")"
    python3 - "$T/fox.glb" > "$T/fox.txt" << 'PY' || fail "fox.glb: $(cat "$T/fox.txt")"
import json, struct, sys
raw = open(sys.argv[1], "rb").read()
doc = json.loads(raw[20:20 + struct.unpack_from("<I", raw, 12)[0]])
p = doc["meshes"][0]["primitives"][0]
assert "TEXCOORD_0" in p["attributes"], p["attributes"]
m = doc["materials"][p["material"]]
assert m["name"] == "fox_material" and m["pbrMetallicRoughness"]["baseColorTexture"] == {"index": 0}, m
assert doc["textures"] == [{"sampler": 0, "source": 0}], doc["textures"]
assert doc["samplers"] == [{"magFilter": 9729, "minFilter": 9987}], doc["samplers"]
PY
fi

finish "$fails"
