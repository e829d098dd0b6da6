#!/usr/bin/env bash
# marey sample: exit codes, the reference JSON layout, no output file left on failure.
# Usage: bash test_sample.sh /path/to/marey /path/to/shared
set -u
MAREY=$1
SHARED=${2:-}
HERE=$(cd "$(dirname "$0")" && pwd)
SEEDS=$HERE/../fuzz/corpus/gltf
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
fails=0
. "$HERE/lib.sh"
check() {
    local what=$1; shift
    if ! "$@"; then echo "FAIL: $what"; fails=$((fails + 1)); fi
}
no_output() { [ ! -e "$1" ] && [ -z "$(ls "$TMP" | grep '\.tmp')" ]; }

# Usage errors: 2, and no output file.
"$MAREY" sample >/dev/null 2>&1; check "no FILE exits 2" test $? -eq 2
"$MAREY" sample "$SEEDS/animation.gltf" --times 0,x -o "$TMP/a.json" 2>"$TMP/err"
check "bad --times exits 2" test $? -eq 2
check "bad --times leaves no file" no_output "$TMP/a.json"
"$MAREY" sample "$SEEDS/animation.gltf" --loop sometimes 2>/dev/null; check "bad --loop exits 2" test $? -eq 2
"$MAREY" sample "$SEEDS/animation.gltf" --clip 7 -o "$TMP/a.json" 2>"$TMP/err"
check "missing clip exits 2" test $? -eq 2
check "missing clip explained" grep -q "no clip '7'" "$TMP/err"
check "missing clip leaves no file" no_output "$TMP/a.json"
"$MAREY" sample "$SEEDS/animation.gltf" --clip 2>/dev/null; check "--clip without value exits 2" test $? -eq 2

# A broken file: 1, the file and JSON path in the message, no output file.
printf '{"asset":{"version":"2.0"},"nodes":[{"children":[0]}]}' >"$TMP/cycle.gltf"
"$MAREY" sample "$TMP/cycle.gltf" -o "$TMP/c.json" 2>"$TMP/err"; check "broken file exits 1" test $? -eq 1
check "broken file: file and path" grep -q "cycle.gltf: nodes\[0\].children\[0\]: node 0 is its own child" "$TMP/err"
check "broken file leaves no output" no_output "$TMP/c.json"

# Valid: the reference layout.
"$MAREY" sample "$SEEDS/animation.gltf" --times 0,0.5,2 -o "$TMP/s.json"; check "sample exits 0" test $? -eq 0
check "layout: oracle" grep -q '^{"oracle":{"engine":"marey' "$TMP/s.json"
check "layout: clip" grep -q '"clips":\[{"clip":{"index":0,"name":"a","duration":1.25,"gltfName":"a"}' "$TMP/s.json"
check "layout: frames" grep -q '"frames":\[{"t":0,"actionTime":0,"nodes":\[{"index":0,"world":\[' "$TMP/s.json"
check "clamped past the end" grep -q '"t":2,"actionTime":1.25' "$TMP/s.json"
# STEP translation at 0.5 is key 1 (1, 0, 0); the parent (matrix translation (0, 1, 0), scale
# 2 from its CUBICSPLINE key) puts the child at (2, 1, 0).
check "STEP key value" grep -q '"index":1,"world":\[[^]]*,2,1,0,1\],"t":\[1,0,0\]' "$TMP/s.json"
"$MAREY" sample "$SEEDS/animation.gltf" --loop repeat --times 1.5 >"$TMP/r.json"
check "repeat wraps" grep -q '"actionTime":0.25' "$TMP/r.json"
"$MAREY" sample "$SEEDS/animation.gltf" --clip none >"$TMP/n.json"
check "--clip none: no clip, time 0" grep -q '"clip":null,"primitiveInfo":\[\],"frames":\[{"t":0,"actionTime":null' "$TMP/n.json"
"$MAREY" sample "$SEEDS/animation.gltf" --clip a >"$TMP/byname.json"; check "--clip NAME" test $? -eq 0
check "auto times" grep -q '"t":-0.1,' "$TMP/byname.json"
check "auto times: 1.5 end + 1" grep -q '"t":2.875,' "$TMP/byname.json"
"$MAREY" sample "$SEEDS/sparse_morph.gltf" >"$TMP/m.json"
check "unskinned positions with morph weights" grep -q '"positions":\[0,0,0.5,1,0,0,0,1,-0.5\],"weights":\[0.5\]' "$TMP/m.json"
"$MAREY" sample "$SEEDS/sparse_morph.gltf" --no-positions >"$TMP/np.json"
check "--no-positions" grep -q '"primitives":\[\]' "$TMP/np.json"
"$MAREY" sample "$SEEDS/skin.glb" --clip all --normalize-rotations >"$TMP/k.json"; check "GLB with a skin" test $? -eq 0
check "normalizeRotations recorded" grep -q '"normalizeRotations":true' "$TMP/k.json"
check "skinned primitive flagged, with skinned positions" grep -q '"skinned":true,"count":3,"positions":\[' "$TMP/k.json"

if [ -n "$SHARED" ] && [ -d "$SHARED/models" ]; then
    "$MAREY" sample "$SHARED/models/SimpleSkin/SimpleSkin.gltf" --clip all -o "$TMP/ss.json"
    check "SimpleSkin samples" test $? -eq 0
    # The same automatic times as the reference (23 frames).
    n=$(grep -o '"actionTime"' "$TMP/ss.json" | wc -l)
    r=$(grep -o '"actionTime"' "$SHARED/refs/SimpleSkin.json" | wc -l)
    check "auto times match the reference's count ($n vs $r)" test "$n" -eq "$r"
else
    skip_part "../shared is absent; the reference models are not tried"
fi

[ $fails -eq 0 ] && echo "all sample checks passed"
finish "$fails"
