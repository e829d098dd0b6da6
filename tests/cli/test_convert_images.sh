#!/usr/bin/env bash
# marey convert keeps textures: the shared Fox (a PNG) and CesiumMan (a JPEG), converted to
# .glb and .gltf, hold the same images byte for byte (read back by tests/cli/gltf_images.py,
# a reader of its own), the same textures, samplers and materials, and pass the Khronos
# glTF-Validator when MAREY_GLTF_VALIDATOR is set (that part is skipped otherwise).
# usage: bash test_convert_images.sh /path/to/marey /path/to/shared
set -u
MAREY=$1
SHARED=${2:-}
. "$(dirname "$0")/lib.sh"
HERE=$(cd "$(dirname "$0")" && pwd)
command -v python3 > /dev/null 2>&1 || skip "python3 is not installed"
[ -n "$SHARED" ] && [ -d "$SHARED/models" ] || skip "../shared is absent (Fox and CesiumMan)"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

# The materials, textures and samplers of a file with glTF's defaults filled in (so that a
# default written out or left out compares equal), and each primitive's material and
# texture coordinate / colour attributes.
looks() {
    python3 - "$1" << 'PY'
import json, struct, sys
raw = open(sys.argv[1], "rb").read()
doc = json.loads(raw[20:20 + struct.unpack_from("<I", raw, 12)[0]] if raw[:4] == b"glTF" else raw)
def info(t, extra=None):
    if t is None:
        return None
    r = {"index": t["index"], "texCoord": t.get("texCoord", 0)}
    if extra:
        r[extra] = t.get(extra, 1)
    r["extensions"] = t.get("extensions")
    return r
mats = []
for m in doc.get("materials", []):
    pbr = m.get("pbrMetallicRoughness", {})
    mats.append({"name": m.get("name"), "base": pbr.get("baseColorFactor", [1, 1, 1, 1]),
                 "metallic": pbr.get("metallicFactor", 1), "roughness": pbr.get("roughnessFactor", 1),
                 "baseTex": info(pbr.get("baseColorTexture")),
                 "mrTex": info(pbr.get("metallicRoughnessTexture")),
                 "normal": info(m.get("normalTexture"), "scale"),
                 "occlusion": info(m.get("occlusionTexture"), "strength"),
                 "emissiveTex": info(m.get("emissiveTexture")),
                 "emissive": m.get("emissiveFactor", [0, 0, 0]), "alpha": m.get("alphaMode", "OPAQUE"),
                 "cutoff": m.get("alphaCutoff", 0.5), "double": m.get("doubleSided", False),
                 "extensions": m.get("extensions")})
tex = [{"source": t.get("source"), "sampler": t.get("sampler")} for t in doc.get("textures", [])]
smp = [{"mag": s.get("magFilter"), "min": s.get("minFilter"), "s": s.get("wrapS", 10497),
        "t": s.get("wrapT", 10497)} for s in doc.get("samplers", [])]
# marey keeps factors as 32-bit floats: compare numbers as such (0.58 is written 0.579999983...).
def f32(v):
    if isinstance(v, bool) or v is None or isinstance(v, str):
        return v
    if isinstance(v, (int, float)):
        return struct.unpack("<f", struct.pack("<f", v))[0]
    if isinstance(v, list):
        return [f32(x) for x in v]
    return {k: f32(x) for k, x in v.items()}
print(json.dumps(f32({"materials": mats, "textures": tex, "samplers": smp}), sort_keys=True))
print(json.dumps([[p.get("material"), sorted(k for k in p["attributes"] if k.startswith(("TEXCOORD", "COLOR")))]
                  for m in doc["meshes"] for p in m["primitives"]]))
PY
}

outs=()
for f in Fox/Fox.glb CesiumMan/CesiumMan.glb; do
    in=$SHARED/models/$f
    [ -f "$in" ] || { fail "$in is missing"; continue; }
    python3 "$HERE/gltf_images.py" "$in" > "$T/in.images" || fail "reading the images of $f"
    [ "$(wc -l < "$T/in.images")" -eq 1 ] || fail "$f should hold one image"
    looks "$in" > "$T/in.looks"
    b=$(basename "$f" .glb)
    for ext in glb gltf; do
        out=$T/$b.$ext
        if ! "$MAREY" convert "$in" "$out" 2> "$T/err"; then
            fail "convert $f to .$ext: $(head -c 300 "$T/err")"
            continue
        fi
        outs+=("$out")
        grep -q "not written\|left out" "$T/err" && fail "convert $f to .$ext warned: $(cat "$T/err")"
        python3 "$HERE/gltf_images.py" "$out" > "$T/out.images" || fail "reading the images of $b.$ext"
        cmp -s "$T/in.images" "$T/out.images" ||
            fail "$b.$ext: the images differ: $(cat "$T/in.images") / $(cat "$T/out.images")"
        looks "$out" > "$T/out.looks"
        cmp -s "$T/in.looks" "$T/out.looks" ||
            fail "$b.$ext: materials, textures or samplers differ: $(diff "$T/in.looks" "$T/out.looks")"
    done
done

V=${MAREY_GLTF_VALIDATOR:-}
if [ -z "$V" ] || [ ! -f "$V" ]; then
    skip_part "MAREY_GLTF_VALIDATOR is not set to a validate.mjs with gltf-validator installed"
elif ! command -v node > /dev/null 2>&1; then
    skip_part "node is not installed"
elif [ ${#outs[@]} -gt 0 ]; then
    node "$V" "${outs[@]}" || fail "the validator reports errors"
fi
finish "$fails"
