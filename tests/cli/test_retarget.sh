#!/usr/bin/env bash
# marey retarget with characters the test builds (tests/cli/humanoid.py, marey mesh body,
# marey rig): a HumanIK-named T-pose walk (BVH, and the same rigged as a glTF source) onto
# an Unreal-named A-pose character with other proportions and bone rolls, and onto an
# unnamed one (topology); --print-map, --json, --clip, BVH output; and bad input: no
# humanoid, a map naming missing joints, a source of one frame, a character without a
# skin, each exit 1 with a message saying what is wrong and no output left behind.
# usage: bash test_retarget.sh /path/to/marey [shared dir]
set -u
MAREY=$1
. "$(dirname "$0")/lib.sh"
HUMANOID="$(dirname "$0")/humanoid.py"
command -v python3 > /dev/null 2>&1 || skip "python3 is not installed (it writes the test's skeletons)"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
check() { # check DESCRIPTION COMMAND...
    local what=$1; shift
    if ! "$@" > "$T/check.out" 2>&1; then echo "FAIL: $what"; cat "$T/check.out"; fails=$((fails + 1)); fi
}
character() { # character NAME humanoid.py-options...: a skinned NAME.glb
    local name=$1; shift
    python3 "$HUMANOID" "$T/$name.json" "$@" &&
        "$MAREY" mesh -q body --skeleton "$T/$name.json" -o "$T/$name.obj" &&
        "$MAREY" rig -q "$T/$name.obj" --skeleton "$T/$name.json" --weights euclid -o "$T/$name.glb"
}

python3 "$HUMANOID" "$T/walk.bvh" --names humanik || { echo "FAIL: humanoid.py"; exit 1; }
character unreal --names unreal --pose a --height 1.4 --legs 0.9 --rolls 7 || { echo "FAIL: building a character"; exit 1; }
character anon --names none --pose a --height 1.2 --rolls 11 || { echo "FAIL: building a character"; exit 1; }

# The automatic map, by name.
"$MAREY" retarget "$T/walk.bvh" --to "$T/unreal.glb" --print-map > "$T/map.txt" 2> "$T/err" ||
    { echo "FAIL: --print-map"; cat "$T/err"; fails=$((fails + 1)); }
for pair in "thigh_l <- LeftUpLeg" "calf_r <- RightLeg" "upperarm_l <- LeftArm" "pelvis <- Hips" \
    "spine_02 <- Spine1" "ball_l <- LeftToeBase"; do
    set -- $pair
    grep -Eq "^ +$1 +<- $3 +.*by name" "$T/map.txt" || { echo "FAIL: the map lacks $pair"; fails=$((fails + 1)); }
done
grep -Eq "^ +head_end +\(left out: no humanoid role" "$T/map.txt" || { echo "FAIL: head_end is not left out"; fails=$((fails + 1)); }
grep -q "source names: humanik; target names: unreal" "$T/map.txt" || { echo "FAIL: conventions"; fails=$((fails + 1)); }
[ -e "$T/out.glb" ] && { echo "FAIL: --print-map alone wrote something"; fails=$((fails + 1)); }

# The map as JSON.
"$MAREY" retarget "$T/walk.bvh" --to "$T/unreal.glb" --print-map --json > "$T/map.json.out" 2> "$T/err" &&
    python3 - "$T/map.json.out" << 'EOF' || { echo "FAIL: --print-map --json"; cat "$T/map.json.out" "$T/err"; fails=$((fails + 1)); }
import json, sys
m = json.load(open(sys.argv[1]))
j = {e["target"]: e for e in m["joints"]}
assert m["sourceConvention"] == "humanik" and m["targetConvention"] == "unreal"
assert j["thigh_l"]["source"] == "LeftUpLeg" and j["thigh_l"]["role"] == "left upper leg" and j["thigh_l"]["how"] == "name"
assert j["head_end"]["source"] is None and j["head_end"]["how"] == "none"
EOF

# Retarget, with the quality report.
if "$MAREY" retarget "$T/walk.bvh" --to "$T/unreal.glb" -o "$T/out.glb" --json > "$T/report.json" 2> "$T/err"; then
    python3 - "$T/report.json" << 'EOF' || { echo "FAIL: the report"; cat "$T/report.json"; fails=$((fails + 1)); }
import json, sys
r = json.load(open(sys.argv[1]))
c = r["clips"][0]
assert r["sourceConvention"] == "humanik" and r["targetConvention"] == "unreal", r
assert c["frames"] == 240 and c["sampleRate"] == 120, c
assert c["meanCosine"] >= 0.98 and len(c["bones"]) >= 12, c
# The hips' heights above the lowest joint below them: 0.95 - 0.3*0.085*0.95 and the same at 1.4.
assert abs(c["scale"] - 1.4 / 0.95) < 1e-3, c["scale"]
for k in ("sourceFootSlide", "resultFootSlide", "worstPenetration", "contacts", "unreachableFrames"):
    assert k in c, k
EOF
    "$MAREY" info "$T/out.glb" > "$T/info" 2>&1
    grep -q "^skins: 1" "$T/info" && grep -q "^meshes: 1" "$T/info" && grep -q "^clips: 1" "$T/info" ||
        { echo "FAIL: out.glb lacks the skin, mesh or clip"; cat "$T/info"; fails=$((fails + 1)); }
else
    echo "FAIL: retarget walk.bvh onto unreal.glb"; cat "$T/err"; fails=$((fails + 1))
fi

# By topology onto an unnamed character.
"$MAREY" retarget "$T/walk.bvh" --to "$T/anon.glb" --print-map > "$T/map2.txt" 2> "$T/err" || { cat "$T/err"; fails=$((fails + 1)); }
for pair in "j17 <- LeftUpLeg" "j22 <- RightUpLeg" "j8 <- LeftArm" "j13 <- RightArm" "j1 <- Hips" "j5 <- Head"; do
    set -- $pair
    grep -Eq "^ +$1 +<- $3 +.*by topology" "$T/map2.txt" || { echo "FAIL: the topology map lacks $pair"; fails=$((fails + 1)); }
done
check "retarget onto anon.glb" "$MAREY" retarget -q "$T/walk.bvh" --to "$T/anon.glb" -o "$T/anon_out.gltf"

# A glTF source (the walk rigged to a body), --clip by index and name, BVH output.
"$MAREY" mesh -q body --skeleton "$T/walk.bvh" -o "$T/walk.obj" &&
    "$MAREY" rig -q "$T/walk.obj" --skeleton "$T/walk.bvh" --weights euclid -o "$T/walk.glb" ||
    { echo "FAIL: rigging the walk"; fails=$((fails + 1)); }
check "glTF source" "$MAREY" retarget -q "$T/walk.glb" --to "$T/unreal.glb" --clip 0 -o "$T/out2.glb"
check "--clip NAME" "$MAREY" retarget -q "$T/walk.glb" --to "$T/unreal.glb" --clip walk -o "$T/out3.glb"
check "BVH output" "$MAREY" retarget -q "$T/walk.bvh" --to "$T/unreal.glb" -o "$T/out.bvh"
check "BVH output loads" "$MAREY" info -q "$T/out.bvh"
"$MAREY" retarget -q "$T/walk.bvh" --to "$T/unreal.glb" --contacts all --source-rest 0 --target-rest rest \
    --rate 60 -o "$T/out4.glb" --json > "$T/r4.json" || { echo "FAIL: --contacts all --source-rest 0 --rate 60"; fails=$((fails + 1)); }
# 1.99 s at 60 keys per second: keys at 0, 1/60, ... 119/60 and the end.
grep -q '"frames":121,"sampleRate":60,' "$T/r4.json" || { echo "FAIL: --rate 60 keys"; cat "$T/r4.json"; fails=$((fails + 1)); }

# An explicit map over the automatic one, "#N" for node N.
printf '{"thigh_l": "LeftUpLeg", "#17": "LeftLeg", "head": null}\n' > "$T/map.json"
"$MAREY" retarget "$T/walk.bvh" --to "$T/unreal.glb" --map "$T/map.json" --print-map > "$T/map3.txt" 2> "$T/err" || { cat "$T/err"; fails=$((fails + 1)); }
grep -Eq "^ +thigh_l +<- LeftUpLeg +left upper leg, from the map" "$T/map3.txt" || { echo "FAIL: map entry"; fails=$((fails + 1)); }
grep -Eq "^ +calf_l +<- LeftLeg +left lower leg, from the map" "$T/map3.txt" || { echo "FAIL: #N map entry"; fails=$((fails + 1)); }
grep -Eq "^ +head +\(left out" "$T/map3.txt" || { echo "FAIL: null map entry"; fails=$((fails + 1)); }

# ---- bad input ----
expect_fail() { # expect_fail MESSAGE-REGEX OUTPUT COMMAND...
    local msg=$1 out=$2; shift 2
    "$@" > /dev/null 2> "$T/err"
    local rc=$?
    if [ $rc -ne 1 ]; then echo "FAIL: exit $rc (not 1): $*"; cat "$T/err"; fails=$((fails + 1)); return; fi
    grep -Eq "$msg" "$T/err" || { echo "FAIL: no '$msg' in:"; cat "$T/err"; fails=$((fails + 1)); }
    [ -n "$out" ] && [ -e "$out" ] && { echo "FAIL: $out was written"; fails=$((fails + 1)); }
    return 0
}
# No humanoid: a rigged cylinder with a chain of three joints.
cylinder_obj "$T/cyl.obj"
printf '{"joints": [{"name": "a", "translation": [0, 0, 0]}, {"name": "b", "parent": "a", "translation": [0, 1, 0]}, {"name": "c", "parent": "b", "translation": [0, 1, 0]}]}\n' > "$T/chain.json"
"$MAREY" rig -q "$T/cyl.obj" --skeleton "$T/chain.json" --weights euclid -o "$T/chain.glb" || { echo "FAIL: rig chain"; fails=$((fails + 1)); }
expect_fail "chain.glb: no humanoid found in the target skeleton: missing hips, left upper leg" "$T/bad.glb" \
    "$MAREY" retarget "$T/walk.bvh" --to "$T/chain.glb" -o "$T/bad.glb"
# A map naming joints that do not exist: every one is listed.
printf '{"nosuch": "Hips", "thigh_l": "NoSuchJoint", "#999": "Hips"}\n' > "$T/badmap.json"
expect_fail "badmap.json: the map names 3 joints that do not exist: target joint 'nosuch', source joint 'NoSuchJoint', target joint '#999'" \
    "$T/bad.glb" "$MAREY" retarget "$T/walk.bvh" --to "$T/unreal.glb" --map "$T/badmap.json" -o "$T/bad.glb"
printf '{"thigh_l": ' > "$T/broken.json"
expect_fail "broken.json:1: not a map" "$T/bad.glb" "$MAREY" retarget "$T/walk.bvh" --to "$T/unreal.glb" --map "$T/broken.json" -o "$T/bad.glb"
# A source of one frame.
python3 "$HUMANOID" "$T/one.bvh" --names humanik --frames 1
expect_fail "shorter than one frame" "$T/bad.glb" "$MAREY" retarget "$T/one.bvh" --to "$T/unreal.glb" -o "$T/bad.glb"
# A character without a skin.
"$MAREY" convert -q "$T/unreal.obj" "$T/noskin.glb" || { echo "FAIL: convert"; fails=$((fails + 1)); }
expect_fail "noskin.glb: the character has no skin" "$T/bad.glb" "$MAREY" retarget "$T/walk.bvh" --to "$T/noskin.glb" -o "$T/bad.glb"
# An output that exists is left as it was on failure.
printf 'old' > "$T/keep.glb"
"$MAREY" retarget "$T/one.bvh" --to "$T/unreal.glb" -o "$T/keep.glb" 2> /dev/null
[ "$(cat "$T/keep.glb")" = old ] || { echo "FAIL: a failed run changed its output"; fails=$((fails + 1)); }
# Usage errors: exit 2.
for args in "$T/walk.bvh" "$T/walk.bvh --to $T/unreal.glb" "$T/walk.bvh --to $T/unreal.glb -o $T/x.obj" \
    "$T/walk.bvh --to $T/unreal.glb -o $T/x.glb --clip 3" "$T/walk.bvh --to $T/unreal.glb -o $T/x.glb --contacts toes" \
    "$T/walk.bvh --to $T/unreal.glb -o $T/x.glb --source-rest 1.5" "$T/walk.bvh --to $T/unreal.glb -o $T/x.glb --rate 0"; do
    "$MAREY" retarget $args > /dev/null 2>&1
    rc=$?
    [ $rc -eq 2 ] || { echo "FAIL: exit $rc (not 2) for: retarget $args"; fails=$((fails + 1)); }
done
finish $fails
