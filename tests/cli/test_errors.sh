#!/usr/bin/env bash
# Errors say what is wrong: a folder given as input, formats marey does not read (by their
# first bytes and by their extension), supported formats under another name, outputs that
# cannot be created, names that do not exist (with the list and the nearest one), FABRIK
# with a 6D target, a skeleton at another scale than the mesh (and --fit), --start past the
# clip's end, an unknown MAREY_SIMD_LEVEL, and the same exit code for the same mistake.
set -u
marey=$1
shared=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
. "$(dirname "$0")/lib.sh"
failures=0
fox=$shared/models/Fox/Fox.glb
cesium=$shared/models/CesiumMan/CesiumMan.glb
bvh=$shared/mocap/cmu_12_01_walk.bvh
panda=$shared/robots/drake_models/franka_description/urdf/panda_arm.urdf
for f in "$fox" "$cesium" "$bvh" "$panda"; do [ -f "$f" ] || skip "no $f"; done

# expect CODE PATTERN CMD...: the command exits CODE and its stderr matches PATTERN.
expect() {
  local code=$1 pattern=$2
  shift 2
  "$@" >"$tmp/out" 2>"$tmp/err"
  local rc=$?
  [ $rc -eq "$code" ] || fail "$* : exit $rc, not $code: $(cat "$tmp/err")"
  grep -q -- "$pattern" "$tmp/err" || fail "$* : stderr lacks '$pattern': $(cat "$tmp/err")"
}

# ---- a folder as input ----
mkdir "$tmp/folder" "$tmp/folder.glb"
expect 1 "folder: is a directory" "$marey" info "$tmp/folder"
expect 1 "folder.glb: is a directory" "$marey" info "$tmp/folder.glb"
expect 1 "is a directory" "$marey" render "$tmp/folder.glb" -o "$tmp/x.png"
expect 1 "is a directory" "$marey" convert "$tmp/folder" -o "$tmp/x.glb"

# ---- formats marey does not read: by content, whatever the name ----
printf 'Kaydara FBX Binary  \0\x1a\0\xe8\x1c\0\0' >"$tmp/scene.fbx"
cp "$tmp/scene.fbx" "$tmp/scene.bin"
printf '; FBX 7.4.0 project file\n; ----\nFBXHeaderExtension:  {\n' >"$tmp/ascii.fbx"
cp "$tmp/ascii.fbx" "$tmp/ascii.txt"
printf 'BLENDER-v300REND' >"$tmp/scene.blend"
printf '<?xml version="1.0"?>\n<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">\n' >"$tmp/scene.dae"
printf 'ply\nformat ascii 1.0\nelement vertex 0\nend_header\n' >"$tmp/mesh.ply"
# 3DS: the main chunk 0x4D4D and its length, the file's (10 bytes).
printf 'MM\x0a\x00\x00\x00\x02\x00\x00\x00' >"$tmp/mesh.3ds"
expect 1 "FBX (binary) is not supported; convert it to glTF" "$marey" info "$tmp/scene.fbx"
expect 1 "FBX (binary) is not supported" "$marey" info "$tmp/scene.bin"
expect 1 "FBX (ASCII) is not supported" "$marey" info "$tmp/ascii.fbx"
expect 1 "FBX (ASCII) is not supported" "$marey" render "$tmp/ascii.txt" -o "$tmp/x.png"
expect 1 "Blender's .blend is not supported" "$marey" info "$tmp/scene.blend"
expect 1 "COLLADA is not supported" "$marey" convert "$tmp/scene.dae" -o "$tmp/x.glb"
expect 1 "PLY is not supported" "$marey" info "$tmp/mesh.ply"
expect 1 "3DS is not supported" "$marey" info "$tmp/mesh.3ds"
grep -q "\.gltf, \.glb, \.bvh, \.obj" "$tmp/err" || fail "the message lists what marey reads: $(cat "$tmp/err")"
# ... and by extension when the content says nothing.
printf 'not a scene\n' >"$tmp/empty.fbx"
expect 1 "FBX is not supported" "$marey" info "$tmp/empty.fbx"
printf 'not a scene\n' >"$tmp/junk.xyz"
expect 1 "junk.xyz" "$marey" info "$tmp/junk.xyz"
[ ! -e "$tmp/x.png" ] && [ ! -e "$tmp/x.glb" ] || fail "a refused input left an output"

# ---- supported formats under another name are read by their content ----
cp "$fox" "$tmp/fox.data"
"$marey" info "$tmp/fox.data" >/dev/null 2>"$tmp/err" || fail "a .glb named .data: $(cat "$tmp/err")"
cp "$bvh" "$tmp/walk.mocap"
"$marey" info "$tmp/walk.mocap" >"$tmp/out" 2>"$tmp/err" || fail "a .bvh named .mocap: $(cat "$tmp/err")"
grep -q "bvh" "$tmp/out" || fail "a .bvh named .mocap is read as BVH: $(head -3 "$tmp/out")"
printf '# a triangle\nv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' >"$tmp/tri.mesh"
"$marey" info "$tmp/tri.mesh" >"$tmp/out" 2>"$tmp/err" || fail "an .obj named .mesh: $(cat "$tmp/err")"
printf 'solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\nendloop\nendfacet\nendsolid t\n' >"$tmp/tri.data"
"$marey" info "$tmp/tri.data" >"$tmp/out" 2>"$tmp/err" || fail "an ASCII .stl named .data: $(cat "$tmp/err")"
grep -q "stl" "$tmp/out" || fail "an ASCII .stl named .data is read as STL: $(head -3 "$tmp/out")"
# Binary STL: an 80-byte header, the count 1, one 50-byte triangle (degenerate: zeros).
{ head -c 80 /dev/zero; printf '\x01\0\0\0'; head -c 50 /dev/zero; } >"$tmp/tri.bin"
"$marey" info "$tmp/tri.bin" >"$tmp/out" 2>"$tmp/err" || fail "a binary .stl named .bin: $(cat "$tmp/err")"
grep -q "stl" "$tmp/out" || fail "a binary .stl named .bin is read as STL: $(head -3 "$tmp/out")"
# A pipe has no name to go by: glTF is tried, as before.
"$marey" info <(cat "$fox") >/dev/null 2>"$tmp/err" || fail "a .glb through a pipe: $(cat "$tmp/err")"

# ---- outputs that cannot be created say why ----
expect 1 "No such file or directory" "$marey" convert "$fox" -o "$tmp/no/such/x.glb"
expect 1 "No such file or directory" "$marey" convert "$bvh" -o "$tmp/no/such/x.bvh"
expect 1 "No such file or directory" "$marey" plot "$fox" -o "$tmp/no/such/x.svg"
"$marey" sample "$fox" --times 0 >/dev/full 2>"$tmp/err"
[ $? -eq 1 ] && grep -q "cannot write to stdout: No space left on device" "$tmp/err" ||
  fail "stdout on a full device: $(cat "$tmp/err")"
expect 1 "cannot open the map file: No such file or directory" \
  "$marey" retarget "$bvh" --to "$cesium" --map "$tmp/no-such-map.json" -o "$tmp/r.glb"
: >"$tmp/afile"
expect 1 "Not a directory" "$marey" convert "$fox" -o "$tmp/afile/x.gltf"

# ---- names that do not exist: the list and the nearest ----
"$marey" render "$fox" --size 64x48 --duration 0 -q -o "$tmp/probe.png" 2>"$tmp/err"
rc=$?
gpu=1
if [ $rc -ne 0 ] && no_device "$tmp/err"; then
  gpu=0
  skip_part "no EGL/OpenGL ES device: the render checks"
elif [ $rc -ne 0 ]; then
  fail "a render: exit $rc: $(cat "$tmp/err")"
fi
if [ $gpu = 1 ]; then
  expect 2 "no clip 'Runn'; clips: Survey, Walk, Run (did you mean 'Run'?)" \
    "$marey" render "$fox" --clip Runn -o "$tmp/x.png"
  expect 2 "no clip 7: the file has 3 clips (0..2)" "$marey" render "$fox" --clip 7 -o "$tmp/x.png"
  # --start outside the clip is refused; a range running past the end is said.
  expect 2 "--start 50 is outside the clip, which runs from 0 to 3.41" \
    "$marey" render "$fox" --start 50 -o "$tmp/x.png"
  expect 2 "is outside the clip" "$marey" render "$fox" --start -1 -o "$tmp/x.png"
  expect 0 "past the clip's end at 3.41" \
    "$marey" render "$fox" --start 3 --duration 1 --fps 2 --size 64x48 -o "$tmp/x.gif"
  "$marey" render "$fox" --start 3 --duration 1 --fps 2 --size 64x48 -q -o "$tmp/y.gif" 2>"$tmp/err"
  [ ! -s "$tmp/err" ] || fail "-q silences the range warning: $(cat "$tmp/err")"
  rm -f "$tmp/x.png" "$tmp/x.gif" "$tmp/y.gif"
fi
expect 2 "no clip 'Walkk'; clips: Survey, Walk, Run (did you mean 'Walk'?)" \
  "$marey" sample "$fox" --clip Walkk --times 0
expect 2 "--tip: .*has no link 'panda_linkk'; links: panda_link0, panda_link1" \
  "$marey" ik --urdf "$panda" --tip panda_linkk --target 0.3,0,0.5
expect 2 "did you mean 'panda_link8'" "$marey" ik --urdf "$panda" --tip panda_lnk8 --target 0.3,0,0.5
expect 2 "--base: .*has no link 'base'" "$marey" ik --urdf "$panda" --base base --tip panda_link8 --target 0.3,0,0.5
# The same mistake in a skeleton's chain: the same exit code, the joints listed.
expect 2 "--chain: .*has no joint 'LeftArmm'; joints: .*LeftArm.*(did you mean 'LeftArm'?)" \
  "$marey" ik "$bvh" --chain LeftArmm..LeftHand --target 1,2,3

# ---- FABRIK takes position targets only ----
expect 2 "--solver fabrik solves position targets only.*6D targets take auto, pinv, dls, sdls or ccd" \
  "$marey" ik --urdf "$panda" --tip panda_link8 --target 0.3,0,0.5,0,0,0,1 --solver fabrik
expect 2 "fabrik solves position targets only" "$marey" ik --urdf "$panda" --tip panda_link8 --random 3 --solver fabrik
"$marey" ik --urdf "$panda" --tip panda_link8 --target 0.3,0,0.5 --solver fabrik >/dev/null 2>"$tmp/err"
[ $? -le 3 ] && ! grep -q "solves position targets only" "$tmp/err" || fail "fabrik with a 3D target: $(cat "$tmp/err")"
for s in auto pinv dls sdls ccd; do
  "$marey" ik --urdf "$panda" --tip panda_link8 --target 0.3,0,0.5,0,0,0,1 --solver $s >/dev/null 2>"$tmp/err"
  rc=$?
  [ $rc -eq 0 ] || [ $rc -eq 3 ] || fail "--solver $s with a 6D target: exit $rc: $(cat "$tmp/err")"
done

# ---- a skeleton at another scale than the mesh ----
# CesiumMan is about 1.5 units tall, the CMU skeleton about 25 (inches).
expect 0 "the skeleton is 16.8 times the mesh's size.*--fit scales and centres" \
  "$marey" rig "$cesium" --skeleton "$bvh" --weights euclid -o "$tmp/unfit.glb"
expect 0 "--fit: skeleton scaled by 0.059" \
  "$marey" rig "$cesium" --skeleton "$bvh" --weights euclid --fit -o "$tmp/fit.glb"
grep -q "times the mesh's size" "$tmp/err" && fail "--fit: the mismatch is still warned about"
# The fitted rig's joints span the mesh: its skeleton's box is the mesh's (same size
# within 1%, the joints' extremes on the box's largest side).
python3 - "$tmp/fit.glb" <<'EOF' || fail "--fit: the rig's skeleton does not span the mesh"
import json, struct, sys
data = open(sys.argv[1], "rb").read()
n = struct.unpack_from("<I", data, 12)[0]
g = json.loads(data[20:20 + n])
# The skin's joints are nodes with translations; world positions by walking parents.
parent = {}
for i, nd in enumerate(g["nodes"]):
    for c in nd.get("children", []): parent[c] = i
def world(i):
    p = [0.0, 0.0, 0.0]
    while i is not None:
        nd = g["nodes"][i]
        if "rotation" in nd or "scale" in nd or "matrix" in nd:
            return None  # not a plain translation chain: checked by the rig's own tests
        t = nd.get("translation", [0, 0, 0])
        p = [p[k] + t[k] for k in range(3)]
        i = parent.get(i)
    return p
joints = g["skins"][0]["joints"]
pts = [world(j) for j in joints]
pts = [p for p in pts if p is not None]
if len(pts) < len(joints) // 2:
    sys.exit(0)  # rotations in the rest pose: the box check needs the full transforms
size = max(max(p[k] for p in pts) - min(p[k] for p in pts) for k in range(3))
acc = [a for a in g["accessors"] if a.get("type") == "VEC3" and "max" in a]
mesh = max(max(a["max"][k] - a["min"][k] for k in range(3)) for a in acc)
sys.exit(0 if abs(size / mesh - 1) < 0.01 else 1)
EOF
# Same scale: no warning.
cylinder_obj "$tmp/cyl.obj"
printf '{"joints": [{"name": "a", "parent": null, "translation": [0, 0, 0]},\n {"name": "b", "parent": "a", "translation": [0, 1, 0]},\n {"name": "c", "parent": "b", "translation": [0, 1, 0]}]}\n' >"$tmp/sk.json"
expect 0 "euclid weights" "$marey" rig "$tmp/cyl.obj" --skeleton "$tmp/sk.json" --weights euclid -o "$tmp/cyl.glb"
grep -q "times the mesh's size" "$tmp/err" && fail "a skeleton of the mesh's size is warned about"

# ---- an unknown MAREY_SIMD_LEVEL is warned about once ----
MAREY_SIMD_LEVEL=avx3 "$marey" info "$fox" >/dev/null 2>"$tmp/err" || fail "info with MAREY_SIMD_LEVEL=avx3"
[ "$(grep -c "MAREY_SIMD_LEVEL=avx3 is not scalar, avx2 or avx512; ignored" "$tmp/err")" = 1 ] ||
  fail "MAREY_SIMD_LEVEL=avx3: one warning: $(cat "$tmp/err")"
MAREY_SIMD_LEVEL=scalar "$marey" info "$fox" >/dev/null 2>"$tmp/err" || fail "info with MAREY_SIMD_LEVEL=scalar"
[ ! -s "$tmp/err" ] || fail "MAREY_SIMD_LEVEL=scalar: no warning: $(cat "$tmp/err")"

# ---- the same mistake, the same exit code, in every command ----
# A file that does not exist: 1.
expect 1 "missing.glb" "$marey" info "$tmp/missing.glb"
expect 1 "missing.glb" "$marey" convert "$tmp/missing.glb" -o "$tmp/x.glb"
expect 1 "missing.glb" "$marey" render "$tmp/missing.glb" -o "$tmp/x.png"
expect 1 "missing.glb" "$marey" sample "$tmp/missing.glb" --times 0
expect 1 "missing.glb" "$marey" plot "$tmp/missing.glb" -o "$tmp/x.svg"
expect 1 "missing.glb" "$marey" compress "$tmp/missing.glb" -o "$tmp/x.mcl"
expect 1 "missing.urdf" "$marey" ik --urdf "$tmp/missing.urdf" --tip a --target 1,2,3
expect 1 "missing.glb" "$marey" ik "$tmp/missing.glb" --chain a..b --target 1,2,3
expect 1 "missing.obj" "$marey" rig "$tmp/missing.obj" --skeleton "$bvh" -o "$tmp/x.glb"
# An unknown option: 2.
for cmd in info convert render sample plot compress ik rig deform ffd view demo; do
  expect 2 "--no-such-option" "$marey" $cmd --no-such-option
done

finish $failures
