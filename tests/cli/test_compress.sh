#!/usr/bin/env bash
# marey compress and the .mcl readers: exit codes and messages, the printed and JSON
# figures against the file written, the bound checked independently (virtual vertices
# from the world matrices `marey sample` gives for the source and for the .mcl), `marey
# info` and `marey sample` on a .mcl, and `marey convert X.mcl X.glb` keeping its poses.
# usage: bash test_compress.sh /path/to/marey /path/to/shared
set -u
MAREY=$1
SHARED=${2:-}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
. "$(dirname "$0")/lib.sh"
command -v python3 > /dev/null 2>&1 || skip "python3 is not installed (the JSON checks)"

# A small BVH written here: 3 joints and an end site (a fourth joint), 40 frames of a
# swinging arm.
python3 - "$T/arm.bvh" <<'PY'
import math, sys
rows = []
for f in range(40):
    a = 30 * math.sin(f / 6.0)
    rows.append("0 %.4f 0 %.4f 0 0 %.4f %.4f 0 %.4f 0 0" % (1 + 0.1 * math.sin(f / 4.0), a, 0.5 * a, 5, 2 * a))
open(sys.argv[1], "w").write("""HIERARCHY
ROOT hip
{
  OFFSET 0 0 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT knee
  {
    OFFSET 0 -1 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    JOINT ankle
    {
      OFFSET 0 -1 0
      CHANNELS 3 Zrotation Xrotation Yrotation
      End Site
      {
        OFFSET 0 -0.2 0.3
      }
    }
  }
}
MOTION
Frames: 40
Frame Time: 0.0333333
""" + "\n".join(rows) + "\n")
PY

# ---- usage and errors ----
expect 0 "help" -- "$MAREY" compress --help
out_has "usage: marey compress"
expect 2 "no arguments" -- "$MAREY" compress
err_has "missing IN"
expect 2 "no output" -- "$MAREY" compress "$T/arm.bvh"
err_has "missing -o"
expect 2 "not a .mcl output" -- "$MAREY" compress "$T/arm.bvh" -o "$T/arm.fbx"
err_has "must be a .mcl"
expect 2 "zero --error" -- "$MAREY" compress "$T/arm.bvh" -o "$T/x.mcl" --error 0
err_has "error"
expect 2 "negative --distance" -- "$MAREY" compress "$T/arm.bvh" -o "$T/x.mcl" --distance -1
expect 2 "unknown clip" -- "$MAREY" compress "$T/arm.bvh" -o "$T/x.mcl" --clip nosuch
err_has "no clip 'nosuch'"
expect 1 "missing input" -- "$MAREY" compress "$T/none.bvh" -o "$T/x.mcl"
err_has "none.bvh"
expect 1 "unwritable output" -- "$MAREY" compress "$T/arm.bvh" -o "$T/no/such/dir/x.mcl"
err_has "x.mcl"
[ ! -e "$T/x.mcl" ] || fail "an output was written for a failed run"
printf '{"asset":{"version":"2.0"},"nodes":[{"name":"a"}],"scenes":[{"nodes":[0]}],"scene":0}' > "$T/still.gltf"
expect 1 "no clips" -- "$MAREY" compress "$T/still.gltf" -o "$T/x.mcl"
err_has "no clips"

# ---- compressing, and the figures against the file ----
expect 0 "compress" -- "$MAREY" compress "$T/arm.bvh" -o "$T/arm.mcl"
out_has "ratio"
out_has "p99"
head -c 3 "$T/arm.mcl" | grep -q MCL || fail "arm.mcl does not start with MCL"
E=0.001
D=0.05
expect 0 "compress --json" -- "$MAREY" compress "$T/arm.bvh" -o "$T/arm.mcl" --json --error $E --distance $D
cp "$T/out" "$T/stats.json"
python3 - "$T/stats.json" "$T/arm.mcl" $E $D <<'PY' || fail "the JSON figures"
import json, os, sys
s = json.load(open(sys.argv[1]))
c = s["clips"][0]
E, D = float(sys.argv[3]), float(sys.argv[4])
assert c["compressedSize"] == os.path.getsize(sys.argv[2]), (c["compressedSize"], os.path.getsize(sys.argv[2]))
assert c["rawSize"] == 4 * 40 * 40, c["rawSize"]          # 4 joints, 40 frames, 10 float32
assert abs(c["ratio"] - c["rawSize"] / c["compressedSize"]) < 1e-6 * c["ratio"]
assert abs(c["error"] - E) < 1e-7 and abs(c["distance"] - D) < 1e-7
assert c["p99Error"] <= E and c["maxError"] <= 5 * E, (c["p99Error"], c["maxError"])
assert c["joints"] == 4 and c["frames"] == 40
PY

# ---- marey info and marey sample read it ----
expect 0 "info" -- "$MAREY" info "$T/arm.mcl"
out_has "arm.mcl: mcl"
out_has "compressed: "
out_has "nodes: 4"
out_has "clips: 1"
expect 0 "info --json" -- "$MAREY" info --json "$T/arm.mcl"
python3 -c '
import json, sys
j = json.load(open(sys.argv[1]))
assert j["format"] == "mcl" and len(j["nodes"]) == 4 and len(j["clips"]) == 1
assert j["compressed"]["frames"] == 40 and abs(j["compressed"]["error"] - 0.001) < 1e-9
assert [n["name"] for n in j["nodes"]] == ["hip", "knee", "ankle", "ankle/EndSite"]
' "$T/out" || fail "info --json of a .mcl"
printf 'MCL\032garbage' > "$T/bad.mcl"
expect 1 "info on a malformed .mcl" -- "$MAREY" info "$T/bad.mcl"
err_has "bad.mcl"
expect 1 "sample of a malformed .mcl" -- "$MAREY" sample "$T/bad.mcl"

# The bound, measured here: the virtual vertices D along each joint's axes, from the
# world matrices of the source and of the output (nodes matched by name), at every frame
# and midway between. usage: measure SRC.json OUT.json E D
cat > "$T/measure.py" <<'PY'
import json, sys
a, b = json.load(open(sys.argv[1])), json.load(open(sys.argv[2]))
E, D = float(sys.argv[3]), float(sys.argv[4])
names = [n["name"] for n in b["nodes"]]
index = {n["name"]: n["index"] for n in a["nodes"]}
assert len(set(names)) == len(names) and all(x in index for x in names), "nodes do not match"
errs = []
for fa, fb in zip(a["clips"][0]["frames"], b["clips"][0]["frames"]):
    for name, nb in zip(names, fb["nodes"]):
        ma, mb = fa["nodes"][index[name]]["world"], nb["world"]   # column-major
        worst = 0.0
        for k in range(3):   # the vertex at D e_k: column k times D, plus column 3
            d = [(ma[4 * k + r] - mb[4 * k + r]) * D + ma[12 + r] - mb[12 + r] for r in range(3)]
            worst = max(worst, sum(x * x for x in d) ** 0.5)
        errs.append(worst)
assert len(errs) == len(names) * len(a["clips"][0]["frames"]), len(errs)
errs.sort()
p99 = errs[min(len(errs) - 1, int(0.99 * len(errs)))]
# float32 world matrices: 1e-6 of the skeleton's size as slack over the bound.
slack = float(sys.argv[5]) if len(sys.argv) > 5 else 1e-6
assert p99 <= E + slack and errs[-1] <= 5 * E + slack, (p99, errs[-1], E)
print("%s: p99 %.3g E, max %.3g E" % (sys.argv[2].split("/")[-1], p99 / E, errs[-1] / E))
PY
TIMES=$(python3 -c 'print(",".join("%.9g" % (i * 0.0333333 / 2) for i in range(79)))')
expect 0 "sample the source" -- "$MAREY" sample "$T/arm.bvh" --no-positions --times "$TIMES" -o "$T/src.json"
expect 0 "sample the .mcl" -- "$MAREY" sample "$T/arm.mcl" --no-positions --times "$TIMES" -o "$T/mcl.json"
python3 "$T/measure.py" "$T/src.json" "$T/mcl.json" $E $D || fail "the .mcl's error measured from the sampled poses"

# ---- glTF output: the kept samples, within the same bound, valid ----
expect 0 "compress to glb" -- "$MAREY" compress "$T/arm.bvh" -o "$T/arm_c.glb" --error $E --distance $D --json
python3 -c '
import json, os, sys
c = json.load(open(sys.argv[1]))["clips"][0]
assert c["compressedSize"] == os.path.getsize(sys.argv[2]) and 2 <= c["gltfKeys"] <= 40, c
' "$T/out" "$T/arm_c.glb" || fail "the glTF output's figures"
head -c 4 "$T/arm_c.glb" | grep -q glTF || fail "arm_c.glb is not a GLB"
expect 0 "compress to gltf" -- "$MAREY" compress "$T/arm.bvh" -o "$T/arm_c.gltf" --error $E --distance $D
grep -q '"animations"' "$T/arm_c.gltf" || fail "arm_c.gltf has no animation"
expect 0 "sample the glTF output" -- "$MAREY" sample "$T/arm_c.glb" --no-positions --times "$TIMES" -o "$T/glbc.json"
python3 "$T/measure.py" "$T/src.json" "$T/glbc.json" $E $D || fail "the glTF output's error measured from the sampled poses"

# ---- marey convert decompresses it; the poses do not change ----
expect 0 "convert to glb" -- "$MAREY" convert "$T/arm.mcl" "$T/arm.glb"
head -c 4 "$T/arm.glb" | grep -q glTF || fail "arm.glb is not a GLB"
expect 0 "convert to bvh" -- "$MAREY" convert "$T/arm.mcl" "$T/arm2.bvh"
grep -q "^HIERARCHY" "$T/arm2.bvh" || fail "arm2.bvh is not BVH"
norm() { sed -e 's/"args":\[[^]]*\]//' -e 's/"model":"[^"]*"//' "$1"; }
expect 0 "sample the glb" -- "$MAREY" sample "$T/arm.glb" --no-positions --times "$TIMES" -o "$T/glb.json"
norm "$T/mcl.json" > "$T/a.n"
norm "$T/glb.json" > "$T/b.n"
cmp -s "$T/a.n" "$T/b.n" || fail "arm.mcl -> arm.glb: sampled poses differ"
expect 1 "convert a malformed .mcl" -- "$MAREY" convert "$T/bad.mcl" "$T/x.glb"
[ ! -e "$T/x.glb" ] || fail "an output was written for a malformed .mcl"

# ---- the shared models and mocap ----
if [ -z "$SHARED" ] || [ ! -d "$SHARED/models" ] || [ ! -d "$SHARED/mocap" ]; then
    skip_part "../shared is absent; the shared files were not compressed"
    finish "$fails"
fi
# Every clip of Fox (--clip all, by name, by index), and the shared mocap: the bound the
# compressor reports, and the ratio over all the mocap (>= 20:1 against raw).
expect 0 "Fox, every clip" -- "$MAREY" compress -q "$SHARED/models/Fox/Fox.glb" --clip all -o "$T/fox.mcl" --json
cp "$T/out" "$T/fox.json"
for i in 0 1 2; do [ -s "$T/fox.$i.mcl" ] || fail "--clip all wrote no fox.$i.mcl"; done
expect 0 "Fox by name" -- "$MAREY" compress -q "$SHARED/models/Fox/Fox.glb" --clip Walk -o "$T/walk.mcl"
out_has "clip 1 Walk"
cmp -s "$T/walk.mcl" "$T/fox.1.mcl" || fail "--clip Walk and --clip all wrote different bytes"
for f in "$SHARED"/mocap/*.bvh; do
    b=$(basename "$f" .bvh)
    expect 0 "$b" -- "$MAREY" compress -q "$f" -o "$T/$b.mcl" --json
    cp "$T/out" "$T/$b.json"
done
python3 - "$T" <<'PY' || fail "the shared files' figures"
import glob, json, os, sys
raw = packed = 0
for p in glob.glob(os.path.join(sys.argv[1], "*.json")):
    s = json.load(open(p))
    if "clips" not in s or "input" not in s:
        continue
    for c in s["clips"]:
        E = c["error"]
        assert c["p99Error"] <= E, (p, c["name"], c["p99Error"], E)
        assert c["maxError"] <= 5 * E, (p, c["name"], c["maxError"], E)
        if s["input"].endswith(".bvh"):
            raw += c["rawSize"]
            packed += c["compressedSize"]
assert packed and raw / packed >= 20, raw / packed
print("shared mocap: %.2f:1" % (raw / packed))
PY
# Fox's Walk as glTF: fewer keys, the bound measured against the source (Fox's units are
# centimetres at 1/100: float32 world matrices of size ~100 give 1e-5 of slack).
expect 0 "Fox Walk to glb" -- "$MAREY" compress -q "$SHARED/models/Fox/Fox.glb" --clip Walk -o "$T/walk.glb" --json
FE=$(python3 -c 'import json,sys; c=json.load(open(sys.argv[1]))["clips"][0]; assert c["gltfKeys"] < c["frames"], c; print(c["error"], c["distance"])' "$T/out") ||
    fail "Fox Walk's glTF keys are not fewer than its frames"
# Its rotations as normalised int16 where the bound allows, the rest float.
python3 -c 'import json,sys; r=json.load(open(sys.argv[1]))["clips"][0]["gltfRotations"]; assert r["int16"] >= 1, r' "$T/out" ||
    fail "Fox Walk as glTF: no int16 rotations"
WT=$(python3 -c 'print(",".join("%.9g" % (i / 96.0) for i in range(69)))')
expect 0 "sample Fox Walk" -- "$MAREY" sample "$SHARED/models/Fox/Fox.glb" --clip Walk --no-positions --times "$WT" -o "$T/fw_src.json"
expect 0 "sample walk.glb" -- "$MAREY" sample "$T/walk.glb" --no-positions --times "$WT" -o "$T/fw_out.json"
python3 "$T/measure.py" "$T/fw_src.json" "$T/fw_out.json" $FE 1e-5 || fail "Fox Walk as glTF: the error measured"
expect 2 "--float-keys with a .mcl output" -- "$MAREY" compress -q "$SHARED/models/Fox/Fox.glb" --float-keys -o "$T/x.mcl"
err_has "float-keys"
# Smaller than with --float-keys (the same keys, all float32).
expect 0 "Fox Walk to glb, float keys" -- "$MAREY" compress -q "$SHARED/models/Fox/Fox.glb" --clip Walk --float-keys -o "$T/walk_f.glb" --json
python3 -c '
import json, os, sys
c = json.load(open(sys.argv[1]))["clips"][0]
assert "gltfRotations" not in c, c
assert os.path.getsize(sys.argv[2]) < os.path.getsize(sys.argv[3]), (os.path.getsize(sys.argv[2]), os.path.getsize(sys.argv[3]))
print("Fox Walk glb: %d bytes, float keys %d" % (os.path.getsize(sys.argv[2]), os.path.getsize(sys.argv[3])))
' "$T/out" "$T/walk.glb" "$T/walk_f.glb" || fail "Fox Walk: the int16 glb is not smaller than the float one"
# The same for the 120 Hz walk, measured at every third grid frame and midpoint (240 Hz
# times), and for pirouette with a bound loose enough for int8 rotations (0.5 units).
CT=$(python3 -c 'print(",".join("%.9g" % (i / 240.0) for i in range(0, 1046, 3)))')
expect 0 "sample cmu_12_01_walk" -- "$MAREY" sample "$SHARED/mocap/cmu_12_01_walk.bvh" --no-positions --times "$CT" -o "$T/cw_src.json"
expect 0 "cmu_12_01_walk to glb" -- "$MAREY" compress -q "$SHARED/mocap/cmu_12_01_walk.bvh" -o "$T/cw.glb" --json
CE=$(python3 -c 'import json,sys; c=json.load(open(sys.argv[1]))["clips"][0]; assert c["gltfRotations"]["int16"] >= 1, c; print(c["error"], c["distance"])' "$T/out") ||
    fail "cmu_12_01_walk as glTF: no int16 rotations"
expect 0 "cmu_12_01_walk to glb, float keys" -- "$MAREY" compress -q "$SHARED/mocap/cmu_12_01_walk.bvh" --float-keys -o "$T/cw_f.glb"
[ "$(wc -c < "$T/cw.glb")" -lt "$(wc -c < "$T/cw_f.glb")" ] || fail "cmu_12_01_walk: the int16 glb is not smaller"
expect 0 "sample cw.glb" -- "$MAREY" sample "$T/cw.glb" --no-positions --times "$CT" -o "$T/cw_out.json"
python3 "$T/measure.py" "$T/cw_src.json" "$T/cw_out.json" $CE || fail "cmu_12_01_walk as int16 glTF: the error measured"
PT=$(python3 -c 'print(",".join("%.9g" % (i / 240.0) for i in range(0, 1182, 3)))')
expect 0 "sample pirouette" -- "$MAREY" sample "$SHARED/mocap/pirouette.bvh" --no-positions --times "$PT" -o "$T/pi_src.json"
expect 0 "pirouette to glb at 0.5" -- "$MAREY" compress -q "$SHARED/mocap/pirouette.bvh" --error 0.5 -o "$T/pi.glb" --json
PD=$(python3 -c 'import json,sys; c=json.load(open(sys.argv[1]))["clips"][0]; assert c["gltfRotations"]["int8"] >= 1, c; print(c["distance"])' "$T/out") ||
    fail "pirouette at 0.5: no int8 rotations"
expect 0 "sample pi.glb" -- "$MAREY" sample "$T/pi.glb" --no-positions --times "$PT" -o "$T/pi_out.json"
python3 "$T/measure.py" "$T/pi_src.json" "$T/pi_out.json" 0.5 $PD || fail "pirouette as int8 glTF: the error measured"
for f in "$T/fox.1.mcl" "$T/cmu_12_01_walk.mcl"; do
    expect 0 "convert $(basename "$f")" -- "$MAREY" convert -q "$f" "$T/conv.glb"
    expect 0 "sample $(basename "$f")" -- "$MAREY" sample "$f" --no-positions -o "$T/a.json"
    expect 0 "sample its glb" -- "$MAREY" sample "$T/conv.glb" --no-positions -o "$T/b.json"
    norm "$T/a.json" > "$T/a.n"
    norm "$T/b.json" > "$T/b.n"
    cmp -s "$T/a.n" "$T/b.n" || fail "$(basename "$f") -> glb: sampled poses differ"
done

[ "$fails" -eq 0 ] && echo "ok"
finish "$fails"
