#!/usr/bin/env bash
# marey render --onion K: the current pose stays whole under its ghosts.
#
# The same frames are rendered with and without ghosts (same range, hence the same
# camera). Over the pixels the current pose covers without ghosts, the ghosts may only
# tint it: each ghost blends at most 0.35·2/3 ≈ 0.23 of its colour (cmd_render.c), and
# a pixel of the pose sees at most the two nearest ghosts (one on each side in time, each
# blending only its nearest layer), so a channel moves by at most
# 255·(1 − (1 − 0.23)(1 − 0.12)) ≈ 82. A pose hidden behind a ghost's depth, or ghosts
# drawn inside out over it, shows the ghost and the floor instead: differences past 100.
set -u
marey=$1
shared=$2
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
here=$(cd "$(dirname "$0")" && pwd)
. "$here/lib.sh"
fox="$shared/models/Fox/Fox.glb"
[ -f "$fox" ] || skip "$fox is absent (the shared models)"
failures=0
bad() { echo "FAIL: $*"; failures=$((failures + 1)); }

mkdir -p "$tmp/plain" "$tmp/onion"
"$marey" render "$fox" --clip Run --start 0.8 --duration 0.4 --size 320x240 --quiet \
  -o "$tmp/plain/%02d.png" 2>"$tmp/err"
rc=$?
if [ $rc -ne 0 ] && no_device "$tmp/err"; then
  skip "no EGL/OpenGL ES device: $(cat "$tmp/err")"
fi
[ $rc -eq 0 ] || bad "render without ghosts: exit $rc: $(cat "$tmp/err")"
"$marey" render "$fox" --clip Run --start 0.8 --duration 0.4 --size 320x240 --quiet --onion 2 \
  -o "$tmp/onion/%02d.png" 2>"$tmp/err" || bad "render --onion 2: $(cat "$tmp/err")"

# The middle frame (t = 1.0 s) has ghosts on both sides.
PYTHONPATH="$here" python3 - "$tmp/plain/06.png" "$tmp/onion/06.png" <<'EOF' || bad "onion frame"
import sys
from pngpixels import read
A, B = read(sys.argv[1]), read(sys.argv[2])
# The fox is the only warm colour (r - b > 25) on the grey studio floor.
pose = [(y, x) for y, row in enumerate(A) for x, p in enumerate(row) if p[0] - p[2] > 25]
assert len(pose) > 1000, "the fox covers %d pixels only" % len(pose)
d = sorted(max(abs(A[y][x][c] - B[y][x][c]) for c in range(3)) for y, x in pose)
print("pose pixels %d, change: median %d, 95th percentile %d, max %d"
      % (len(d), d[len(d) // 2], d[int(0.95 * len(d))], d[-1]))
assert d[-1] <= 82, "some pixels of the current pose are hidden or replaced (max change %d)" % d[-1]
# Ghosts differ from the pose somewhere: they are drawn at all.
changed = sum(1 for v in d if v > 4)
assert changed > len(d) // 20, "the ghosts are not drawn (%d pixels changed)" % changed
EOF

# A golden image of that frame (tests/golden/render_fox_onion.png), with the tolerances of
# the other golden images (tests/render/test_render_golden.c: another Mesa or a GPU moves
# silhouettes and rounds the lighting a little, so a pixel differs only beyond 40 of 255,
# and at most 1.5 % of pixels may, with a mean difference under 3 levels). After an
# intended change of the renderer: MAREY_UPDATE_GOLDEN=1 ctest -R cli.render_onion, then
# look at the image before committing it.
golden="$here/../golden/render_fox_onion.png"
if [ -n "${MAREY_UPDATE_GOLDEN:-}" ] && [ "${MAREY_UPDATE_GOLDEN}" != 0 ]; then
  cp "$tmp/onion/06.png" "$golden" && echo "wrote $golden"
else
  PYTHONPATH="$here" python3 - "$tmp/onion/06.png" "$golden" <<'EOF' || bad "the onion frame differs from $golden"
import sys
from pngpixels import read
a, b = read(sys.argv[1]), read(sys.argv[2])
assert (len(a), len(a[0])) == (len(b), len(b[0])), "sizes differ"
n = over = total = 0
for ra, rb in zip(a, b):
    for pa, pb in zip(ra, rb):
        d = max(abs(x - y) for x, y in zip(pa, pb))
        total += sum(abs(x - y) for x, y in zip(pa, pb)) / 3.0
        over += d > 40
        n += 1
print("golden: mean %.3f, %.3f %% of pixels over 40" % (total / n, 100.0 * over / n))
assert over <= 0.015 * n and total / n <= 3.0
EOF
fi

# Ghosts come from the clip, not only from the rendered range: one frame still has them.
"$marey" render "$fox" --clip Run --start 1 --duration 0 --size 320x240 --quiet \
  -o "$tmp/one.png" 2>"$tmp/err" || bad "one frame: $(cat "$tmp/err")"
"$marey" render "$fox" --clip Run --start 1 --duration 0 --size 320x240 --quiet --onion 2 \
  -o "$tmp/one_onion.png" 2>"$tmp/err" || bad "one frame --onion 2: $(cat "$tmp/err")"
cmp -s "$tmp/one.png" "$tmp/one_onion.png" && bad "a single frame with --onion 2 shows no ghosts"
finish $failures
