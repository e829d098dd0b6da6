#!/usr/bin/env bash
# What marey retarget writes passes the Khronos glTF-Validator with no errors: a generated
# Unreal-named A-pose character given a generated walk (.glb and .gltf), and, with
# ../shared, the CMU walk on CesiumMan and RiggedFigure (their meshes, skins, materials
# and textures with the new clip) and on a generated Mixamo-named rig.
# Needs node and MAREY_GLTF_VALIDATOR = a validate.mjs with the gltf-validator package
# installed beside it (docs/convert.md says how); skips (exit 77) otherwise.
# usage: bash test_retarget_validator.sh /path/to/marey [shared dir]
set -u
MAREY=$1
SHARED=${2:-}
. "$(dirname "$0")/lib.sh"
HUMANOID="$(dirname "$0")/humanoid.py"
DOCS="$(cd "$(dirname "$0")/../../docs" && pwd)"
require_validator
command -v python3 > /dev/null 2>&1 || skip "python3 is not installed (it writes the test's skeletons)"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
outs=()
run() { # run OUT ARGS...: marey retarget ARGS -o OUT
    local out=$1; shift
    if "$MAREY" retarget -q "$@" -o "$out"; then outs+=("$out"); else echo "FAIL: retarget $* -o $out"; fails=$((fails + 1)); fi
}
python3 "$HUMANOID" "$T/walk.bvh" --names humanik &&
    python3 "$HUMANOID" "$T/unreal.json" --names unreal --pose a --height 1.4 --rolls 7 &&
    "$MAREY" mesh -q body --skeleton "$T/unreal.json" -o "$T/unreal.obj" &&
    "$MAREY" rig -q "$T/unreal.obj" --skeleton "$T/unreal.json" --weights euclid -o "$T/unreal.glb" ||
    { echo "FAIL: building the character"; exit 1; }
run "$T/gen.glb" "$T/walk.bvh" --to "$T/unreal.glb"
run "$T/gen.gltf" "$T/walk.bvh" --to "$T/unreal.glb" --contacts all
if [ -n "$SHARED" ] && [ -f "$SHARED/mocap/cmu_12_01_walk.bvh" ] && [ -d "$SHARED/models/CesiumMan" ]; then
    W="$SHARED/mocap/cmu_12_01_walk.bvh"
    for m in CesiumMan RiggedFigure; do
        run "$T/$m.glb" "$W" --to "$SHARED/models/$m/$m.glb" --map "$DOCS/retarget_cesiumman_map.json"
    done
    "$MAREY" mesh -q body --skeleton "$DOCS/retarget_mixamo.json" -o "$T/mixamo.obj" &&
        "$MAREY" rig -q "$T/mixamo.obj" --skeleton "$DOCS/retarget_mixamo.json" --weights euclid -o "$T/mixamo.glb" ||
        { echo "FAIL: building the Mixamo rig"; fails=$((fails + 1)); }
    run "$T/mixamo_walk.glb" "$W" --to "$T/mixamo.glb"
else
    skip_part "../shared is absent: only the generated characters are validated"
fi
[ ${#outs[@]} -gt 0 ] || { echo "FAIL: nothing written"; exit 1; }
node "$V" "${outs[@]}" || { echo "FAIL: the validator reports errors"; fails=$((fails + 1)); }
[ "$fails" -eq 0 ] && echo "ok: ${#outs[@]} files pass the glTF validator"
finish $fails
