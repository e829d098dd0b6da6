#!/usr/bin/env bash
# marey view under a virtual X server of its own (tests/cli/xvfb_run.sh): a screenshot of Fox shows the model,
# a script that pauses and scrubs gives the frame `marey render` draws at that time with
# the same camera, a drag orbits the camera with the model still in view, the help
# overlay, the clip list, the node tree and a joint's curves, IK on a picked joint, morph
# sliders, a curve file's plot, real X
# input (xdotool: a key, a resize), the built-in scene, an IK drag on the Panda arm, reloading a file that changes
# on disk, and the errors (bad file, bad script, no display).
set -u
marey=$1
shared=$2
tmp=$(mktemp -d)
trap '[ -n "${MAREY_KEEP_VIEW:-}" ] && cp "$tmp"/*.png "$MAREY_KEEP_VIEW"/; rm -rf "$tmp"' EXIT
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }
here=$(cd "$(dirname "$0")" && pwd)
. "$here/lib.sh"
failures=0

# Errors that need no display come first: a bad file fails with the loader's message
# before any window is opened (so even without a display it says what is wrong).
env -u DISPLAY -u WAYLAND_DISPLAY "$marey" view "$tmp/missing.glb" 2>"$tmp/err"
rc=$?
if grep -q "built without GLFW" "$tmp/err"; then
  skip "this marey has no viewer (GLFW 3, libglfw3-dev, was not found at build time)"
fi
[ $rc -eq 1 ] || fail "a missing file: exit $rc, not 1"
grep -q "missing.glb" "$tmp/err" || fail "the message names the file: $(cat "$tmp/err")"
grep -q "display" "$tmp/err" && fail "a bad file must fail before the display is tried: $(cat "$tmp/err")"
printf 'at 0.5 key spcae\n' >"$tmp/bad.txt"
env -u DISPLAY -u WAYLAND_DISPLAY "$marey" view --script "$tmp/bad.txt" 2>"$tmp/err"
rc=$?
[ $rc -eq 1 ] || fail "a bad script: exit $rc, not 1"
grep -q "line 1: unknown key 'spcae'" "$tmp/err" || fail "the script's message: $(cat "$tmp/err")"
"$marey" view --screenshot "$tmp/x.jpg" 2>/dev/null; [ $? -eq 2 ] || fail "--screenshot x.jpg must exit 2"
"$marey" view --exit-after 0 2>/dev/null; [ $? -eq 2 ] || fail "--exit-after 0 must exit 2"

# No display: exit 1, suggesting `marey render` and xvfb-run.
env -u DISPLAY -u WAYLAND_DISPLAY "$marey" view --exit-after 1 2>"$tmp/err"
rc=$?
[ $rc -eq 1 ] || fail "no display: exit $rc, not 1"
grep -q "no display" "$tmp/err" && grep -q "marey render" "$tmp/err" && grep -q "xvfb-run" "$tmp/err" \
  || fail "no display: the message: $(cat "$tmp/err")"

command -v Xvfb >/dev/null || skip "Xvfb (Debian xvfb) is not installed: the viewer cannot be run"
# Under AddressSanitizer, the GL driver that GLFW loads for the window (Mesa's, dlopened
# and unloaded at exit, so its frames read "<unknown module>") leaks a few bytes at exit:
# leak checking is off for the windowed runs only; marey's own allocations are checked
# by the headless render tests, and ASan's other checks stay on.
xrun() { ASAN_OPTIONS=${ASAN_OPTIONS:+$ASAN_OPTIONS:}detect_leaks=0 bash "$(dirname "$0")/xvfb_run.sh" -s "-screen 0 1280x1024x24" "$@"; }

# The built-in scene opens, draws and exits on time, with its screenshot.
xrun "$marey" view --size 320x180 --exit-after 1 --screenshot "$tmp/scene.png" 2>"$tmp/err"
rc=$?
if [ $rc -ne 0 ] && no_device "$tmp/err"; then
  skip "no EGL/OpenGL ES device: $(cat "$tmp/err")"
fi
[ $rc -eq 0 ] || fail "built-in scene: exit $rc: $(cat "$tmp/err")"
[ -s "$tmp/scene.png" ] || fail "built-in scene: no screenshot"

fox="$shared/models/Fox/Fox.glb"
if [ ! -f "$fox" ]; then
  skip_part "the Fox model is not in $shared/models: its checks are not run"
  finish $failures
fi

# Pixels of PNG files, compared (tests/cli/pngpixels.py).
py() { python3 "$here/pngpixels.py" "$@"; }
ge() { python3 -c "import sys; sys.exit(0 if float(sys.argv[1]) >= float(sys.argv[2]) else 1)" "$1" "$2"; }

W=480 H=270 HUD=$((270 - 48))
# Pause, scrub the timeline (y inside the bottom 44 pixels) to x = 300, take two
# screenshots a while apart, then orbit with a drag in the view and take a third, show
# the help, then the clip list (below the help: its second line's middle is at
# y = 16 + 9 × 14 + 22 + 6 + 14 + 7 = 191, the help being 9 lines) and click Walk.
cat >"$tmp/script.txt" <<EOF
# pause, then scrub
at 0.2 key space
at 0.4 drag 100,$((H - 32)) 300,$((H - 32))
at 0.6 screenshot $tmp/a.png
at 1.0 screenshot $tmp/b.png
at 1.1 drag 150,120 260,150
at 1.3 screenshot $tmp/c.png
at 1.4 key h
at 1.5 screenshot $tmp/d.png
at 1.6 key tab
at 1.65 drag 40,191 40,191
at 1.7 screenshot $tmp/e.png
EOF
xrun "$marey" view "$fox" --clip Run --size ${W}x${H} --script "$tmp/script.txt" --exit-after 1.8 \
  --screenshot "$tmp/last.png" 2>"$tmp/err"
rc=$?
[ $rc -eq 0 ] || fail "Fox: exit $rc: $(cat "$tmp/err")"
for s in a b c d last; do [ -s "$tmp/$s.png" ] || fail "Fox: no $s.png: $(cat "$tmp/err")"; done
if [ $failures -eq 0 ]; then
  # The scrub lands on frame round(u × duration × 30), u = (300 − 16) / (W − 32).
  frame=$(grep -o "a.png ([^)]*frame [0-9]*" "$tmp/err" | grep -o "[0-9]*$")
  expect=$(python3 -c "print(round((300 - 16) / ($W - 32.0) * 1.16 * 30))")
  [ -n "$frame" ] || fail "the screenshot's message gives no frame: $(cat "$tmp/err")"
  [ -n "$frame" ] && [ $((frame - expect)) -le 1 ] && [ $((expect - frame)) -le 1 ] \
    || fail "the scrub gave frame $frame, not about $expect"
  # A screenshot of Fox shows the model: a few percent of the view is its colour.
  f=$(py model "$tmp/a.png" 0 $HUD)
  ge "$f" 0.03 || fail "Fox's screenshot shows too little of the model ($f of the view)"
  # Paused: the two screenshots are the same picture (the status line's fps aside).
  read -r m o < <(py diff "$tmp/a.png" "$tmp/b.png" $HUD)
  ge 0.001 "$m" || fail "paused, the picture changed (mean difference $m)"
  # The same frame from `marey render`, whose default camera the viewer opens with: the
  # viewer's renderer draws into the same 4x multisampled target and copies it to the
  # window, so the pictures differ only where the camera, rebuilt from its orbit angles,
  # rounds differently in float (an edge pixel here and there): a mean within 0.5 of 255,
  # and at most 0.2% of the pixels off by more than 32.
  "$marey" render "$fox" --clip Run --size ${W}x${H} --quiet -o "$tmp/r%04d.png" || fail "marey render"
  ref=$(printf "$tmp/r%04d.png" "${frame:-0}")
  if [ -f "$ref" ]; then
    read -r m o < <(py diff "$tmp/a.png" "$ref" $HUD)
    echo "viewer frame $frame against marey render: mean difference $m, $o of the pixels over 32"
    ge 0.5 "$m" && ge 0.002 "$o" || fail "the viewer's frame $frame differs from marey render's (mean $m, over $o)"
  else
    fail "marey render wrote no $ref"
  fi
  # A drag in the view orbits: the picture changes and the model stays in view.
  read -r m o < <(py diff "$tmp/b.png" "$tmp/c.png" $HUD)
  ge "$o" 0.05 || fail "the drag did not change the view (only $o of the pixels changed)"
  f=$(py model "$tmp/c.png" 0 $HUD)
  ge "$f" 0.02 || fail "after the drag the model left the view ($f)"
  # H draws the help over the top-left of the view.
  read -r m o < <(py diff "$tmp/c.png" "$tmp/d.png" 120)
  ge "$o" 0.05 || fail "H did not show the help (only $o of the top rows changed)"
  # Tab shows the clip list below the help; a click on its second line plays Walk.
  grep -q "e.png ([0-9x]*, clip Walk," "$tmp/err" || fail "a click in the clip list did not pick Walk: $(cat "$tmp/err")"
fi

# The node tree (N): a click on its sixth row (y = 16 + 6 + 5 × 14 + 7 = 99) selects
# b_Spine01_02, whose rotation track in Run then shows as curves above the timeline,
# plotted as `marey plot` plots them (axes with tick values, legend, key dots).
cat >"$tmp/nodes.txt" <<EOF
at 0.1 key space
at 0.1 key n
at 0.2 screenshot $tmp/n0.png
at 0.3 drag 40,99 40,99
at 0.5 screenshot $tmp/n1.png
EOF
xrun "$marey" view "$fox" --clip Run --size ${W}x${H} --script "$tmp/nodes.txt" --exit-after 0.7 2>"$tmp/nerr" \
  || fail "node tree: exit $?: $(cat "$tmp/nerr")"
grep -q "node: selected b_Spine01_02 (node 5, 1 tracks in the clip)" "$tmp/nerr" \
  || fail "node tree: the click did not select b_Spine01_02: $(cat "$tmp/nerr")"
if [ -s "$tmp/n0.png" ] && [ -s "$tmp/n1.png" ]; then
  read -r m o < <(py diff "$tmp/n0.png" "$tmp/n1.png" $HUD)
  ge "$o" 0.02 || fail "node tree: no curves appeared ($o of the pixels changed)"
  # The curves panel at 480x270 (right of the tree, above the timeline): x 276..464,
  # y 95..214. The value tick labels (white on the dark panel) sit in x 280..322 over the
  # plot's height, the time tick labels in y 196..210 below it; the component curves and
  # their key dots use `marey plot`'s palette: ROT.Y red (214, 38, 41), ROT.Z green
  # (43, 161, 43), ROT.W orange (255, 128, 13), none of which the studio shows.
  dark=$(py near "$tmp/n1.png" 280 100 322 192 53 55 59 12)
  ylab=$(py near "$tmp/n1.png" 280 100 322 192 245 245 245 24)
  xlab=$(py near "$tmp/n1.png" 324 196 464 210 245 245 245 24)
  [ "$dark" -ge 1500 ] || fail "node curves: no dark panel behind the value axis ($dark pixels)"
  [ "$ylab" -ge 60 ] || fail "node curves: no value tick labels ($ylab light pixels)"
  [ "$xlab" -ge 60 ] || fail "node curves: no time tick labels ($xlab light pixels)"
  for rgb in "214 38 41" "43 161 43" "255 128 13"; do
    n=$(py near "$tmp/n1.png" 276 95 464 214 $rgb 30)
    n0=$(py near "$tmp/n0.png" 276 95 464 214 $rgb 30)
    # The Fox's own orange fur can lie in that rectangle before the click (how far the run has
    # gone by then depends on the machine's load), so n0 is only reported. After it, the panel
    # (85% opaque, near black) covers the scene: a pixel within 30 of these saturated colours
    # there is drawn over the panel, so 100 of them are the curves and their dots.
    [ "$n" -ge 100 ] || fail "node curves: colour $rgb: $n pixels ($n0 before the click)"
  done
else
  fail "node tree: no screenshots: $(cat "$tmp/nerr")"
fi

# IK on a skeleton: pick b_RightHand_08 in the node tree (row 11: y = 16 + 6 + 11 × 14 + 7
# = 183), press I, close the tree, then drag the target dot (where the first run says it
# is: paused at t = 0, the same camera) 40 px right and 30 up; the hand reaches it. Fox
# is about 150 units long: 1e-4 of that (1.5e-2) is the check, the solver's tolerance
# being 1e-6 units.
cat >"$tmp/skik.txt" <<EOF
at 0.05 key space
at 0.05 key home
at 0.1 key n
at 0.15 drag 40,183 40,183
at 0.2 key i
at 0.25 key n
EOF
xrun "$marey" view "$fox" --clip Run --size ${W}x${H} --script "$tmp/skik.txt" --exit-after 0.4 2>"$tmp/kerr"
at=$(grep -o "target dot at pixel [0-9]*,[0-9]* (tip b_RightHand_08" "$tmp/kerr" | grep -o "[0-9]*,[0-9]*")
if [ -z "$at" ]; then
  fail "skeleton IK: no target on b_RightHand_08: $(cat "$tmp/kerr")"
else
  x0=${at%,*} y0=${at#*,}
  printf 'at 0.4 drag %s,%s %s,%s\n' "$x0" "$y0" $((x0 + 40)) $((y0 - 30)) >>"$tmp/skik.txt"
  xrun "$marey" view "$fox" --clip Run --size ${W}x${H} --script "$tmp/skik.txt" --exit-after 0.7 2>"$tmp/kerr" \
    || fail "skeleton IK: exit $?: $(cat "$tmp/kerr")"
  line=$(grep "ik: target" "$tmp/kerr")
  away=$(echo "$line" | grep -o "([^ ]* away" | tr -d '(' | cut -d' ' -f1)
  [ -n "$away" ] && ge 1.5e-2 "$away" || fail "skeleton IK: the hand is ${away:-?} from the target: $(cat "$tmp/kerr")"
fi

# A curve file is plotted: its first curve is drawn red, so some of the plot is warm.
cat >"$tmp/curves.json" <<'EOF'
{"curves": [{"name": "bounce", "tangents": "monotone", "post": "pingpong",
             "keys": [{"time": 0, "value": 0}, {"time": 0.4, "value": 1.2}, {"time": 1, "value": 0}]}]}
EOF
xrun "$marey" view "$tmp/curves.json" --size ${W}x${H} --exit-after 0.4 --screenshot "$tmp/curves.png" 2>"$tmp/cerr" \
  || fail "curves: exit $?: $(cat "$tmp/cerr")"
if [ -s "$tmp/curves.png" ]; then
  f=$(py model "$tmp/curves.png" 0 $HUD)
  ge "$f" 0.002 || fail "curves: the plot shows no red curve ($f of the pixels)"
else
  fail "curves: no screenshot: $(cat "$tmp/cerr")"
fi
echo '{"curves": [{"keys": [{"time": 1, "value": 0}, {"time": 0, "value": 1}]}]}' >"$tmp/bad.json"
env -u DISPLAY -u WAYLAND_DISPLAY "$marey" view "$tmp/bad.json" 2>"$tmp/cerr"
rc=$?
[ $rc -eq 1 ] && grep -q "bad.json" "$tmp/cerr" && ! grep -q "display" "$tmp/cerr" \
  || fail "curves: a bad curve file must fail (exit 1) with the loader's message first: exit $rc: $(cat "$tmp/cerr")"

# Morph sliders (M) on AnimatedMorphCube: a drag along the first slider (its track runs
# from x = W - 16 - 160 to W - 16 at y = 16 + 6 + 7) pins weight 1 at 1, and the cube
# changes shape.
cube="$shared/models/AnimatedMorphCube/AnimatedMorphCube.gltf"
if [ -f "$cube" ]; then
  cat >"$tmp/morph.txt" <<EOF
at 0.1 key space
at 0.1 key home
at 0.2 key m
at 0.3 screenshot $tmp/m0.png
at 0.4 drag $((W - 80)),29 $((W - 10)),29
at 0.6 screenshot $tmp/m1.png
EOF
  xrun "$marey" view "$cube" --size ${W}x${H} --script "$tmp/morph.txt" --exit-after 0.8 2>"$tmp/merr" \
    || fail "morph: exit $?: $(cat "$tmp/merr")"
  grep -q "morph: weight 1 pinned at 1.000" "$tmp/merr" || fail "morph: the slider did not pin weight 1: $(cat "$tmp/merr")"
  if [ -s "$tmp/m0.png" ] && [ -s "$tmp/m1.png" ]; then
    read -r m o < <(py diff "$tmp/m0.png" "$tmp/m1.png" $HUD)
    ge "$o" 0.02 || fail "morph: the pinned weight did not change the cube ($o of the pixels changed)"
  else
    fail "morph: no screenshots: $(cat "$tmp/merr")"
  fi
else
  skip_part "AnimatedMorphCube is not in $shared/models: the morph sliders are not tried"
fi

# IK on the Panda arm: a drag from the target dot (where the viewer says it is) moves the
# tool frame (panda_link8) to the target. The solver's tolerance is 1e-6 m (a millionth of
# the arm's ~1 m reach); the check allows 1e-5 m for the float round trip of the pose.
panda="$shared/robots/panda_arm.urdf"
if [ -f "$panda" ]; then
  xrun "$marey" view "$panda" --size 480x270 --exit-after 0.3 2>"$tmp/ierr"
  at=$(grep -o "target dot at pixel [0-9]*,[0-9]*" "$tmp/ierr" | grep -o "[0-9]*,[0-9]*$")
  if [ -z "$at" ]; then
    fail "IK: the viewer does not say where the target is: $(cat "$tmp/ierr")"
  else
    x0=${at%,*} y0=${at#*,}
    printf 'at 0.2 drag %s,%s %s,%s\nat 0.4 screenshot %s\n' "$x0" "$y0" $((x0 + 60)) $((y0 - 45)) \
      "$tmp/ik.png" >"$tmp/ik.txt"
    xrun "$marey" view "$panda" --size 480x270 --script "$tmp/ik.txt" --exit-after 0.6 2>"$tmp/ierr" \
      || fail "IK: exit $?: $(cat "$tmp/ierr")"
    line=$(grep "ik: target" "$tmp/ierr")
    echo "$line"
    [ -n "$line" ] || fail "IK: the drag did not reach the target: $(cat "$tmp/ierr")"
    away=$(echo "$line" | grep -o "([^ ]* away" | tr -d '(' | cut -d' ' -f1)
    [ -n "$away" ] && ge 1e-5 "$away" || fail "IK: the tool frame is $away from the target"
    echo "$line" | grep -q "converged, within limits" || fail "IK: not converged within the limits: $line"
    # and the target did move: the tool is at least 5 cm from where it started
    start=$(grep -o "tip panda_link8 at [^ ,]*,[^ ,]*,[^ ,]*" "$tmp/ierr" | grep -o "[^ ]*$")
    target=$(echo "$line" | grep -o "target [^ ,]*,[^ ,]*,[^ ,]*" | grep -o "[^ ]*$")
    moved=$(python3 -c "import sys; a, b = ([float(v) for v in s.split(',')] for s in sys.argv[1:3]); print(sum((x - y) ** 2 for x, y in zip(a, b)) ** 0.5)" "${start:-0,0,0}" "${target:-0,0,0}")
    [ -n "$start" ] && ge "$moved" 0.05 || fail "IK: the target moved only $moved from the start ($start)"
    [ -s "$tmp/ik.png" ] || fail "IK: no screenshot"
  fi
else
  skip_part "the Panda arm is not in $shared/robots: the IK drag is not tried"
fi

# Real X input through xdotool (the window's own callbacks, not a script): H pressed in
# the window shows the help (a dark panel over the top-left of the view), and a resize of
# the window gives a screenshot of the new size.
if command -v xdotool >/dev/null; then
  xrun bash -c '"$1" view "$2" --size 480x270 --exit-after 4 --screenshot "$3" & v=$!
    for _ in $(seq 100); do w=$(xdotool search --name "marey view" 2>/dev/null | head -1); [ -n "$w" ] && break; sleep 0.1; done
    sleep 0.5; xdotool key --window "$w" h; xdotool windowsize "$w" 640 400; wait $v' \
    _ "$marey" "$fox" "$tmp/x11.png" 2>"$tmp/xerr" || fail "xdotool: exit $?: $(cat "$tmp/xerr")"
  size=$(python3 -c "import struct, sys; d = open(sys.argv[1], 'rb').read(24); print('%dx%d' % struct.unpack('>II', d[16:24]))" "$tmp/x11.png" 2>/dev/null)
  [ "$size" = "640x400" ] || fail "xdotool: the resized window's screenshot is ${size:-missing}, not 640x400: $(cat "$tmp/xerr")"
  dark=$(python3 - "$here" "$tmp/x11.png" <<'EOF'
import sys
sys.path.insert(0, sys.argv[1])
from pngpixels import read
rows = read(sys.argv[2])[20:120]
print("%.3f" % (sum(1 for r in rows for p in r[16:300] if max(p) < 80) / (100.0 * 284)))
EOF
)
  ge "${dark:-0}" 0.4 || fail "xdotool: H pressed in the window did not show the help (${dark:-?} of the top-left is dark)"
else
  skip_part "xdotool is not installed: real X input is not tried"
fi

# Reload: the file changes on disk while the window is open. A broken file keeps the last
# good state and says why (on stderr and in the status line); a good one is loaded again.
# Each step waits for the viewer's word on the last (up to 6 s, 15 s for the start: the
# machine may be slow).
cp "$fox" "$tmp/fox.glb"
printf 'at 0.1 screenshot %s\n' "$tmp/started.png" >"$tmp/reload.txt"
xrun "$marey" view "$tmp/fox.glb" --size 160x90 --script "$tmp/reload.txt" --exit-after 14 2>"$tmp/rerr" &
viewer=$!
wait_for() { # FILE PATTERN [TENTHS]: up to TENTHS × 0.1 s (default 60) for PATTERN in FILE
  for _ in $(seq "${3:-60}"); do grep -q "$2" "$1" 2>/dev/null && return 0; sleep 0.1; done
  return 1
}
wait_for "$tmp/rerr" "wrote .*started.png" 150 || fail "reload: the viewer did not start: $(cat "$tmp/rerr")"
sleep 0.5 # a later modification time than the one the viewer noted
echo "not a glTF file" >"$tmp/fox.glb"
wait_for "$tmp/rerr" "reload failed" || fail "reload: a broken file was not reported: $(cat "$tmp/rerr")"
grep -q "keeping the last good state" "$tmp/rerr" || fail "reload: the failure's message: $(cat "$tmp/rerr")"
cp "$fox" "$tmp/fox.glb"
wait_for "$tmp/rerr" "reloaded .*fox.glb" || fail "reload: the good file was not loaded again: $(cat "$tmp/rerr")"
wait $viewer
rc=$?
[ $rc -eq 0 ] || fail "reload: exit $rc: $(cat "$tmp/rerr")"
finish $failures
