#!/usr/bin/env bash
# marey retarget on real data: the CMU walk (../shared/mocap/cmu_12_01_walk.bvh) onto the
# shared humanoids CesiumMan and RiggedFigure, whose nodes have no names, with the explicit
# map docs/retarget_cesiumman_map.json ("#N": node N), and onto a generated Mixamo-named
# rig (docs/retarget_mixamo.json, skinned by marey mesh body and marey rig) with the
# automatic map. Each result must keep its mesh and skin, agree with the source's bone
# directions (mean cosine >= 0.98 over the bones but the feet, which keep the character's
# own flat foot), hold its feet during the walk's contacts (slide under
# 1 % of the leg, where the source slides about 2 %) and not go through the ground by more
# than 1 % of the leg. Skips (exit 77) when ../shared is absent.
# usage: bash test_retarget_shared.sh /path/to/marey /path/to/shared
set -u
MAREY=$1
SHARED=${2:-}
. "$(dirname "$0")/lib.sh"
DOCS="$(cd "$(dirname "$0")/../../docs" && pwd)"
WALK="$SHARED/mocap/cmu_12_01_walk.bvh"
if [ -z "$SHARED" ] || [ ! -f "$WALK" ] || [ ! -f "$SHARED/models/CesiumMan/CesiumMan.glb" ] ||
    [ ! -f "$SHARED/models/RiggedFigure/RiggedFigure.glb" ]; then
    skip "../shared is absent (the CMU walk and the CesiumMan and RiggedFigure models)"
fi
command -v python3 > /dev/null 2>&1 || skip "python3 is not installed (it reads the reports)"
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0

quality() { # quality REPORT.json NAME
    python3 - "$1" "$2" << 'EOF'
import json, sys
r = json.load(open(sys.argv[1]))
c = r["clips"][0]
ok = True
def need(cond, what):
    global ok
    if not cond:
        print("FAIL: %s: %s (%s)" % (sys.argv[2], what, {k: v for k, v in c.items() if k not in ("bones", "contacts")}))
        ok = False
need(c["frames"] == 524, "524 frames at 120 Hz")
# The feet keep the character's own flat foot (they take the hips' alignment), so their
# bone, from the ankle to a toe joint placed differently in each skeleton, is left out.
legs_arms = [b["meanCosine"] for b in c["bones"] if b["source"] not in ("LeftFoot", "RightFoot")]
need(sum(legs_arms) / len(legs_arms) >= 0.98, "mean cosine of the bones but the feet >= 0.98")
need(len(c["bones"]) >= 12, "at least 12 bones compared")
# The walk has 5 steps a foot; contacts shorter than 0.05 s are dropped.
need(len(c["contacts"]) >= 8, "at least 8 foot contacts")
need(c["sourceFootSlide"] > 0.01, "the source's feet slide (about 2 % of its leg)")
need(c["resultFootSlide"] < 0.01, "the result's feet slide under 1 % of its leg")
need(c["worstPenetration"] < 0.01 * c["targetLegLength"], "no penetration of the ground beyond 1 % of the leg")
need(c["unreachableFrames"] == 0, "every contact frame within reach")
sys.exit(0 if ok else 1)
EOF
}

for model in CesiumMan RiggedFigure; do
    out="$T/walk_$model.glb"
    if "$MAREY" retarget -q "$WALK" --to "$SHARED/models/$model/$model.glb" --map "$DOCS/retarget_cesiumman_map.json" \
        -o "$out" --json > "$T/$model.json" 2> "$T/err"; then
        quality "$T/$model.json" "$model" || fails=$((fails + 1))
        "$MAREY" info "$out" > "$T/info" 2>&1
        grep -q "^skins: 1" "$T/info" && grep -q "^meshes: 1" "$T/info" && grep -q "cmu_12_01_walk" "$T/info" ||
            { echo "FAIL: $model: the output lacks its skin, mesh or clip"; fails=$((fails + 1)); }
    else
        echo "FAIL: retarget onto $model"; cat "$T/err"; fails=$((fails + 1))
    fi
done

# The generated Mixamo-named rig, mapped automatically.
"$MAREY" mesh -q body --skeleton "$DOCS/retarget_mixamo.json" -o "$T/mixamo.obj" &&
    "$MAREY" rig -q "$T/mixamo.obj" --skeleton "$DOCS/retarget_mixamo.json" --weights euclid -o "$T/mixamo.glb" ||
    { echo "FAIL: building the Mixamo rig"; exit 1; }
"$MAREY" retarget "$WALK" --to "$T/mixamo.glb" --print-map > "$T/map.txt" 2> "$T/err" || { cat "$T/err"; fails=$((fails + 1)); }
for pair in "mixamorig:Hips <- Hips" "mixamorig:LeftUpLeg <- LeftUpLeg" "mixamorig:RightForeArm <- RightForeArm" \
    "mixamorig:Spine1 <- Spine1" "mixamorig:Head <- Head" "mixamorig:LeftToeBase <- LeftToeBase"; do
    set -- $pair
    grep -Eq "^ +$1 +<- $3 +.*by name" "$T/map.txt" || { echo "FAIL: the Mixamo map lacks $pair"; fails=$((fails + 1)); }
done
grep -q "source names: cmu-bvh; target names: mixamo" "$T/map.txt" || { echo "FAIL: conventions"; head -1 "$T/map.txt"; fails=$((fails + 1)); }
if "$MAREY" retarget -q "$WALK" --to "$T/mixamo.glb" -o "$T/walk_mixamo.glb" --json > "$T/mixamo.json" 2> "$T/err"; then
    quality "$T/mixamo.json" mixamo || fails=$((fails + 1))
else
    echo "FAIL: retarget onto the Mixamo rig"; cat "$T/err"; fails=$((fails + 1))
fi

# Without a map, CesiumMan's unnamed nodes are found by topology, and the result is the
# same as with the map (the map names what the topology finds).
"$MAREY" retarget -q "$WALK" --to "$SHARED/models/CesiumMan/CesiumMan.glb" -o "$T/auto.glb" --json > "$T/auto.json" ||
    { echo "FAIL: CesiumMan by topology"; fails=$((fails + 1)); }
python3 - "$T/auto.json" "$T/CesiumMan.json" << 'EOF' || { echo "FAIL: topology and map differ on CesiumMan"; fails=$((fails + 1)); }
import json, sys
a = json.load(open(sys.argv[1]))["clips"][0]
b = json.load(open(sys.argv[2]))["clips"][0]
assert [(x["target"], x["source"]) for x in a["bones"]] == [(x["target"], x["source"]) for x in b["bones"]]
assert abs(a["meanCosine"] - b["meanCosine"]) < 1e-6
EOF
finish $fails
