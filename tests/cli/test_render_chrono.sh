#!/usr/bin/env bash
# marey render --chrono N: the plate is framed to its subjects, time reads left to right,
# and the default trails follow different limbs.
#
# Poses fade with age (opacity 0.22 for the oldest up to 1 for the newest), so in each
# picture the strongly coloured pixels belong to the newest poses and the pale ones to
# the oldest: the newest must lie to the right of the oldest.
set -u
marey=$1
shared=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
here=$(cd "$(dirname "$0")" && pwd)
. "$here/lib.sh"
fox="$shared/models/Fox/Fox.glb"
walk="$shared/mocap/cmu_12_01_walk.bvh"
[ -f "$fox" ] && [ -f "$walk" ] || skip "the shared models and mocap are absent"
failures=0
bad() { echo "FAIL: $*"; failures=$((failures + 1)); }

# The Fox walks in place: its poses are spread the way it faces (−x in the file). No
# trails (--trail ""), so that the only warm colour is the fox.
"$marey" render "$fox" --clip Walk --chrono 6 --trail "" -o "$tmp/fox.png" 2>"$tmp/err"
rc=$?
if [ $rc -ne 0 ] && no_device "$tmp/err"; then
  skip "no EGL/OpenGL ES device: $(cat "$tmp/err")"
fi
[ $rc -eq 0 ] || bad "Fox chronophotograph: exit $rc: $(cat "$tmp/err")"
# The CMU subject walks across the floor: a side view of its path.
"$marey" render "$walk" --chrono 6 --trail Hips -o "$tmp/walk.png" 2>"$tmp/err" ||
  bad "walk chronophotograph: $(cat "$tmp/err")"
"$marey" render "$walk" --chrono 6 -o "$tmp/walk_trails.png" 2>"$tmp/err" ||
  bad "walk chronophotograph with the default trails: $(cat "$tmp/err")"
# With --size, the plate keeps the size asked for.
"$marey" render "$fox" --clip Walk --chrono 3 --size 320x240 -o "$tmp/fox_sized.png" 2>/dev/null ||
  bad "Fox chronophotograph with --size"

PYTHONPATH="$here" python3 - "$tmp" <<'EOF' || bad "the plates"
import sys
from pngpixels import read
tmp = sys.argv[1]

def centroid(pixels):
    return sum(x for _, x in pixels) / max(1, len(pixels))

fox = read(tmp + "/fox.png")
h, w = len(fox), len(fox[0])
assert w == 960 and h < 540, "the Fox plate is %dx%d: not framed to its subjects" % (w, h)
# The fox is the only warm colour on the grey floor: r − b, taken relative to the
# warmest pixel so that the test holds for any colour of the fox (clay or its texture).
warm = lambda p: p[0] - p[2]
top = max(warm(p) for row in fox for p in row)
assert top > 20, "no fox on the plate"
rows = [y for y, row in enumerate(fox) if sum(1 for p in row if warm(p) > 0.15 * top) > 3]
span = (max(rows) - min(rows) + 1) / h
print("Fox plate %dx%d, the poses span %.0f %% of its height" % (w, h, 100 * span))
assert span >= 0.4, "the Fox's poses span only %.0f %% of the plate's height" % (100 * span)
# Shading darkens every pose somewhere, so compare means: over the poses' width, the
# fox pixels in the right third are on average much warmer (newer, more opaque) than
# those in the left third.
fx = [(x, warm(p)) for row in fox for x, p in enumerate(row) if warm(p) > 0.05 * top]
x0, x1 = min(x for x, _ in fx), max(x for x, _ in fx)
third = (x1 - x0) / 3
left = [c for x, c in fx if x < x0 + third]
right = [c for x, c in fx if x > x1 - third]
ml, mr = sum(left) / max(1, len(left)), sum(right) / max(1, len(right))
print("Fox: mean warmth %.1f in the left third, %.1f in the right third" % (ml, mr))
assert mr > 1.5 * ml, "the Fox plate does not read left to right"

walk = read(tmp + "/walk.png")
w = len(walk[0])
# Bones are blue (0.10, 0.35, 0.85): b − r is large for the newest poses, small for the
# oldest; the Hips trail is red and the floor grey.
blue = lambda p: p[2] - p[0]
strong = [(y, x) for y, row in enumerate(walk) for x, p in enumerate(row) if blue(p) > 150]
pale = [(y, x) for y, row in enumerate(walk) for x, p in enumerate(row) if 15 < blue(p) < 60]
assert strong and pale, "no skeletons found on the walk plate"
print("walk: newest poses at x = %.0f, oldest at x = %.0f" % (centroid(strong), centroid(pale)))
assert centroid(strong) > centroid(pale) + 0.2 * w, "the walk plate does not read left to right"

sized = read(tmp + "/fox_sized.png")
assert (len(sized[0]), len(sized)) == (320, 240), "--size 320x240 was not kept"
EOF

# The default trails: three joints on different limbs (not three fingers of one hand).
"$marey" render "$walk" --chrono 4 --size 320x240 -o "$tmp/t.png" 2>"$tmp/err" || bad "trails run"
trails=$(sed -n 's/.*trails: \(.*\))$/\1/p' "$tmp/err")
echo "default trails: $trails"
case "$trails" in *Left*) ;; *) bad "no left-side joint among the trails: $trails" ;; esac
case "$trails" in *Right*) ;; *) bad "no right-side joint among the trails: $trails" ;; esac
case "$trails" in *Toe* | *Foot*) ;; *) bad "no foot among the trails: $trails" ;; esac
finish $failures
