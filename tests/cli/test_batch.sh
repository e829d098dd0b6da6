#!/usr/bin/env bash
# marey batch in its local pool, over the shared mocap files (linked into a folder of
# the test's): exit codes and messages, a malformed recipe named by file and key, a run
# with --jobs 2 checked by batch_check.py (outputs complete, report, contact sheet), the
# up-to-date rules, a deleted output and a corrupt input (only the missing task redone,
# the corrupt one failed with the loader's message, exit 1), and SIGTERM mid-run (no
# partial output, no scratch left, no command left running; a rerun does the rest).
# usage: bash test_batch.sh /path/to/marey /path/to/shared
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
[ -d "$SHARED/mocap" ] || skip "no shared mocap folder at '$SHARED/mocap'"

# err_has with fixed strings (lib.sh's takes patterns): the messages checked here hold dots,
# parentheses and brackets that must match as written.
err_has() { grep -qF -- "$1" "$T/err" || fail "stderr lacks '$1': $(head -c 400 "$T/err")"; }

# The rendering step needs a graphics device: without one the test cannot run.
if ! "$MAREY" render "$SHARED/mocap/rotation_first_root.bvh" --size 32x24 --duration 0 -o "$T/probe.png" 2> "$T/err"; then
    no_device "$T/err" && skip "no graphics device for marey render"
    fail "marey render failed: $(cat "$T/err")"
fi

cd "$T" || exit 1
mkdir in
names=""
for f in "$SHARED"/mocap/*.bvh; do
    ln -s "$f" "in/$(basename "$f")"
    names="$names $(basename "$f" .bvh)"
done
# NAME=STATUS for every input, the given ones overriding: all_but STATUS [NAME=STATUS...]
all_but() {
    local s=$1 n o
    shift
    for n in $names; do
        o="$n=$s"
        for x in "$@"; do case $x in "$n="*) o=$x ;; esac; done
        printf '%s\n' "$o"
    done
}
check() { # check OUT STEPS NAME=STATUS...
    python3 "$CHECK" "$@" || fail "batch_check $1 ($2)"
}

# ---- usage ----
expect 0 "help" -- "$MAREY" batch --help
grep -q "usage: marey batch" "$T/out" || fail "--help lacks the usage"
expect 2 "no recipe" -- "$MAREY" batch
err_has "missing RECIPE.json"
expect 2 "--jobs 0" -- "$MAREY" batch r.json --jobs 0
expect 2 "--jobs 2x" -- "$MAREY" batch r.json --jobs 2x
expect 2 "-o without --emit" -- "$MAREY" batch r.json -o x.sh
err_has "-o is for --emit"
expect 2 "--throttle without --emit slurm" -- "$MAREY" batch r.json --emit tasks --throttle 2
expect 2 "--emit and --report" -- "$MAREY" batch r.json --emit tasks --report
expect 1 "missing recipe" -- "$MAREY" batch none.json
err_has "none.json"

# ---- malformed recipes: each error names the file and the key ----
# bad JSON TEXT [schema]: marey refuses the recipe with TEXT on stderr; "schema": so does
# docs/batch.schema.json (checked below)
bad() {
    printf '%s\n' "$1" > bad.json
    [ "${3:-}" = schema ] && printf '%s\n' "$1" >> schema_bad.txt
    expect 1 "recipe $1" -- "$MAREY" batch bad.json
    err_has "bad.json"
    err_has "$2"
    [ ! -e badout ] || fail "a malformed recipe made its output folder"
}
bad '{"inputs": "in/*.bvh", "out": "badout", "steps": [' "bad.json:2:1: invalid JSON"
bad '[1, 2]' "expected a JSON object" schema
bad '{"inputs": "in/*.bvh", "out": "badout"}' "steps: missing required member" schema
bad '{"inputs": "in/*.bvh", "steps": [{"run": "convert", "to": "glb"}]}' "out: missing required member" schema
bad '{"out": "badout", "steps": [{"run": "convert", "to": "glb"}]}' "inputs: missing required member" schema
bad '{"inputs": "in/*.bvh", "out": "badout", "steps": []}' "steps: expected a non-empty array" schema
bad '{"inputs": "in/*.bvh", "out": "badout", "step": []}' "step: unknown member" schema
bad '{"inputs": "in/*.bvh", "out": "badout", "steps": [{"to": "glb"}]}' "steps[0].run: missing required member" schema
bad '{"inputs": "in/*.bvh", "out": "badout", "steps": [{"run": "convert", "to": "glb"}, {"run": "rendr", "to": "gif"}]}' "steps[1].run: unknown command 'rendr'"
bad '{"inputs": "in/*.bvh", "out": "badout", "steps": [{"run": "batch"}]}' "steps[0].run: 'batch' cannot be a step" schema
bad '{"inputs": "in/*.bvh", "out": "badout", "steps": [{"run": "render", "args": ["--size", 96], "to": "gif"}]}' "steps[0].args[1]: expected a string" schema
bad '{"inputs": "in/*.bvh", "out": "badout", "steps": [{"run": "render", "args": ["-o", "x.gif"], "to": "gif"}]}' "steps[0].args[0]: the output is the batch's" schema
bad '{"inputs": "in/*.bvh", "out": "badout", "steps": [{"run": "convert", "to": "g/b"}]}' "steps[0].to: expected a file extension" schema
bad '{"inputs": "in/*.bvh", "out": "badout", "steps": [{"run": "convert", "to": "glb", "colour": 1}]}' "steps[0].colour: unknown member" schema
bad '{"inputs": "in/*.bvh", "out": "badout", "steps": [{"run": "convert", "to": "glb"}, {"run": "compress", "to": "glb"}]}' "steps[1].to: steps 0 and 1 would both write STEM.glb"
bad '{"inputs": "in/*.bvh", "out": "badout", "steps": [{"run": "info"}, {"run": "convert", "from": 0, "to": "glb"}]}' "steps[1].from: step 0 writes no output"
bad '{"inputs": "in/*.bvh", "out": "badout", "steps": [{"run": "convert", "to": "glb", "from": 3}]}' "steps[0].from: expected \"input\""
bad '{"inputs": "in/*.bvh", "out": "badout", "steps": [{"run": "info", "stdout": true}]}' "steps[0].stdout: needs \"to\"" schema
bad '{"inputs": "in/*.fbx", "out": "badout", "steps": [{"run": "convert", "to": "glb"}]}' "inputs: 'in/*.fbx' matches no file"
bad '{"inputs": ["in/*.bvh", 3], "out": "badout", "steps": [{"run": "convert", "to": "glb"}]}' "inputs[1]: expected a string" schema
bad '{"list": "nolist.txt", "out": "badout", "steps": [{"run": "convert", "to": "glb"}]}' "list: 'nolist.txt': cannot open"
bad '{"inputs": "in/*.bvh", "list": "l.txt", "out": "badout", "steps": [{"run": "convert", "to": "glb"}]}' "give either inputs or list" schema
bad '{"inputs": "in/*.bvh", "out": "in", "steps": [{"run": "convert", "to": "bvh"}]}' "steps[0].to: in/cmu_12_01_walk.bvh would overwrite its input"
printf 'in/pirouette.bvh\n' > l2.txt
bad '{"list": "l2.txt", "out": "in/../in", "steps": [{"run": "info"}, {"run": "convert", "to": "bvh"}]}' "steps[1].to: in/../in/pirouette.bvh would overwrite its input"
printf 'batch.bvh\n' > l3.txt
bad '{"list": "l3.txt", "out": "badout", "steps": [{"run": "info", "args": ["--json"], "stdout": true, "to": "json"}]}' "steps[0].to: badout/batch.json is the report's name"
mkdir -p in2
ln -s "$SHARED/mocap/pirouette.bvh" in2/pirouette.bvh
bad '{"inputs": ["in/*.bvh", "in2/*.bvh"], "out": "badout", "steps": [{"run": "convert", "to": "glb"}]}' "would write the same outputs (badout/pirouette.*)"

# ---- docs/batch.schema.json agrees: it takes the recipes of this test and the docs' example,
# and refuses the malformed ones it can tell (not those that need the files or the steps'
# outputs)
ROOT="$(dirname "$CHECK")/../.."
if python3 -c "import jsonschema" 2> /dev/null; then
    cat > good.txt << 'EOF'
{"inputs": "in/*.bvh", "out": "o", "steps": [{"run": "compress", "to": "mcl"}, {"run": "info"}, {"run": "convert", "to": "glb"}]}
{"inputs": ["in/*.bvh", "x.bvh"], "out": "o", "steps": [{"run": "convert", "to": "glb", "suffix": "_a", "from": "input"}, {"run": "info", "args": ["--json"], "stdout": true, "to": "json", "from": 0}]}
{"list": "l.txt", "out": "o", "description": "d", "steps": [{"run": "render", "args": ["--size", "96x72"], "to": "gif", "description": "d"}]}
EOF
    python3 - "$ROOT/docs/batch.schema.json" "$ROOT/docs/batch_example.json" good.txt schema_bad.txt << 'PY' || fail "docs/batch.schema.json disagrees with marey batch"
import json, sys, jsonschema
schema = json.load(open(sys.argv[1]))
jsonschema.Draft202012Validator.check_schema(schema)
v = jsonschema.Draft202012Validator(schema)
good = [json.load(open(sys.argv[2]))] + [json.loads(l) for l in open(sys.argv[3])]
bad = [json.loads(l) for l in open(sys.argv[4])]
ok = True
for g in good:
    for e in v.iter_errors(g):
        print("the schema refuses %s: %s" % (json.dumps(g), e.message))
        ok = False
for b in bad:
    if v.is_valid(b):
        print("the schema takes %s" % json.dumps(b))
        ok = False
sys.exit(0 if ok and len(bad) >= 15 else 1)
PY
else
    skip_part "python3's jsonschema is not installed (Debian: python3-jsonschema): the schema is not checked"
fi

# ---- a pipeline with --jobs 2: to glTF, a check, a preview (docs/batch.md's example, which
# compresses too, runs in the docs' examples test; compressing is slow under the sanitizers) ----
cat > r.json << 'EOF'
{
  "description": "each clip as glTF, checked, and a preview",
  "inputs": "in/*.bvh",
  "out": "baked",
  "steps": [
    {"run": "convert", "to": "glb"},
    {"run": "info"},
    {"run": "render", "args": ["--size", "64x48", "--fps", "4", "--duration", "0.5"], "to": "gif"}
  ]
}
EOF
STEPS=glb,-,gif
expect 1 "--report before any run" -- "$MAREY" batch r.json --report
err_has "5 of 5 tasks have not run"
check baked $STEPS $(all_but pending)
expect 2 "--only an unknown input" -- "$MAREY" batch r.json --only in/nosuch.bvh
err_has "not an input of r.json"

expect 0 "batch --jobs 2" -- "$MAREY" batch r.json --jobs 2
err_has "5 tasks: 5 done, 0 up to date, 0 failed"
check baked $STEPS $(all_but done)
for f in baked/*.glb; do
    "$MAREY" info "$f" > /dev/null 2> "$T/err" || fail "marey info $f: $(cat "$T/err")"
done
"$MAREY" info baked/pirouette.glb --json > info.json
python3 -c '
import json, sys
d = json.load(open("info.json"))
assert len(d["clips"]) == 1 and d["clips"][0]["duration"] > 1, d["clips"]
' || fail "baked/pirouette.glb lacks its clip"

# Nothing to do: every task up to date, nothing rewritten.
ls -l --time-style=full-iso baked > before.txt
expect 0 "rerun" -- "$MAREY" batch r.json --jobs 2
err_has "5 tasks: 0 done, 5 up to date, 0 failed"
ls -l --time-style=full-iso baked | grep -v "batch.json\|index.html" > after.txt
grep -v "batch.json\|index.html" before.txt | diff - after.txt > /dev/null || fail "an up-to-date rerun rewrote outputs"
check baked $STEPS $(all_but skipped)
expect 0 "--report after the run" -- "$MAREY" batch r.json --report
check baked $STEPS $(all_but done)

# ---- the up-to-date rules, on a quick recipe (one convert) ----
cat > q.json << 'EOF'
{"inputs": "in/*.bvh", "out": "quick", "steps": [{"run": "convert", "to": "glb"}]}
EOF
expect 0 "quick" -- "$MAREY" batch q.json -j 2 -q
# A symbolic link's own time is not the file's: the rule reads the file the link names.
touch -h in/pybvh_test1.bvh
expect 0 "a link touched" -- "$MAREY" batch q.json -j 2
err_has "0 done, 5 up to date"
# A newer input: its task alone runs again.
rm in/rotation_first_root.bvh
cp "$SHARED/mocap/rotation_first_root.bvh" in/
expect 0 "a newer input" -- "$MAREY" batch q.json -j 2
err_has "1 done, 4 up to date"
rm in/rotation_first_root.bvh
ln -s "$SHARED/mocap/rotation_first_root.bvh" in/
sleep 0.05
touch q.json
expect 0 "the recipe touched" -- "$MAREY" batch q.json -j 2
err_has "5 done, 0 up to date"
# --force runs an up-to-date task; --only takes the input by another path too.
expect 0 "--force --only" -- "$MAREY" batch q.json --force --only "$SHARED/mocap/pirouette.bvh"
err_has "1 task: 1 done"
printf 'in/pirouette.bvh\n# a comment\n\n  in/pybvh_test2.bvh  \n' > l.txt
cat > ql.json << 'EOF'
{"list": "l.txt", "out": "quick_list", "steps": [{"run": "convert", "to": "glb"}, {"run": "info", "args": ["--json"], "stdout": true, "to": "json"}]}
EOF
expect 0 "a list file" -- "$MAREY" batch ql.json -j 2
python3 "$CHECK" quick_list glb,json pirouette=done pybvh_test2=done || fail "batch_check quick_list"
python3 -c 'import json; assert json.load(open("quick_list/pirouette.json"))["format"] == "glb"' ||
    fail "a stdout step's output is not the command's output"

# ---- a deleted output and a corrupt input ----
rm baked/pybvh_test1.gif
sleep 0.05
rm in/pybvh_test2.bvh
printf 'HIERARCHY\nROOT hip\n{\n  OFFSET 0 0 0\n  CHANNELS 6 Xposition\n' > in/pybvh_test2.bvh
expect 1 "a corrupt input" -- "$MAREY" batch r.json --jobs 2
err_has "5 tasks: 1 done, 3 up to date, 1 failed"
err_has "1 task failed:"
err_has "in/pybvh_test2.bvh (step 0, convert): marey convert: in/pybvh_test2.bvh:5:23: CHANNELS 6 lists only 1"
check baked $STEPS $(all_but skipped pybvh_test1=done "pybvh_test2=failed:in/pybvh_test2.bvh:5:")
expect 1 "--report with a failed task" -- "$MAREY" batch r.json --report
err_has "1 task failed:"
check baked $STEPS $(all_but done "pybvh_test2=failed:in/pybvh_test2.bvh:5:")
# Still failing on the next run (a failed task is never up to date), and still exit 1.
expect 1 "the failure again" -- "$MAREY" batch r.json --jobs 2
err_has "0 done, 4 up to date, 1 failed"

# ---- SIGTERM to the pool mid-run ----
# Two of the clips (the smaller ones), one task at a time: stopped once the first is done.
rm in/pybvh_test2.bvh
ln -s "$SHARED/mocap/pybvh_test2.bvh" in/pybvh_test2.bvh
printf 'in/pybvh_test2.bvh\nin/rotation_first_root.bvh\n' > k.txt
sed 's/"baked"/"killed"/; s/"inputs": "in\/\*.bvh"/"list": "k.txt"/' r.json > k.json
grep -q '"list": "k.txt"' k.json || fail "k.json: $(cat k.json)"
"$MAREY" batch k.json --jobs 1 > /dev/null 2> kill.err &
pid=$!
# Until the first task is done (its record written), then at once.
for _ in $(seq 200); do
    [ -n "$(ls killed/.batch/*.json 2> /dev/null)" ] && break
    sleep 0.05
done
kill -TERM $pid
wait $pid
rc=$?
[ "$rc" -eq 143 ] || fail "SIGTERM: exit $rc, wanted 143 ($(cat kill.err))"
grep -q "stopped by signal 15" kill.err || fail "SIGTERM: no message: $(cat kill.err)"
sleep 0.2
if ps -eo args | grep -F -- "$T/killed" | grep -v grep > /dev/null ||
    ps -eo args | grep -F -- "killed/.batch/run-" | grep -v grep > /dev/null; then
    fail "a step's command outlived the pool"
fi
left=$(find killed -path '*/run-*' -o -name '*.tmp*' | head -3)
[ -z "$left" ] || fail "SIGTERM left scratch files: $left"
done_now=0
for f in killed/*; do
    python3 -c '
import sys
sys.path.insert(0, sys.argv[2])
import batch_check
sys.exit(0 if batch_check.complete(sys.argv[1]) else 1)
' "$f" "$(dirname "$CHECK")" || fail "SIGTERM left a partial output: $f"
    done_now=$((done_now + 1))
done
[ "$done_now" -lt 4 ] || fail "SIGTERM came too late to test anything (all $done_now outputs there)"
expect 0 "the rerun after SIGTERM" -- "$MAREY" batch k.json --jobs 2
err_has "2 tasks: 1 done, 1 up to date, 0 failed"
check killed $STEPS pybvh_test2=skipped rotation_first_root=done

finish "$fails"
