#!/usr/bin/env bash
# URDF robots drawn as robots: their visuals (primitives, STL, OBJ, the Panda's glTF
# meshes) found through --package-path, ROS_PACKAGE_PATH and the URDF's folders,
# standing upright (URDF is Z-up, the view Y-up), and `marey ik --render` drawing the
# solved arm with its target.
#
# Pictures are measured, not compared with goldens. The studio background, the ground, its
# grid and the shadows are neutral greys between 150 and 230 (of 255); the Panda's
# textures are white (above 232 where lit) and black (below 70), or, drawn untextured,
# the warm clay colour (red above blue by more than 25): those pixels are the robot.
set -u
marey=$1
shared=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
here=$(cd "$(dirname "$0")" && pwd)
. "$here/lib.sh"
failures=0
bad() { echo "FAIL: $*"; failures=$((failures + 1)); }

# extent PNG: "W H N": the robot's bounding box in pixels and its pixel count.
extent() {
  python3 - "$here" "$1" <<'EOF'
import sys
sys.path.insert(0, sys.argv[1])
from pngpixels import read
rows = read(sys.argv[2])
pts = [(x, y) for y, r in enumerate(rows) for x, p in enumerate(r)
       if min(p) > 232 or max(p) < 70 or p[0] - p[2] > 25]
xs, ys = [x for x, _ in pts], [y for _, y in pts]
print(max(xs) - min(xs) + 1 if xs else 0, max(ys) - min(ys) + 1 if ys else 0, len(pts))
EOF
}
# red PNG: "N CX CY": pixels of the pure red of the target (or of a red URDF material
# drawn unlit), and their centre.
red() {
  python3 - "$here" "$1" <<'EOF'
import sys
sys.path.insert(0, sys.argv[1])
from pngpixels import read
pts = [(x, y) for y, r in enumerate(read(sys.argv[2])) for x, p in enumerate(r)
       if p[0] > 180 and p[1] < 70 and p[2] < 70]
n = len(pts)
print(n, sum(x for x, _ in pts) // max(n, 1), sum(y for _, y in pts) // max(n, 1))
EOF
}

# A package of our own: an STL and an OBJ, and a robot in it that names them.
mkdir -p "$tmp/ws/kit/meshes" "$tmp/ws/kit/urdf" "$tmp/away"
printf 'solid t\nfacet normal 0 0 1 outer loop vertex 0 0 0 vertex 0.2 0 0 vertex 0 0.2 0 endloop endfacet\nendsolid\n' \
  >"$tmp/ws/kit/meshes/tri.stl"
printf 'v 0 0 0\nv 0.2 0 0\nv 0.2 0.2 0\nv 0 0.2 0\nf 1 2 3 4\n' >"$tmp/ws/kit/meshes/quad.obj"
cat >"$tmp/ws/kit/urdf/post.urdf" <<'XML'
<robot name="post">
  <material name="red"><color rgba="1 0 0 1"/></material>
  <link name="base">
    <visual><origin xyz="0 0 0.5"/><geometry><box size="0.1 0.1 1.0"/></geometry>
      <material name="red"/></visual>
    <visual><origin xyz="0 0 1.05"/><geometry><sphere radius="0.05"/></geometry></visual>
  </link>
  <link name="tip">
    <visual><geometry><mesh filename="package://kit/meshes/tri.stl"/></geometry></visual>
    <visual><geometry><mesh filename="package://kit/meshes/quad.obj"/></geometry></visual>
    <visual><geometry><mesh filename="package://kit/meshes/gone.stl"/></geometry></visual>
  </link>
  <joint name="j" type="fixed"><parent link="base"/><child link="tip"/><origin xyz="0 0 1.1"/></joint>
</robot>
XML
cp "$tmp/ws/kit/urdf/post.urdf" "$tmp/away/post.urdf"

# Upright: a red post 1 m along URDF's z is drawn tall and thin (unlit: its exact red).
"$marey" render "$tmp/ws/kit/urdf/post.urdf" --style unlit --camera az=30,el=0 --size 320x320 \
  -o "$tmp/post.png" 2>"$tmp/err"
rc=$?
if [ $rc -ne 0 ] && no_device "$tmp/err"; then
  skip "no EGL/OpenGL ES device: $(cat "$tmp/err")"
fi
[ $rc -eq 0 ] || bad "render post.urdf: exit $rc: $(cat "$tmp/err")"
grep -q "line 11: link 'tip': visual mesh 'package://kit/meshes/gone.stl' not found" "$tmp/err" \
  || bad "the missing mesh is not a warning naming it and its line: $(cat "$tmp/err")"
grep -q "tri.stl\|quad.obj" "$tmp/err" && bad "meshes beside the URDF's package not found: $(cat "$tmp/err")"
if [ -s "$tmp/post.png" ]; then
  read -r n cx cy < <(red "$tmp/post.png")
  python3 - "$here" "$tmp/post.png" <<'EOF' || bad "the red post is not standing up"
import sys
sys.path.insert(0, sys.argv[1])
from pngpixels import read
pts = [(x, y) for y, r in enumerate(read(sys.argv[2])) for x, p in enumerate(r)
       if p[0] > 180 and p[1] < 70 and p[2] < 70]
w = max(x for x, _ in pts) - min(x for x, _ in pts) + 1
h = max(y for _, y in pts) - min(y for _, y in pts) + 1
print("red post: %d x %d pixels" % (w, h))
# 1 m tall and 0.1 m (up to 0.14 m across its diagonal) wide: well over 3 times taller.
sys.exit(0 if h > 3 * w else 1)
EOF
fi

# Away from its package: the meshes are found through --package-path, ROS_PACKAGE_PATH,
# or not at all (a warning each, and the robot is still drawn).
"$marey" info "$tmp/away/post.urdf" 2>"$tmp/err" >"$tmp/out" || bad "info away: exit $?"
grep -q "tri.stl' not found" "$tmp/out" || bad "away, no package path: tri.stl found? $(cat "$tmp/out")"
grep -q "give --package-path DIR or set ROS_PACKAGE_PATH" "$tmp/out" || bad "the warning does not say how to fix it"
"$marey" info "$tmp/away/post.urdf" --package-path "$tmp/nowhere:$tmp/ws" 2>"$tmp/err" >"$tmp/out" \
  || bad "info --package-path: exit $?"
grep -q "tri.stl\|quad.obj" "$tmp/out" && bad "--package-path DIR1:DIR2: not found: $(cat "$tmp/out")"
grep -q "gone.stl" "$tmp/out" || bad "--package-path: the missing mesh is still a warning"
ROS_PACKAGE_PATH="$tmp/ws" "$marey" info "$tmp/away/post.urdf" 2>"$tmp/err" >"$tmp/out" \
  || bad "info with ROS_PACKAGE_PATH: exit $?"
grep -q "tri.stl\|quad.obj" "$tmp/out" && bad "ROS_PACKAGE_PATH: not found: $(cat "$tmp/out")"
grep -q "^meshes: 4" "$tmp/out" || bad "ROS_PACKAGE_PATH: not 4 meshes (box, sphere, STL, OBJ): $(cat "$tmp/out")"

# The Panda with its glTF visuals, standing: taller than wide in the picture.
panda="$shared/robots/drake_models/franka_description/urdf/panda_arm.urdf"
if [ -f "$panda" ]; then
  "$marey" render "$panda" --package-path "$shared/robots" --camera az=90,el=0 --size 480x480 \
    -o "$tmp/panda.png" 2>"$tmp/err" || bad "render the Panda: exit $?: $(cat "$tmp/err")"
  grep -q "not found" "$tmp/err" && bad "the Panda's meshes are not all found: $(cat "$tmp/err")"
  if [ -s "$tmp/panda.png" ]; then
    read -r w h n < <(extent "$tmp/panda.png")
    echo "panda: $w x $h pixels, $n of them"
    # 1.35 m tall at q = 0 and 0.32 m deep (cables included): 4 times taller; at least
    # twice in the picture, whatever the perspective does at the edges.
    [ "$h" -gt $((2 * w)) ] || bad "the Panda is not standing up: $w x $h pixels"
    [ "$n" -gt 1000 ] || bad "the Panda covers only $n pixels: its meshes are not drawn"
  fi
  # ik --render: the arm reaches the target, drawn at the tip.
  "$marey" ik --urdf "$panda" --package-path "$shared/robots" --tip panda_link8 --target 0.45,0.25,0.35 \
    --render "$tmp/ik.png" --size 400x300 >"$tmp/out" 2>"$tmp/err" \
    || bad "ik --render: exit $?: $(cat "$tmp/err")"
  grep -q "^converged" "$tmp/out" || bad "ik did not converge: $(cat "$tmp/out")"
  if [ -s "$tmp/ik.png" ]; then
    size=$(python3 -c "import struct, sys; d = open(sys.argv[1], 'rb').read(24); print('%dx%d' % struct.unpack('>II', d[16:24]))" "$tmp/ik.png")
    [ "$size" = "400x300" ] || bad "ik --render: the picture is $size, not 400x300"
    read -r n cx cy < <(red "$tmp/ik.png")
    [ "$n" -gt 30 ] || bad "ik --render: no red target drawn ($n pixels)"
    # the arm, and the target at its tip (some of the arm within 15 pixels of its centre)
    read -r w h n < <(extent "$tmp/ik.png")
    [ "$n" -gt 800 ] || bad "ik --render: the arm is not in the picture ($n pixels)"
    python3 - "$here" "$tmp/ik.png" "$cx" "$cy" <<'EOF' || bad "ik --render: the target is not at the arm"
import sys
sys.path.insert(0, sys.argv[1])
from pngpixels import read
pts = [(x, y) for y, r in enumerate(read(sys.argv[2])) for x, p in enumerate(r)
       if min(p) > 232 or max(p) < 70]
cx, cy = int(sys.argv[3]), int(sys.argv[4])
sys.exit(0 if any(abs(x - cx) < 15 and abs(y - cy) < 15 for x, y in pts) else 1)
EOF
  else
    bad "ik --render wrote no picture"
  fi
  "$marey" ik --urdf "$panda" --tip panda_link8 --random 3 --render "$tmp/r.png" 2>"$tmp/err"
  [ $? -eq 2 ] || bad "ik --render with --random is not bad usage"
else
  skip_part "$panda is absent: the Panda's visuals were not drawn"
fi

finish "$failures"
