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
#   1e-3 (measured 3.0e-4 on the Fox, 4.7e-4 on CesiumMan). gltfpack resamples the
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

# Broken streams and extension objects in marey's own output, each a named error (the
# JSON path of the property at fault), and the fallback: with the extension only used and
# the uncompressed data in the view's own buffer, a corrupt stream is a warning and the
# file loads from that data. SimpleSkin has no image, so its uncompressed GLB's buffer
# has exactly the layout of the compressed file's fallback buffer.
SS=$SHARED/models/SimpleSkin/SimpleSkin.gltf
if [ -f "$SS" ]; then
    "$MAREY" convert -q "$SS" "$T/ss.glb" --meshopt && "$MAREY" convert -q "$SS" "$T/ss_plain.glb" || fail "convert SimpleSkin"
    python3 - "$T" << 'EOF2'
import base64, json, struct, sys
t = sys.argv[1]
def read(path):
    d = open(path, "rb").read()
    n = struct.unpack("<I", d[12:16])[0]
    return json.loads(d[20:20 + n]), d[28 + n:]
def write(path, j, b):
    js = json.dumps(j).encode()
    js += b" " * (-len(js) % 4)
    b += b"\0" * (-len(b) % 4)
    out = b"glTF" + struct.pack("<II", 2, 28 + len(js) + len(b)) + struct.pack("<I", len(js)) + b"JSON" + js
    out += struct.pack("<I", len(b)) + b"BIN\0" + b
    open(path, "wb").write(out)
j0, b0 = read(t + "/ss.glb")
views = [k for k, v in enumerate(j0["bufferViews"]) if "extensions" in v]
k = views[0]
def case(name, edit, binary=b0):
    j = json.loads(json.dumps(j0))
    e = j["bufferViews"][k]["extensions"]["EXT_meshopt_compression"]
    edit(j, j["bufferViews"][k], e)
    write(f"{t}/bad_{name}.glb", j, binary)
case("stride", lambda j, v, e: v.update(byteStride=e["byteStride"] + 4))
case("count", lambda j, v, e: e.update(count=e["count"] + 1))
case("truncated", lambda j, v, e: e.update(byteLength=e["byteLength"] - 8))
case("range", lambda j, v, e: e.update(byteOffset=len(b0)))
case("mode", lambda j, v, e: e.update(mode="LINES"))
off = j0["bufferViews"][k]["extensions"]["EXT_meshopt_compression"].get("byteOffset", 0)
corrupt = b0[:off] + b"\x00" + b0[off + 1:]
case("header", lambda j, v, e: None, corrupt)
# The fallback: the plain file's accessors laid out as the compressed file's views say
# (the same accessors in the same order; indices widened to the 16 bits the codec takes)
# as buffer 1's data, the extension only used.
jp, bp = read(t + "/ss_plain.glb")
fb = bytearray(j0["buffers"][1]["byteLength"])
for a, ap in zip(j0["accessors"], jp["accessors"]):
    v, vp = j0["bufferViews"][a["bufferView"]], jp["bufferViews"][ap["bufferView"]]
    src = bp[vp.get("byteOffset", 0):vp.get("byteOffset", 0) + vp["byteLength"]]
    if a["componentType"] != ap["componentType"]:  # UNSIGNED_BYTE indices as UNSIGNED_SHORT
        src = b"".join(struct.pack("<H", x) for x in src)
    if v.get("buffer") == 1:
        fb[v.get("byteOffset", 0):v.get("byteOffset", 0) + len(src)] = src
bp = bytes(fb)
def fallback(j, v, e):
    j["extensionsRequired"] = [x for x in j["extensionsRequired"] if x != "EXT_meshopt_compression"]
    if not j["extensionsRequired"]:
        del j["extensionsRequired"]
    f = j["buffers"][1]
    f["uri"] = "data:application/octet-stream;base64," + base64.b64encode(bp).decode()
    del f["extensions"]
case("fallback", fallback, corrupt)
EOF2
    for c in stride:byteStride count:count truncated:"cannot be decoded" range:byteLength mode:mode header:"header byte"; do
        name=${c%%:*} want=${c#*:}
        if "$MAREY" info "$T/bad_$name.glb" > /dev/null 2> "$T/err"; then
            fail "bad_$name.glb loaded"
        elif ! grep -q "EXT_meshopt_compression" "$T/err" || ! grep -q "$want" "$T/err"; then
            fail "bad_$name.glb: the error does not name the extension and '$want': $(cat "$T/err")"
        fi
    done
    "$MAREY" sample -q "$SS" --clip all --times 0,0.5,1,2 -o "$T/ss.json" &&
        "$MAREY" sample "$T/bad_fallback.glb" --clip all --times 0,0.5,1,2 -o "$T/ss_fb.json" 2> "$T/err" &&
        grep -q "fallback data is used" "$T/err" &&
        compare "$T/ss.json" "$T/ss_fb.json" 1e-6 1e-6 "SimpleSkin from its fallback buffer" ||
        fail "SimpleSkin's corrupt stream with the extension only used: not loaded from the fallback ($(cat "$T/err"))"
else
    skip_part "SimpleSkin is absent (the broken-stream and fallback cases)"
fi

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
