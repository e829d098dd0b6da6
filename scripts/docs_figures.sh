#!/usr/bin/env bash
# Makes the figures of README.md and docs/ with marey alone: from the built-in scene, the
# curve file docs/curves_example.json, the sample models of ../shared and a mesh made by
# `marey mesh`. Every figure is a function of its command: `tests/cli/test_docs_figures.sh`
# makes them again and compares them with the committed ones (SVG byte for byte, PNG within
# the golden-image tolerance). The SVGs are made first, so that a machine without a
# graphics device still makes those.
#   scripts/docs_figures.sh OUT_DIR [MAREY] [SHARED]
# OUT_DIR: where the figures go (docs/ to update them); MAREY: the marey binary (default
# build/marey); SHARED: the sample data (default ../shared). Run from anywhere.
# Left out: docs/viewer.png, a screenshot of the window of `marey view` (docs/viewer.md
# says how it is taken), which depends on the window's timing, and docs/web.png, the viewer
# page in headless Chromium (docs/web.md says how), which needs the WebAssembly build and a
# browser; tests/cli/test_web_page.sh compares that page's frames with `marey render`.
set -eu
out=${1:?usage: scripts/docs_figures.sh OUT_DIR [MAREY] [SHARED]}
root=$(cd "$(dirname "$0")/.." && pwd)
abs() { case "$1" in /*) echo "$1" ;; *) echo "$PWD/$1" ;; esac; }
out=$(abs "$out")
marey=$(abs "${2:-$root/build/marey}")
shared=$(abs "${3:-$root/../shared}")
mkdir -p "$out"
tmp=$(mktemp -d "${TMPDIR:-/tmp}/marey-figures-XXXXXX")
trap 'rm -rf "$tmp"' EXIT

# SVG: the curve figures of the built-in scene (docs/curves.md), and the curve file drawn
# as `marey plot docs/curves_example.json` draws it next to itself.
# `marey demo` writes its SVGs before it opens a graphics device, so they are kept when
# that fails; the failure is then the script's.
demo=0
"$marey" demo -o "$tmp/demo" --no-film --still 7.7 -q >/dev/null || demo=$?
for f in curves_interpolation curves_hermite_basis curves_easing curves_bezier; do
    cp "$tmp/demo/$f.svg" "$out/$f.svg"
done
(cd "$root" && "$marey" plot docs/curves_example.json -o "$tmp/curves_example.svg" -q >/dev/null)
cp "$tmp/curves_example.svg" "$out/curves_example.svg"

# PNG: the built-in scene (the candy wrapper at 7.7 s, the lamp's chronophotograph),
# sample models, and the body of `marey mesh` rigged to the CMU walk (as README.md does).
[ "$demo" = 0 ] || exit "$demo"
cp "$tmp/demo/still.png" "$out/demo_frame.png"
cp "$tmp/demo/chrono.png" "$out/demo_chrono.png"
"$marey" render "$shared/models/Fox/Fox.glb" --clip Run --chrono 6 -q -o "$out/fox_run_chrono.png"
"$marey" render "$shared/models/Fox/Fox.glb" --clip Run --start 0.3 --duration 0 -q -o "$out/fox_shaded.png"
"$marey" render "$shared/models/CesiumMan/CesiumMan.glb" --style ink --skeleton --size 480x360 -q \
    -o "$out/cesiumman_ink.png"
walk="$shared/mocap/cmu_12_01_walk.bvh"
"$marey" mesh body --skeleton "$walk" -o "$tmp/body.obj"
"$marey" rig "$tmp/body.obj" --skeleton "$walk" --weights heat -q -o "$tmp/rigged.glb"
"$marey" render "$tmp/rigged.glb" --chrono 5 -q -o "$out/rigged_walk_chrono.png"
panda="$shared/robots/drake_models/franka_description/urdf/panda_arm.urdf"
"$marey" ik --urdf "$panda" --package-path "$shared/robots" --tip panda_link8 --target 0.45,0.25,0.35 \
    --render "$out/panda_ik.png" --size 640x480 -q >/dev/null
# docs/retarget.md: the CMU walk on the Mixamo-named rig of docs/retarget_mixamo.json
mixamo="$root/docs/retarget_mixamo.json"
"$marey" mesh body --skeleton "$mixamo" -o "$tmp/mixamo_body.obj"
"$marey" rig "$tmp/mixamo_body.obj" --skeleton "$mixamo" --weights euclid -q -o "$tmp/mixamo.glb"
"$marey" retarget "$walk" --to "$tmp/mixamo.glb" -o "$tmp/walk_mixamo.glb" -q
"$marey" render "$tmp/walk_mixamo.glb" --chrono 8 --start 0.5 --duration 2.8 \
    --trail mixamorig:LeftFoot,mixamorig:RightFoot --camera az=90,el=10 -q -o "$out/retarget_walk_chrono.png"
