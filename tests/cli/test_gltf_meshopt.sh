#!/usr/bin/env bash
# EXT_meshopt_compression and KHR_mesh_quantization on files made at run time from the
# shared Fox and CesiumMan: by marey convert --meshopt / --quantize, and, when npm can
# install them into a temporary folder, by gltfpack (`-i X -o Y`, and `-cc`) and
# glTF-Transform (`gltf-transform meshopt`, `gltf-transform quantize`). Each copy must
# sample like the original (tests/cli/compare_compressed.py):
#   node world matrices within 1e-5 where the animation is left untouched (marey's own
#   writer keeps it as float, meshopt's attribute codec is lossless; glTF-Transform's
#   quantize leaves animation alone), gltfpack's within its 12-bit rotation keys
#   resampled at 30 Hz (1e-2, measured below);
#   skinned surfaces (symmetric Hausdorff distance over the size) within the
#   quantisation's bound. In the bind pose only the positions count: 14 bits over the
#   box is a step of 1/16383 of its longest side, a rounding error of at most half a step
#   per axis, sqrt(3)/2/16383 = 5.3e-5 of the size: 1e-4. Posed, the weights' 8 bits
#   move a vertex too, by up to 4 x 1/510 of the distance between the places its joints
#   would take it (zero in the bind pose, a few hundredths of the size in a bent limb):
#   1e-3 (measured 3.0e-4 on the Fox, 4.4e-4 on CesiumMan). gltfpack resamples the
#   animation at 30 Hz with 12-bit rotations: 2e-2 for its matrices and 5e-3 for its
#   surfaces (measured 1.2e-2 and 1.8e-3 on the Fox), glTF-Transform's meshopt quantises
#   animation too: 1e-3 (measured 9e-5).
# usage: bash test_gltf_meshopt.sh /path/to/marey /path/to/shared
set -u
MAREY=$1
SHARED=${2:-}
HERE=$(cd "$(dirname "$0")" && pwd)
. "$HERE/lib.sh"
[ -n "$SHARED" ] && [ -f "$SHARED/models/Fox/Fox.glb" ] || skip "../shared is absent (the Fox to compress)"
command -v python3 > /dev/null || skip "python3 is not installed"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

# Extension lists of a GLB, one per line ("used NAME", "required NAME").
exts() {
    python3 - "$1" << 'EOF'
import json, struct, sys
d = open(sys.argv[1], "rb").read()
n = struct.unpack("<I", d[12:16])[0]
j = json.loads(d[20:20 + n])
for k in ("extensionsUsed", "extensionsRequired"):
    for e in j.get(k, []):
        print(k[10:].lower(), e)
EOF
}

# A few times per clip (keys, between keys, past the end) keep the comparison quick.
sample() { "$MAREY" sample -q "$1" --clip all --times 0,0.27,0.5,0.93,1.4,2.6 -o "$2"; }
compare() { python3 "$HERE/compare_compressed.py" "$@"; }

for model in Fox CesiumMan; do
    src=$SHARED/models/$model/$model.glb
    [ -f "$src" ] || { skip_part "$model is absent"; continue; }
    sample "$src" "$T/$model.json" || { fail "sample $model"; continue; }
    "$MAREY" sample -q "$src" --clip none -o "$T/$model.rest.json" || { fail "sample $model --clip none"; continue; }
    # marey's own writer.
    for mode in meshopt quantize "meshopt --quantize"; do
        name=$model.${mode// --/_}
        out=$T/$name.glb
        # shellcheck disable=SC2086
        if ! "$MAREY" convert -q "$src" "$out" --$mode; then fail "convert $model --$mode"; continue; fi
        e=$(exts "$out")
        case $mode in
        meshopt*) echo "$e" | grep -q "required EXT_meshopt_compression" || fail "$name: EXT_meshopt_compression not required: $e" ;;
        esac
        case $mode in
        *quantize) echo "$e" | grep -q "required KHR_mesh_quantization" || fail "$name: KHR_mesh_quantization not required: $e" ;;
        esac
        sample "$out" "$T/$name.json" || { fail "sample $name"; continue; }
        case $mode in *quantize) hd=1e-3 ;; *) hd=1e-5 ;; esac
        compare "$T/$model.json" "$T/$name.json" 1e-5 $hd "marey convert $model --$mode" || fails=$((fails + 1))
        "$MAREY" sample -q "$out" --clip none -o "$T/$name.rest.json" &&
            compare "$T/$model.rest.json" "$T/$name.rest.json" 1e-5 1e-4 "marey convert $model --$mode, bind pose" ||
            fails=$((fails + 1))
    done
    # The compressed file is smaller than the original (meshopt's whole point).
    s0=$(stat -c %s "$src")
    s1=$(stat -c %s "$T/$model.meshopt_quantize.glb" 2> /dev/null || echo 0)
    [ "$s1" -gt 0 ] && [ "$s1" -lt "$s0" ] || fail "$model --meshopt --quantize is $s1 bytes, the original $s0"
    echo "$model: $s0 bytes; --meshopt --quantize $s1 bytes"
done

# gltfpack and glTF-Transform from npm, into the temporary folder.
N=$T/npm
mkdir -p "$N"
if ! command -v npm > /dev/null 2>&1; then
    skip_part "npm is not installed (gltfpack and glTF-Transform files not made)"
elif ! (cd "$N" && timeout 300 npm install --no-audit --no-fund --silent gltfpack @gltf-transform/cli > "$T/npm.log" 2>&1); then
    skip_part "npm could not install gltfpack and @gltf-transform/cli (registry unreachable?): $(tail -n 2 "$T/npm.log" | tr '\n' ' ')"
else
    GP=$N/node_modules/.bin/gltfpack
    GT=$N/node_modules/.bin/gltf-transform
    for model in Fox CesiumMan; do
        src=$SHARED/models/$model/$model.glb
        [ -f "$T/$model.json" ] || continue
        "$GP" -i "$src" -o "$T/$model.gp.glb" > /dev/null || fail "gltfpack $model"
        "$GP" -i "$src" -o "$T/$model.gpcc.glb" -cc > /dev/null || fail "gltfpack -cc $model"
        "$GT" meshopt "$src" "$T/$model.gtm.glb" > /dev/null 2>&1 || fail "gltf-transform meshopt $model"
        "$GT" quantize "$src" "$T/$model.gtq.glb" > /dev/null 2>&1 || fail "gltf-transform quantize $model"
        for v in gp gpcc gtm gtq; do
            f=$T/$model.$v.glb
            [ -f "$f" ] || continue
            sample "$f" "$T/$model.$v.json" || { fail "marey sample $model.$v.glb"; continue; }
            case $v in
            gp*) compare "$T/$model.json" "$T/$model.$v.json" 2e-2 5e-3 "gltfpack $model ($v)" || fails=$((fails + 1)) ;;
            gtm) compare "$T/$model.json" "$T/$model.$v.json" 1e-3 1e-3 "gltf-transform meshopt $model" || fails=$((fails + 1)) ;;
            gtq) compare "$T/$model.json" "$T/$model.$v.json" 1e-5 1e-3 "gltf-transform quantize $model" || fails=$((fails + 1)) ;;
            esac
        done
        exts "$T/$model.gpcc.glb" | grep -q "required EXT_meshopt_compression" ||
            fail "gltfpack -cc $model: no EXT_meshopt_compression (the test would not test it)"
    done
fi
finish $fails
