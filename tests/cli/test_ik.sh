#!/usr/bin/env bash
# marey ik: exit codes, messages and outputs. Usage: test_ik.sh MAREY SHARED
set -u
MAREY="$1"
SHARED="$2"
fail() { echo "FAIL: $*"; exit 1; }
. "$(dirname "$0")/lib.sh"
TMP=$(mktemp -d)
trap 'rm -rf "$TMP"' EXIT

cat > "$TMP/arm.urdf" <<'XML'
<robot name="arm">
  <link name="base"/><link name="upper"/><link name="lower"/><link name="tool"/>
  <joint name="shoulder" type="revolute">
    <parent link="base"/><child link="upper"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="elbow" type="revolute">
    <parent link="upper"/><child link="lower"/><origin xyz="1 0 0"/>
    <axis xyz="0 0 1"/><limit lower="-2" upper="2" effort="1" velocity="1"/>
  </joint>
  <joint name="flange" type="fixed">
    <parent link="lower"/><child link="tool"/><origin xyz="1 0 0"/>
  </joint>
</robot>
XML

# Usage errors exit 2 with a message.
"$MAREY" ik 2>"$TMP/err"; [ $? -eq 2 ] || fail "no arguments should exit 2"
grep -q "urdf" "$TMP/err" || fail "usage message"
"$MAREY" ik --urdf "$TMP/arm.urdf" --tip tool --target 1,2 2>"$TMP/err"; [ $? -eq 2 ] || fail "bad target exits 2"
"$MAREY" ik --urdf "$TMP/arm.urdf" --tip tool --target 1,1,0 --solver newton 2>"$TMP/err"; [ $? -eq 2 ] || fail "bad solver exits 2"
"$MAREY" ik --urdf "$TMP/arm.urdf" --tip tool --target 1,1,0 --seed-pose 1 2>"$TMP/err"; [ $? -eq 2 ] || fail "short seed pose exits 2"

# Load errors exit 1 naming the file and line.
printf '<robot name="x">\n<link name="a"/>\n<joint name="j" type="ball"><parent link="a"/><child link="b"/></joint>\n</robot>\n' > "$TMP/bad.urdf"
"$MAREY" ik --urdf "$TMP/bad.urdf" --tip a --target 0,0,0 2>"$TMP/err"; [ $? -eq 1 ] || fail "bad urdf exits 1"
grep -q "bad.urdf:3" "$TMP/err" || fail "error names file and line: $(cat "$TMP/err")"
"$MAREY" ik --urdf "$TMP/arm.urdf" --tip nowhere --target 0,0,0 2>"$TMP/err"; rc=$?
[ $rc -eq 1 ] || [ $rc -eq 2 ] || fail "unknown tip exits $rc"
grep -q "nowhere" "$TMP/err" || fail "unknown tip named: $(cat "$TMP/err")"

# A reachable target: converged, exit 0, JSON with the joints.
"$MAREY" ik --urdf "$TMP/arm.urdf" --tip tool --target 1.2,0.8,0 --json > "$TMP/out" || fail "solve exits 0"
grep -q '"result": "converged"' "$TMP/out" || fail "converged in JSON: $(cat "$TMP/out")"
grep -q '"name": "elbow"' "$TMP/out" || fail "joint names in JSON"
# Out of reach: exit 3, the closest pose printed.
"$MAREY" ik --urdf "$TMP/arm.urdf" --tip tool --target 3,0,0 --solver dls > "$TMP/out"; [ $? -eq 3 ] || fail "unreachable exits 3"
grep -q "unreachable" "$TMP/out" || fail "unreachable said"

# The benchmark on the small arm (position only: a 2-joint arm has no 6D freedom).
"$MAREY" ik --urdf "$TMP/arm.urdf" --tip tool --random 50 --seed 4 --position-only --json > "$TMP/out" || fail "random exits 0"
for k in success_rate mean_us median_us p99_us succeeded count; do
    grep -q "\"$k\"" "$TMP/out" || fail "random JSON lacks $k"
done

# The real arms, when the reference data is there.
if [ -f "$SHARED/robots/panda_arm.urdf" ]; then
    "$MAREY" ik --urdf "$SHARED/robots/panda_arm.urdf" --base panda_link0 --tip panda_link8 \
        --random 100 --seed 1 --json > "$TMP/out" || fail "panda benchmark"
    grep -q '"success_rate": 1.0' "$TMP/out" || grep -q '"success_rate": 0.99' "$TMP/out" || fail "panda success: $(cat "$TMP/out")"
    "$MAREY" ik --urdf "$SHARED/robots/ur5.urdf" --tip tool0 --target 0.3,0.2,0.4,0,0.7071068,0,0.7071068 > "$TMP/out" || fail "ur5 pose target: $(cat "$TMP/out")"
else
    skip_part "$SHARED/robots/panda_arm.urdf is absent; the real arms were not tried"
fi
# A skeleton chain from a glTF model, when there is one.
MODEL="$SHARED/models/Fox/Fox.glb"
if [ -f "$MODEL" ]; then
    "$MAREY" ik "$MODEL" --chain b_LeftUpperArm_09..b_LeftHand_011 --target 10,40,30 --json > "$TMP/out"
    rc=$?
    [ $rc -eq 0 ] || [ $rc -eq 3 ] || fail "glb chain exits $rc: $(cat "$TMP/out")"
    grep -q '"pose"' "$TMP/out" || fail "glb chain prints the pose"
else
    skip_part "$MODEL is absent; the glTF skeleton chain was not tried"
fi
echo ok
finish 0
