# Skips shared by the command-line tests (sourced: . "$(dirname "$0")/lib.sh").
#
# A test that cannot run here says why and exits 77, ctest's SKIP_RETURN_CODE, so that it
# reads as skipped rather than passed:
#   skip REASON          skips the whole script now;
#   skip_part REASON     notes that some checks could not run and carries on;
#   finish FAILURES      ends the script: 1 when any check failed, else 77 when a part was
#                        skipped, else 0.
# With MAREY_FORBID_SKIPS=1 (CI) either kind of skip fails at once (exit 1, with the
# reason), so that a missing device, tool or data set cannot pass silently.

marey_skipped_parts=0

skips_forbidden() { [ -n "${MAREY_FORBID_SKIPS:-}" ] && [ "${MAREY_FORBID_SKIPS}" != 0 ]; }

skip() {
    if skips_forbidden; then
        echo "FAIL: this test would skip ($*), and MAREY_FORBID_SKIPS=1 forbids skips"
        exit 1
    fi
    echo "SKIP: $*"
    exit 77
}

skip_part() {
    if skips_forbidden; then
        echo "FAIL: part of this test would skip ($*), and MAREY_FORBID_SKIPS=1 forbids skips"
        exit 1
    fi
    echo "SKIP (partly): $*"
    marey_skipped_parts=$((marey_skipped_parts + 1))
}

finish() {
    if [ "${1:-0}" -ne 0 ]; then
        echo "$1 check(s) failed"
        exit 1
    fi
    if [ "$marey_skipped_parts" -ne 0 ]; then
        echo "the checks that ran passed; $marey_skipped_parts part(s) skipped (exit 77)"
        exit 77
    fi
    exit 0
}

# Checks for a script that keeps its scratch files in $T and has defined fail MESSAGE (which
# counts a failed check):
#   expect CODE DESCRIPTION -- COMMAND...   runs COMMAND with its stdout in $T/out and its
#                                           stderr in $T/err; fails unless it exits CODE;
#   err_has PATTERN / out_has PATTERN       fails unless $T/err / $T/out match (grep).
expect() {
    local want=$1 what=$2
    shift 3
    "$@" > "$T/out" 2> "$T/err"
    local rc=$?
    [ "$rc" -eq "$want" ] || fail "$what: exit $rc, wanted $want ($(head -c 400 "$T/err"))"
}
err_has() { grep -q -- "$1" "$T/err" || fail "stderr lacks '$1': $(head -c 400 "$T/err")"; }
out_has() { grep -q -- "$1" "$T/out" || fail "stdout lacks '$1': $(head -c 600 "$T/out")"; }

# The Khronos glTF-Validator, for the tests that run it on what marey writes: sets V to
# MAREY_GLTF_VALIDATOR (a validate.mjs with the gltf-validator package installed beside
# it, docs/convert.md says how, run by node), or skips the script when there is none.
require_validator() {
    V=${MAREY_GLTF_VALIDATOR:-}
    if [ -z "$V" ] || [ ! -f "$V" ]; then
        skip "MAREY_GLTF_VALIDATOR is not set to a validate.mjs with gltf-validator installed"
    fi
    command -v node > /dev/null 2>&1 || skip "node is not installed"
}

# True when FILE (a command's stderr) says that no graphics device could be opened: the
# two messages of marey's EGL set-up (src/render/gl_context.c). Any other failure of a
# rendering command is a failure of the test, never a skip.
no_device() { grep -q "no EGL display could be opened\|no OpenGL ES 3 context" "$1"; }

# A closed cylinder OBJ along y from 0 to 2, radius 0.25: 21 rings of 12 vertices and two
# cap centres, quads split into triangles (1-based OBJ indices). Usage: cylinder_obj FILE
cylinder_obj() {
    awk 'BEGIN {
        R = 21; S = 12; pi = atan2(0, -1);
        for (i = 0; i < R; i++) for (k = 0; k < S; k++)
            printf "v %.6f %.6f %.6f\n", 0.25 * cos(2 * pi * k / S), 2.0 * i / (R - 1), 0.25 * sin(2 * pi * k / S);
        printf "v 0 0 0\nv 0 2 0\n";
        for (i = 0; i < R - 1; i++) for (k = 0; k < S; k++) {
            a = i * S + k + 1; b = i * S + (k + 1) % S + 1; c = a + S; d = b + S;
            printf "f %d %d %d\nf %d %d %d\n", a, c, d, a, d, b;
        }
        c0 = R * S + 1; c1 = c0 + 1;
        for (k = 0; k < S; k++) {
            a = k + 1; b = (k + 1) % S + 1;
            printf "f %d %d %d\n", c0, b, a;
            printf "f %d %d %d\n", c1, (R - 1) * S + a, (R - 1) * S + b;
        }
    }' >"$1"
}

# A BVH arm for the rigging tests (beside cylinder_obj's cylinder): a shoulder at y = 0.1
# and an elbow 0.9 above it, its end 0.9 further; three frames 0.5 s apart in which the
# elbow bends about Z by 0°, 45° and 90°. Usage: arm_bvh FILE
arm_bvh() {
    cat > "$1" <<'BVH'
HIERARCHY
ROOT shoulder
{
  OFFSET 0 0.1 0
  CHANNELS 6 Xposition Yposition Zposition Zrotation Xrotation Yrotation
  JOINT elbow
  {
    OFFSET 0 0.9 0
    CHANNELS 3 Zrotation Xrotation Yrotation
    End Site
    {
      OFFSET 0 0.9 0
    }
  }
}
MOTION
Frames: 3
Frame Time: 0.5
0 0.1 0 0 0 0 0 0 0
0 0.1 0 0 0 0 45 0 0
0 0.1 0 0 0 0 90 0 0
BVH
}
