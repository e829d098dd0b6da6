#!/usr/bin/env bash
# The committed figures of docs/ are current: scripts/docs_figures.sh makes them again into
# a scratch folder, and each must match the committed file, an SVG byte for byte (the
# plots are text, deterministic), a PNG within the tolerance of the golden-image tests
# (tests/demo/test_demo.c): a pixel differs when a channel differs by more than 40 of 255,
# and a figure matches when at most 1.5 % of its pixels differ and the mean difference is
# below 3 levels, which absorbs what another Mesa version or GPU changes at edges and in
# the lighting while a real change (another time, pose or style) fails. Every figure in
# docs/ must come from the script, but docs/viewer.png and docs/web.png (a window's and a
# browser's screenshots: the script says why). After a change that moves a figure: scripts/docs_figures.sh docs build/marey
# Usage: test_docs_figures.sh /path/to/marey [shared-dir]
set -u
MAREY=${1:?usage: test_docs_figures.sh /path/to/marey [shared-dir]}
SHARED=${2:-}
. "$(dirname "$0")/lib.sh"
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
[ -n "$SHARED" ] && [ -d "$SHARED/models" ] || skip "the shared data folder is absent: the figures draw its models"
command -v python3 >/dev/null || skip "python3 is not installed: the PNG figures cannot be compared"
dir=$(mktemp -d "${TMPDIR:-/tmp}/marey-figures-XXXXXX")
trap 'rm -rf "$dir"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

bash "$ROOT/scripts/docs_figures.sh" "$dir/figs" "$MAREY" "$SHARED" 2>"$dir/err"
rc=$?
pngs=yes
if [ "$rc" != 0 ]; then
    if no_device "$dir/err"; then
        skip_part "no graphics device: only the SVG figures were compared"
        pngs=no
    else
        fail "scripts/docs_figures.sh exited $rc: $(tail -n 5 "$dir/err")"
    fi
fi

for f in "$ROOT"/docs/*.svg "$ROOT"/docs/*.png; do
    name=$(basename "$f")
    # window and browser screenshots (the script says why they are left out)
    case "$name" in viewer.png | web.png) continue ;; esac
    case "$name" in *.png) [ "$pngs" = yes ] || continue ;; esac
    made="$dir/figs/$name"
    if [ ! -f "$made" ]; then
        fail "docs/$name is not made by scripts/docs_figures.sh"
    elif [ "${name%.svg}" != "$name" ]; then
        cmp -s "$f" "$made" || fail "docs/$name is not what scripts/docs_figures.sh makes now (run it on docs/)"
    elif ! cmp -s "$f" "$made"; then
        verdict=$(python3 - "$ROOT/tests/cli" "$f" "$made" <<'PY'
import sys
sys.path.insert(0, sys.argv[1])
import pngpixels
a, b = pngpixels.read(sys.argv[2]), pngpixels.read(sys.argv[3])
if len(a) != len(b) or len(a[0]) != len(b[0]):
    print("size %dx%d, now %dx%d" % (len(a[0]), len(a), len(b[0]), len(b)))
    sys.exit(0)
tot = over = n = 0
for ra, rb in zip(a, b):
    for pa, pb in zip(ra, rb):
        d = [abs(x - y) for x, y in zip(pa, pb)]
        tot += sum(d)
        over += max(d) > 40
        n += 1
mean, frac = tot / (3.0 * n), over / float(n)
print("ok" if frac <= 0.015 and mean < 3 else "%.2f%% of the pixels differ, mean %.2f levels" % (100 * frac, mean))
PY
)
        [ "$verdict" = ok ] || fail "docs/$name is not what scripts/docs_figures.sh makes now: $verdict"
    fi
done
for made in "$dir"/figs/*; do
    [ -f "$ROOT/docs/$(basename "$made")" ] || fail "scripts/docs_figures.sh makes $(basename "$made"), which docs/ lacks"
done
finish "$failures"
