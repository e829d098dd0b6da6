#!/usr/bin/env bash
# What marey convert --meshopt --quantize writes, read back by three.js: GLTFLoader with
# the MeshoptDecoder three ships (examples/jsm/libs/meshopt_decoder.module.js), in Node,
# sampled by tests/cli/three_meshopt.mjs and compared with marey sample of the original
# (tests/cli/compare_compressed.py): node matrices within 1e-5 (the animation is written
# as it was, the codec is lossless; three's float32 matrices and marey's agree to about
# 1e-6 on the shared models), surfaces within the quantisation's 1e-3 (see
# test_gltf_meshopt.sh). With MAREY_GLTF_VALIDATOR set, the files also pass the Khronos
# validator. three is installed at run time from ../shared/oracle's package.json into a
# temporary folder; skips (77) without node/npm or when npm cannot install it.
# usage: bash test_gltf_meshopt_three.sh /path/to/marey /path/to/shared
set -u
MAREY=$1
SHARED=${2:-}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/lib.sh"
[ -n "$SHARED" ] && [ -f "$SHARED/models/Fox/Fox.glb" ] && [ -f "$SHARED/oracle/package.json" ] ||
    skip "../shared is absent (the models and the three.js oracle's package.json)"
command -v python3 > /dev/null || skip "python3 is not installed"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
outs=()
TIMES=0,0.27,0.5,0.93,1.4,2.6
for model in Fox CesiumMan; do
    src=$SHARED/models/$model/$model.glb
    [ -f "$src" ] || continue
    for mode in "--meshopt" "--meshopt --quantize"; do
        out=$T/$model${mode// /}.glb
        # shellcheck disable=SC2086
        "$MAREY" convert -q "$src" "$out" $mode || { echo "FAIL: convert $model $mode"; fails=$((fails + 1)); continue; }
        outs+=("$out")
    done
    "$MAREY" convert -q "$src" "$T/$model-meshopt.gltf" --meshopt || { echo "FAIL: convert $model to .gltf"; fails=$((fails + 1)); }
    outs+=("$T/$model-meshopt.gltf")
done
V=${MAREY_GLTF_VALIDATOR:-}
if [ -z "$V" ] || [ ! -f "$V" ] || ! command -v node > /dev/null 2>&1; then
    skip_part "MAREY_GLTF_VALIDATOR is not set to a validate.mjs with gltf-validator installed (or no node)"
elif ! node "$V" "${outs[@]}"; then
    echo "FAIL: the validator reports errors"
    fails=$((fails + 1))
else
    echo "ok: ${#outs[@]} files pass the glTF validator"
fi
if ! command -v node > /dev/null 2>&1 || ! command -v npm > /dev/null 2>&1; then
    skip_part "node or npm is not installed (three.js not run)"
    finish $fails
fi
cp "$SHARED/oracle/package.json" "$T/"
[ -f "$SHARED/oracle/package-lock.json" ] && cp "$SHARED/oracle/package-lock.json" "$T/"
if ! (cd "$T" && timeout 300 npm install --no-audit --no-fund --silent > "$T/npm.log" 2>&1); then
    skip_part "npm could not install three (registry unreachable?): $(tail -n 2 "$T/npm.log" | tr '\n' ' ')"
    finish $fails
fi
cp "$HERE/three_meshopt.mjs" "$T/"
for model in Fox CesiumMan; do
    src=$SHARED/models/$model/$model.glb
    [ -f "$src" ] || continue
    "$MAREY" sample -q "$src" --clip all --times $TIMES -o "$T/$model.json" || { echo "FAIL: sample $model"; fails=$((fails + 1)); continue; }
    for v in --meshopt --meshopt--quantize; do
        f=$T/$model$v.glb
        [ -f "$f" ] || continue
        if ! (cd "$T" && node three_meshopt.mjs "$f" $TIMES "$f.three.json"); then
            echo "FAIL: three.js could not load $model$v.glb"; fails=$((fails + 1)); continue
        fi
        case $v in *quantize) hd=1e-3 ;; *) hd=1e-5 ;; esac
        python3 "$HERE/compare_compressed.py" "$T/$model.json" "$f.three.json" 1e-5 $hd \
            "three.js on marey convert $model $v" || fails=$((fails + 1))
    done
done
finish $fails
