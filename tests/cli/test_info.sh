#!/usr/bin/env bash
# marey info: exit codes, error messages naming the file and the JSON path, text and JSON
# output. Usage: bash test_info.sh /path/to/marey /path/to/shared
set -u
MAREY=$1
SHARED=${2:-}
HERE=$(cd "$(dirname "$0")" && pwd)
SEEDS=$HERE/../fuzz/corpus/gltf
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT
fails=0
. "$HERE/lib.sh"
check() { # description, then a command that must succeed
    local what=$1; shift
    if ! "$@"; then echo "FAIL: $what"; fails=$((fails + 1)); fi
}

# Usage errors exit with 2.
"$MAREY" info >/dev/null 2>"$TMP/err"; check "no FILE exits 2" test $? -eq 2
check "no FILE is explained" grep -q "missing FILE" "$TMP/err"
"$MAREY" info --bogus x.gltf >/dev/null 2>"$TMP/err"; check "unknown option exits 2" test $? -eq 2
"$MAREY" info --help >"$TMP/out"; check "--help exits 0" test $? -eq 0
check "--help shows the usage" grep -q "usage: marey info" "$TMP/out"

# A missing file: exit 1, the file named.
"$MAREY" info "$TMP/nothere.gltf" >/dev/null 2>"$TMP/err"; check "missing file exits 1" test $? -eq 1
check "missing file is named" grep -q "nothere.gltf" "$TMP/err"

# Bad JSON: file:line:column.
printf '{\n "asset": {"version": "2.0"},\n "nodes": [,]\n}\n' >"$TMP/badjson.gltf"
"$MAREY" info "$TMP/badjson.gltf" >/dev/null 2>"$TMP/err"; check "bad JSON exits 1" test $? -eq 1
check "bad JSON gives file:line:column" grep -q "badjson.gltf:3:" "$TMP/err"

# An accessor index out of range: the JSON path.
printf '{"asset":{"version":"2.0"},"meshes":[{"primitives":[{"attributes":{"POSITION":4}}]}]}' >"$TMP/badacc.gltf"
"$MAREY" info "$TMP/badacc.gltf" >/dev/null 2>"$TMP/err"; check "bad accessor exits 1" test $? -eq 1
check "bad accessor names file and path" \
    grep -q "badacc.gltf: meshes\[0\].primitives\[0\].attributes.POSITION: accessors index 4 is out of range" "$TMP/err"

# A truncated GLB.
head -c 100 "$SEEDS/skin.glb" >"$TMP/cut.glb"
"$MAREY" info "$TMP/cut.glb" >/dev/null 2>"$TMP/err"; check "truncated GLB exits 1" test $? -eq 1
check "truncated GLB is said" grep -q "cut.glb: truncated GLB" "$TMP/err"

# Valid files: text and JSON.
"$MAREY" info "$SEEDS/animation.gltf" >"$TMP/out"; check "valid file exits 0" test $? -eq 0
check "nodes listed" grep -q "^nodes: 2" "$TMP/out"
check "clip listed with its modes" grep -q "\[0\] a  1.25 s, 3 channels, STEP LINEAR CUBICSPLINE" "$TMP/out"
"$MAREY" info "$SEEDS/skin.glb" >"$TMP/out"; check "GLB exits 0" test $? -eq 0
check "skin joint count" grep -q "2 joints" "$TMP/out"
check "influences" grep -q "3 vertices, 4 influences" "$TMP/out"
"$MAREY" info "$SEEDS/sparse_morph.gltf" >"$TMP/out"
check "morph targets and warnings" grep -q "1 morph targets" "$TMP/out"
check "unknown extension warned" grep -q "EXT_lights_image_based is not supported" "$TMP/out"
"$MAREY" info --json "$SEEDS/skin.glb" >"$TMP/out.json"; check "--json exits 0" test $? -eq 0
check "--json output" grep -q '"format":"glb"' "$TMP/out.json"
check "--json skins" grep -q '"skins":\[{"index":0,"name":null,"joints":2}\]' "$TMP/out.json"

# The reference models and a BVH file, when ../shared is present.
if [ -n "$SHARED" ] && [ -d "$SHARED/models" ]; then
    "$MAREY" info "$SHARED/models/Fox/Fox.glb" >"$TMP/out"; check "Fox loads" test $? -eq 0
    check "Fox clips" grep -q "^clips: 3" "$TMP/out"
    check "Fox Survey" grep -q "Survey  3.41667 s, 21 channels, LINEAR" "$TMP/out"
    bvh=$(ls "$SHARED"/mocap/*.bvh 2>/dev/null | head -1)
    if [ -n "$bvh" ]; then
        "$MAREY" info "$bvh" >"$TMP/out"; check "BVH loads through info" test $? -eq 0
        check "BVH format" grep -q ": bvh$" "$TMP/out"
    else
        skip_part "no BVH file in ../shared/mocap; info on BVH was not tried"
    fi
else
    skip_part "../shared is absent; the reference models are not tried"
fi

[ $fails -eq 0 ] && echo "all info checks passed"
finish "$fails"
