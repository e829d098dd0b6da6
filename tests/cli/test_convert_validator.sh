#!/usr/bin/env bash
# What marey convert writes passes the Khronos glTF-Validator with no errors: every shared
# model and mocap file, as .glb and .gltf (mocap also with --bones).
# Needs node and MAREY_GLTF_VALIDATOR = a validate.mjs with the gltf-validator package
# installed beside it (docs/convert.md says how); skips (exit 77) otherwise.
# usage: bash test_convert_validator.sh /path/to/marey /path/to/shared
set -u
MAREY=$1
SHARED=${2:-}
. "$(dirname "$0")/lib.sh"
require_validator
if [ -z "$SHARED" ] || [ ! -d "$SHARED/models" ] || [ ! -d "$SHARED/mocap" ]; then
    skip "../shared is absent (the models and mocap files to convert)"
fi
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
outs=()
for f in "$SHARED"/models/*/*.gltf "$SHARED"/models/*/*.glb "$SHARED"/mocap/*.bvh; do
    [ -f "$f" ] || continue
    b=$(basename "$f")
    for ext in glb gltf; do
        if "$MAREY" convert -q "$f" "$T/$b.$ext"; then outs+=("$T/$b.$ext"); else
            echo "FAIL: convert $b to .$ext"; fails=$((fails + 1)); fi
    done
    case $f in *.bvh)
        if "$MAREY" convert -q --bones "$f" "$T/$b.bones.glb"; then outs+=("$T/$b.bones.glb"); else
            echo "FAIL: convert --bones $b"; fails=$((fails + 1)); fi ;;
    esac
done
[ ${#outs[@]} -gt 0 ] || { echo "FAIL: nothing converted"; exit 1; }
node "$V" "${outs[@]}" || { echo "FAIL: the validator reports errors"; fails=$((fails + 1)); }
[ "$fails" -eq 0 ] || exit 1
echo "ok: ${#outs[@]} files pass the glTF validator"
