#!/usr/bin/env bash
# marey convert: exit codes, error messages, atomic output, and conversions of the
# shared models and mocap files whose sampled poses must not change.
# usage: bash test_convert.sh /path/to/marey /path/to/shared
set -u
MAREY=$1
SHARED=${2:-}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
. "$(dirname "$0")/lib.sh"

# ---- usage and errors (no reference data needed) ----
expect 0 "help" -- "$MAREY" convert --help
grep -q "usage: marey convert" "$T/out" || fail "help text"
expect 2 "no arguments" -- "$MAREY" convert
err_has "needs IN and OUT"
expect 2 "unknown input format" -- "$MAREY" convert a.xyz "$T/b.glb"
err_has "unknown input format"
expect 2 "unknown output format" -- "$MAREY" convert a.bvh "$T/b.fbx"
err_has "unknown output format"
expect 2 "unknown option" -- "$MAREY" convert --frobnicate a.bvh b.glb
err_has "unknown option"
expect 2 "bad --resample-rate" -- "$MAREY" convert --resample-rate -3 a.bvh b.glb
expect 1 "missing input" -- "$MAREY" convert "$T/none.bvh" "$T/x.glb"
err_has "none.bvh"
[ ! -e "$T/x.glb" ] || fail "an output was written for a missing input"

# A small BVH written here: 2 joints, 3 frames.
cat > "$T/arm.bvh" <<'BVH'
HIERARCHY
ROOT hip
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT knee
  {
    OFFSET 0 -1 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 -1 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.5
0 1 0 0 0 0 10 0 0
0 1.5 0 10 0 0 20 0 0
0 1 0 20 0 0 30 5 0
BVH
expect 0 "bvh to glb" -- "$MAREY" convert "$T/arm.bvh" "$T/arm.glb"
head -c 4 "$T/arm.glb" | grep -q glTF || fail "arm.glb is not a GLB"
expect 0 "bvh to gltf with bones" -- "$MAREY" convert "$T/arm.bvh" "$T/arm.gltf" --bones
grep -q '"bones"' "$T/arm.gltf" || fail "--bones added no mesh"
grep -q 'data:application/octet-stream;base64,' "$T/arm.gltf" || fail ".gltf has no embedded buffer"
expect 0 "glb back to bvh" -- "$MAREY" convert "$T/arm.glb" "$T/arm2.bvh"
grep -q "^HIERARCHY" "$T/arm2.bvh" || fail "arm2.bvh is not BVH"

# Atomic output: a failing conversion leaves an existing OUT untouched, with no temporary
# file beside it.
printf 'HIERARCHY\nROOT a\n{\n  OFFSET 0 0\n' > "$T/broken.bvh"
cp "$T/arm.glb" "$T/keep.glb"
expect 1 "broken input" -- "$MAREY" convert "$T/broken.bvh" "$T/keep.glb"
err_has "broken.bvh"
cmp -s "$T/arm.glb" "$T/keep.glb" || fail "a failed conversion changed the existing output"
printf '{"asset":{"version":"2.0"},"nodes":[{"mesh":3}]}' > "$T/bad.gltf"
expect 1 "invalid glTF" -- "$MAREY" convert "$T/bad.gltf" "$T/keep.glb"
cmp -s "$T/arm.glb" "$T/keep.glb" || fail "a failed conversion changed the existing output"
expect 1 "unwritable output" -- "$MAREY" convert "$T/arm.bvh" "$T/no/such/dir/x.glb"
err_has "x.glb"
ls "$T" | grep -q '\.tmp' && fail "a temporary file was left behind"

# ---- the shared models and mocap: the poses `marey sample` gives must not change ----
if [ -z "$SHARED" ] || [ ! -d "$SHARED/models" ] || [ ! -d "$SHARED/mocap" ]; then
    skip_part "../shared is absent; conversions of the shared files not run"
    finish "$fails"
fi
# Sample outputs differ only in the file name they quote.
norm() { sed -e 's/"args":\[[^]]*\]//' -e 's/"model":"[^"]*"//' "$1"; }
same_poses() {
    "$MAREY" sample "$1" --clip all -o "$T/a.json" 2> /dev/null || { fail "sample $1"; return; }
    "$MAREY" sample "$2" --clip all -o "$T/b.json" 2> /dev/null || { fail "sample $2"; return; }
    norm "$T/a.json" > "$T/a.n"
    norm "$T/b.json" > "$T/b.n"
    cmp -s "$T/a.n" "$T/b.n" || fail "$(basename "$1") -> $(basename "$2"): sampled poses differ"
}
for f in "$SHARED"/mocap/*.bvh; do
    b=$(basename "$f" .bvh)
    expect 0 "$b.bvh to glb" -- "$MAREY" convert -q "$f" "$T/$b.glb" && same_poses "$f" "$T/$b.glb"
done
# Models whose data needs no repair come back with the same poses bit for bit (the
# others have weights that do not sum to 1 or textures, repaired or left out with a
# warning).
for m in AnimatedTriangle SimpleMorph InterpolationTest BoxAnimated SimpleSkin \
         AnimatedMorphCube MorphStressTest RiggedSimple Fox; do
    f=$(ls "$SHARED/models/$m/$m".gl* 2> /dev/null | head -1)
    [ -n "$f" ] || { skip_part "../shared/models/$m is absent"; continue; }
    expect 0 "$m to glb" -- "$MAREY" convert -q "$f" "$T/$m.glb" && same_poses "$f" "$T/$m.glb"
    expect 0 "$m to gltf" -- "$MAREY" convert -q "$f" "$T/$m.gltf" && same_poses "$f" "$T/$m.gltf"
done
expect 0 "CesiumMan warns" -- "$MAREY" convert "$SHARED/models/CesiumMan/CesiumMan.glb" "$T/cm.glb"
err_has "renormalised"

[ "$fails" -eq 0 ] && echo "ok"
finish "$fails"
