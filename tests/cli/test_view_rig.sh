#!/usr/bin/env bash
# marey view MESH --skeleton SKELETON: the mesh is rigged in memory (marey_rig, as
# `marey rig` does) and viewed with the skeleton file's clip. A cylinder OBJ and a BVH
# whose elbow bends by 90° over the clip: scrubbed to the end, the view shows the same
# picture as `marey view` of the glTF that `marey rig` writes from the same inputs, and a
# different one from the start of the clip (the bend). Errors name their file.
# usage: bash test_view_rig.sh /path/to/marey [/path/to/shared]
set -u
marey=$1
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
here=$(cd "$(dirname "$0")" && pwd)
. "$here/lib.sh"
failures=0

"$marey" view --help >"$tmp/help" 2>&1
grep -q -- "--skeleton" "$tmp/help" || fail "view --help lists --skeleton: $(head -c 300 "$tmp/help")"
env -u DISPLAY "$marey" view 2>"$tmp/err" | true
if grep -q "built without GLFW" "$tmp/err"; then
  skip "this marey has no viewer (GLFW 3, libglfw3-dev, was not found at build time)"
fi

# The cylinder of test_rig.sh, along y from 0 to 2, radius 0.25.
cylinder_obj "$tmp/arm.obj"
arm_bvh "$tmp/arm.bvh"

# Errors before any window: a missing skeleton, a skeleton for nothing to rig.
env -u DISPLAY "$marey" view "$tmp/arm.obj" --skeleton "$tmp/none.bvh" 2>"$tmp/err"
rc=$?
[ $rc -eq 1 ] || fail "a missing skeleton: exit $rc, not 1"
grep -q "none.bvh" "$tmp/err" || fail "the message names the skeleton: $(cat "$tmp/err")"
"$marey" view --skeleton "$tmp/arm.bvh" 2>"$tmp/err"
[ $? -eq 2 ] || fail "--skeleton without a mesh must exit 2: $(cat "$tmp/err")"
"$marey" view "$tmp/arm.obj" --skeleton "$tmp/arm.bvh" --weights harmonic 2>/dev/null
[ $? -eq 2 ] || fail "--weights harmonic must exit 2"

command -v Xvfb >/dev/null || skip "Xvfb (Debian xvfb) is not installed: the viewer cannot be run"
# Under AddressSanitizer, the GL driver that GLFW loads for the window (Mesa's, dlopened
# and unloaded at exit, so its frames read "<unknown module>") leaks a few bytes at exit:
# leak checking is off for the windowed runs only; marey's own allocations are checked
# by the headless render tests, and ASan's other checks stay on.
xrun() { ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0 bash "$(dirname "$0")/xvfb_run.sh" -s "-screen 0 1280x1024x24" "$@"; }

"$marey" rig "$tmp/arm.obj" --skeleton "$tmp/arm.bvh" --weights heat -q -o "$tmp/rigged.glb" \
  || fail "marey rig"

W=320 H=240
# Pause, scrub to the clip's end (the timeline is the bottom 44 pixels, 16 in from each
# side), screenshot; then back to its start, screenshot.
cat >"$tmp/script.txt" <<EOF2
at 0.2 key space
at 0.3 drag $((W - 10)),$((H - 32)) $((W - 10)),$((H - 32))
at 0.5 screenshot $tmp/end.png
at 0.6 drag 10,$((H - 32)) 10,$((H - 32))
at 0.8 screenshot $tmp/start.png
EOF2
xrun "$marey" view "$tmp/arm.obj" --skeleton "$tmp/arm.bvh" --size ${W}x${H} \
  --script "$tmp/script.txt" --exit-after 1 2>"$tmp/err"
rc=$?
if [ $rc -ne 0 ] && no_device "$tmp/err"; then
  skip "no EGL/OpenGL ES device: $(cat "$tmp/err")"
fi
[ $rc -eq 0 ] || fail "view --skeleton: exit $rc: $(cat "$tmp/err")"
mv "$tmp/end.png" "$tmp/mem_end.png" 2>/dev/null
mv "$tmp/start.png" "$tmp/mem_start.png" 2>/dev/null
xrun "$marey" view "$tmp/rigged.glb" --size ${W}x${H} --script "$tmp/script.txt" --exit-after 1 \
  2>"$tmp/err" || fail "view rigged.glb: $(cat "$tmp/err")"

for f in mem_end mem_start end; do [ -s "$tmp/$f.png" ] || fail "no $f.png"; done
if [ $failures -eq 0 ]; then
  # Mean |a - b| per channel above the timeline and status line (tests/cli/pngpixels.py).
  read -r same _ < <(python3 "$here/pngpixels.py" diff "$tmp/mem_end.png" "$tmp/end.png" $((H - 48)))
  read -r bend _ < <(python3 "$here/pngpixels.py" diff "$tmp/mem_end.png" "$tmp/mem_start.png" $((H - 48)))
  echo "rigged in memory vs marey rig's file: mean difference $same; clip end vs start: $bend"
  # The same asset either way: the same picture, up to rounding at edges (mean ≤ 0.5 of 255).
  python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) <= 0.5 else 1)" "$same" \
    || fail "the mesh rigged in memory does not look like marey rig's file (mean difference $same)"
  # The elbow bends by 90°: the end of the clip is another picture (mean ≥ 1 of 255).
  python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) >= 1.0 else 1)" "$bend" \
    || fail "scrubbing the rigged mesh does not move it (mean difference $bend)"
fi
finish $failures
