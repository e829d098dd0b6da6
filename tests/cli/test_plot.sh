#!/usr/bin/env bash
# marey plot: exit codes, the SVG produced, errors naming the file and the JSON path, and
# no output left behind on failure. Usage: test_plot.sh /path/to/marey [shared-dir]
set -u
MAREY=${1:?usage: test_plot.sh /path/to/marey}
dir=$(mktemp -d "${TMPDIR:-/tmp}/marey-plot-XXXXXX")
trap 'rm -rf "$dir"' EXIT
fail() { echo "FAIL: $*" >&2; exit 1; }
. "$(dirname "$0")/lib.sh"

cat >"$dir/good.json" <<'JSON'
{"curves": [
  {"name": "x", "tangents": "catmull-rom",
   "keys": [{"time": 0, "value": 0}, {"time": 0.3, "value": 1}, {"time": 1.4, "value": -0.5}, {"time": 2, "value": 0.5}]},
  {"name": "ease", "interpolation": "bezier", "ease": "in-out",
   "keys": [{"time": 0, "value": 0}, {"time": 2, "value": 1}]}
]}
JSON

# 1. a good file: exit 0, an SVG with both curves, the path printed
out=$("$MAREY" plot "$dir/good.json" -o "$dir/good.svg" --derivative --samples 200) || fail "plot exited $?"
[ -s "$dir/good.svg" ] || fail "no SVG written"
[ "$out" = "$dir/good.svg" ] || fail "printed '$out'"
head -c 200 "$dir/good.svg" | grep -q "<svg" || fail "not an SVG"
tail -c 20 "$dir/good.svg" | grep -q "</svg>" || fail "SVG not complete"
grep -q ">x</text>" "$dir/good.svg" || fail "legend lacks curve x"
grep -q ">ease</text>" "$dir/good.svg" || fail "legend lacks curve ease"
grep -q "<polyline" "$dir/good.svg" || fail "no curve drawn"
grep -q "d/dt" "$dir/good.svg" || fail "no derivative panel"
if command -v python3 >/dev/null; then
    python3 -c "import sys, xml.etree.ElementTree as E; E.parse(sys.argv[1])" "$dir/good.svg" ||
        fail "SVG is not well-formed XML"
else
    skip_part "python3 is not installed; the SVG was not parsed as XML"
fi

# 2. default output name: FILE.json -> FILE.svg
"$MAREY" plot "$dir/good.json" >/dev/null || fail "plot (default name) exited $?"
[ -s "$dir/good.svg" ] || fail "default output missing"

# 3. a bad file: non-zero, the file and JSON path in the message, no output
cat >"$dir/bad.json" <<'JSON'
{"curves": [{"keys": [{"time": 0, "value": 0}]},
            {"keys": [{"time": 0, "value": 0}, {"time": 1, "value": 1}, {"time": 2, "value": 1}, {"time": 1.5, "value": 0}]}]}
JSON
err=$("$MAREY" plot "$dir/bad.json" -o "$dir/bad.svg" 2>&1 >/dev/null)
rc=$?
[ $rc -eq 1 ] || fail "bad file: exit $rc, expected 1"
echo "$err" | grep -q "bad.json" || fail "message lacks the file: $err"
echo "$err" | grep -q "curves\[1\].keys\[3\].time" || fail "message lacks the JSON path: $err"
echo "$err" | grep -q "times must increase" || fail "message lacks the reason: $err"
[ ! -e "$dir/bad.svg" ] || fail "output left behind"
ls "$dir" | grep -q "tmp" && fail "temporary file left behind"

# 4. malformed JSON: line and column
printf '{"curves": [\n  {"keys": [}\n]}\n' >"$dir/broken.json"
err=$("$MAREY" plot "$dir/broken.json" -o "$dir/broken.svg" 2>&1 >/dev/null) && fail "broken JSON accepted"
echo "$err" | grep -q "broken.json:2:" || fail "no line in: $err"
[ ! -e "$dir/broken.svg" ] || fail "output left behind for broken JSON"

# 5. usage errors exit 2; a missing file exits 1
"$MAREY" plot >/dev/null 2>&1; [ $? -eq 2 ] || fail "no argument: expected exit 2"
"$MAREY" plot "$dir/good.json" --samples zero >/dev/null 2>&1; [ $? -eq 2 ] || fail "bad --samples: expected 2"
"$MAREY" plot "$dir/nothere.json" -o "$dir/x.svg" >/dev/null 2>&1; [ $? -eq 1 ] || fail "missing file: expected 1"
"$MAREY" plot --help | grep -q "usage: marey plot" || fail "no help"

# 6. marey demo writes its figures with no input
"$MAREY" demo --no-film --size 320x180 --quiet -o "$dir/demo/sub" >"$dir/demo.txt" || fail "demo exited $?"
n=$(grep -c '\.svg$' "$dir/demo.txt")
[ "$n" -ge 4 ] || fail "demo wrote $n figures"
while read -r f; do [ -s "$f" ] || fail "demo listed $f but it is empty"; done <"$dir/demo.txt"
echo "ok"
finish 0
