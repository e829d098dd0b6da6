#!/usr/bin/env bash
# marey batch --emit tasks run by GNU parallel (-j 2) over the shared mocap files (linked
# into a folder of the test's, one under a name with a space and a quote, so that the
# commands' quoting is tested): the outputs, the report that --report collects from the
# tasks' records, the contact sheet; a second pass does nothing; a corrupt input fails
# its task alone, with the loader's message, and parallel and --report exit non-zero.
# usage: bash test_batch_parallel.sh /path/to/marey /path/to/shared
set -u
MAREY=$1
SHARED=${2:-}
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }
. "$(dirname "$0")/lib.sh"
CHECK="$(cd "$(dirname "$0")" && pwd)/batch_check.py"
command -v python3 > /dev/null 2>&1 || skip "python3 is not installed (the report checks)"
command -v parallel > /dev/null 2>&1 || skip "GNU parallel is not installed (Debian: parallel)"
parallel --version 2> /dev/null | grep -q "GNU parallel" || skip "'parallel' is not GNU parallel"
[ -d "$SHARED/mocap" ] || skip "no shared mocap folder at '$SHARED/mocap'"
if ! "$MAREY" render "$SHARED/mocap/rotation_first_root.bvh" --size 32x24 --duration 0 -o "$T/probe.png" 2> "$T/err"; then
    no_device "$T/err" && skip "no graphics device for marey render"
    fail "marey render failed: $(cat "$T/err")"
fi

cd "$T" || exit 1
mkdir in
for f in "$SHARED"/mocap/*.bvh; do ln -s "$f" "in/$(basename "$f")"; done
ln -s "$SHARED/mocap/rotation_first_root.bvh" "in/it's a turn.bvh"
cat > r.json << 'EOF'
{
  "inputs": "in/*.bvh",
  "out": "out",
  "steps": [
    {"run": "convert", "to": "glb"},
    {"run": "render", "args": ["--size", "96x72", "--chrono", "4"], "to": "png"}
  ]
}
EOF
STEPS=glb,png
names=(cmu_12_01_walk "it's a turn" pirouette pybvh_test1 pybvh_test2 rotation_first_root)
# check_out STATUS [NAME=STATUS...]: batch_check with every task's status, the given ones
# overriding
check_out() {
    local s=$1 n o x expected=()
    shift
    for n in "${names[@]}"; do
        o="$n=$s"
        for x in "$@"; do case $x in "$n="*) o=$x ;; esac; done
        expected+=("$o")
    done
    python3 "$CHECK" out $STEPS "${expected[@]}"
}

"$MAREY" batch r.json --emit tasks > tasks.txt 2> err.txt || fail "--emit tasks: $(cat err.txt)"
[ "$(wc -l < tasks.txt)" -eq 6 ] || fail "--emit tasks: $(wc -l < tasks.txt) lines, wanted 6"
grep -v "^cd '.*' && '.*' batch '.*r.json' --jobs 1 --only 'in/" tasks.txt && fail "--emit tasks: an odd line"
grep -qF "'in/it'\\''s a turn.bvh'" tasks.txt || fail "--emit tasks: the quote is not escaped: $(cat tasks.txt)"
"$MAREY" batch r.json --emit tasks -o tasks2.txt 2> err.txt || fail "--emit tasks -o: $(cat err.txt)"
cmp -s tasks.txt tasks2.txt || fail "--emit tasks -o wrote something else than stdout"
[ ! -e out ] || fail "--emit tasks made the output folder"

# From another folder: the commands are self-contained.
mkdir elsewhere
(cd elsewhere && parallel -j 2 < ../tasks.txt > ../par.out 2> ../par.err) || fail "parallel: exit $? ($(head -c 600 par.err))"
[ ! -e out/batch.json ] || fail "a task run wrote the batch's report"
[ -z "$(ls elsewhere)" ] || fail "the tasks wrote into the folder they were started from"
"$MAREY" batch r.json --report 2> err.txt || fail "--report: exit $? ($(cat err.txt))"
check_out done || fail "batch_check after parallel"

# Nothing left to do.
parallel -j 2 < tasks.txt > par.out 2> par.err || fail "parallel, second pass: $(head -c 600 par.err)"
[ "$(grep -c "1 task: 0 done, 1 up to date" par.err)" -eq 6 ] || fail "second pass: $(cat par.err)"

# A corrupt input: its task fails, the others are up to date.
rm in/pybvh_test1.bvh
printf 'HIERARCHY\nROOT hip\n{\n  OFFSET 0 0\n' > in/pybvh_test1.bvh
parallel -j 2 < tasks.txt > par.out 2> par.err
rc=$?
[ "$rc" -eq 1 ] || fail "parallel with a corrupt input: exit $rc, wanted 1 (one job failed)"
grep -qF "in/pybvh_test1.bvh (step 0, convert): marey convert: in/pybvh_test1.bvh:4:" par.err ||
    fail "the failure is not listed: $(cat par.err)"
"$MAREY" batch r.json --report 2> err.txt
rc=$?
[ "$rc" -eq 1 ] || fail "--report with a failed task: exit $rc, wanted 1"
grep -q "1 task failed" err.txt || fail "--report does not list the failure: $(cat err.txt)"
check_out done "pybvh_test1=failed:in/pybvh_test1.bvh:4:" ||
    fail "batch_check with a failed task"

finish "$fails"
