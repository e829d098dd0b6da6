#!/usr/bin/env bash
# What marey convert writes from a .mcl (marey compress) passes the Khronos glTF-Validator
# with no errors: every clip of Fox and every shared mocap file, compressed, then
# decompressed to .glb and .gltf; and marey compress -o X.glb / X.gltf directly, whose
# rotations are normalised int16 or int8 where the bound allows.
# Needs node and MAREY_GLTF_VALIDATOR = a validate.mjs with the gltf-validator package
# installed beside it (docs/convert.md says how); skips (exit 77) otherwise.
# usage: bash test_compress_validator.sh /path/to/marey /path/to/shared
set -u
MAREY=$1
SHARED=${2:-}
. "$(dirname "$0")/lib.sh"
require_validator
if [ -z "$SHARED" ] || [ ! -d "$SHARED/models" ] || [ ! -d "$SHARED/mocap" ]; then
    skip "../shared is absent (the models and mocap files to compress)"
fi
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
outs=()
"$MAREY" compress -q "$SHARED/models/Fox/Fox.glb" --clip all -o "$T/fox.mcl" > /dev/null ||
    { echo "FAIL: compress Fox"; fails=$((fails + 1)); }
for f in "$SHARED"/mocap/*.bvh; do
    b=$(basename "$f" .bvh)
    "$MAREY" compress -q "$f" -o "$T/$b.mcl" > /dev/null || { echo "FAIL: compress $b"; fails=$((fails + 1)); }
done
# marey compress straight to glTF: the kept samples as keys.
for ext in glb gltf; do
    if "$MAREY" compress -q "$SHARED/models/Fox/Fox.glb" --clip all -o "$T/direct.$ext" > /dev/null; then
        for i in 0 1 2; do outs+=("$T/direct.$i.$ext"); done
    else echo "FAIL: compress Fox to .$ext"; fails=$((fails + 1)); fi
    f=$SHARED/mocap/cmu_12_01_walk.bvh
    if "$MAREY" compress -q "$f" -o "$T/walk_direct.$ext" > /dev/null; then outs+=("$T/walk_direct.$ext"); else
        echo "FAIL: compress $(basename "$f") to .$ext"; fails=$((fails + 1)); fi
    # A loose bound: int8 rotations beside int16 and float ones.
    f=$SHARED/mocap/pirouette.bvh
    if "$MAREY" compress -q "$f" --error 0.5 -o "$T/pirouette_int8.$ext" > /dev/null; then
        outs+=("$T/pirouette_int8.$ext"); else
        echo "FAIL: compress $(basename "$f") to .$ext"; fails=$((fails + 1)); fi
done
for m in "$T"/*.mcl; do
    for ext in glb gltf; do
        if "$MAREY" convert -q "$m" "$m.$ext"; then outs+=("$m.$ext"); else
            echo "FAIL: convert $(basename "$m") to .$ext"; fails=$((fails + 1)); fi
    done
done
[ ${#outs[@]} -gt 0 ] || { echo "FAIL: nothing converted"; exit 1; }
node "$V" "${outs[@]}" || { echo "FAIL: the validator reports errors"; fails=$((fails + 1)); }
[ "$fails" -eq 0 ] || exit 1
echo "ok: ${#outs[@]} files pass the glTF validator"
