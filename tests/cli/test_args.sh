#!/usr/bin/env bash
# The option table every command parses with: numbers are read whole (trailing garbage,
# words, inf and nan are bad usage, exit 2, the option and the text named), ranges are
# checked, --help lists every option, and -q, --json and -o mean the same everywhere.
# None of it needs a GPU: bad usage is found before any device is opened.
# usage: bash test_args.sh /path/to/marey [/path/to/shared]
set -u
MAREY=$1
T=$(mktemp -d)
trap 'rm -rf "$T"' EXIT
fails=0
fail() { echo "FAIL: $*"; fails=$((fails + 1)); }

# bad CMD OPTION VALUE [ARGS...]: exit 2 and "marey CMD: OPTION: 'VALUE' ..." on stderr
bad() {
    local cmd=$1 opt=$2 val=$3
    shift 3
    "$MAREY" "$cmd" "$@" "$opt" "$val" > "$T/out" 2> "$T/err"
    local rc=$?
    [ "$rc" -eq 2 ] || { fail "$cmd $opt '$val': exit $rc, wanted 2 ($(head -c 300 "$T/err"))"; return; }
    grep -qF -- "marey $cmd: $opt: '$val'" "$T/err" ||
        grep -qF -- "marey $cmd: $opt: '" "$T/err" ||
        fail "$cmd $opt '$val': the message does not name the option and the text: $(head -c 300 "$T/err")"
    [ ! -s "$T/out" ] || fail "$cmd $opt '$val': printed on stdout"
}

printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n' > "$T/tri.obj"
printf '{"joints": [{"name": "a"}, {"name": "b", "parent": "a", "translation": [0, 1, 0]}]}\n' > "$T/sk.json"

# ---- numbers with trailing garbage, words, non-finite values, out of range ----
bad convert --clip 1x "$T/tri.obj" "$T/x.glb"
bad convert --frame-time abc "$T/tri.obj" "$T/x.bvh"
bad convert --resample-rate 10x "$T/tri.obj" "$T/x.glb"
bad convert --resample-rate inf "$T/tri.obj" "$T/x.glb"
bad deform --time 5x "$T/tri.obj" -o "$T/x.obj"
bad deform --time nan "$T/tri.obj" -o "$T/x.obj"
bad deform --threads 2.5 "$T/tri.obj" -o "$T/x.obj"
bad deform --threads 65 "$T/tri.obj" -o "$T/x.obj"
bad demo --fps abc -o "$T/d"
bad demo --fps 0 -o "$T/d"
bad demo --still 1x -o "$T/d"
bad demo --size 10x -o "$T/d"
bad ffd --margin 0.1x init "$T/tri.obj" --divisions 2 -o "$T/l.json"
bad ffd --divisions 2,zz init "$T/tri.obj" -o "$T/l.json"
bad ik --random 10x --urdf "$T/none.urdf" --tip t
bad ik --target 0,zz,1 --urdf "$T/none.urdf" --tip t
bad ik --seed 5x --urdf "$T/none.urdf" --tip t --random 3
bad ik --max-iterations 1e3 --urdf "$T/none.urdf" --tip t --random 3
bad ik --restarts -1 --urdf "$T/none.urdf" --tip t --random 3
bad plot --samples 10x "$T/c.json"
bad plot --samples 1 "$T/c.json"
bad render --fps abc
bad render --fps 300
bad render --chrono 5x
bad render --chrono 0
bad render --onion 1x
bad render --start 1x
bad render --duration abc
bad render --duration -1
bad render --spread 2x
bad render --size 960x54o
bad rig --max-influences 4x "$T/tri.obj" --skeleton "$T/sk.json" -o "$T/x.glb"
bad rig --max-influences 17 "$T/tri.obj" --skeleton "$T/sk.json" -o "$T/x.glb"
bad rig --falloff 2x "$T/tri.obj" --skeleton "$T/sk.json" -o "$T/x.glb"
bad rig --prune 1 "$T/tri.obj" --skeleton "$T/sk.json" -o "$T/x.glb"
bad rig --threads 1x "$T/tri.obj" --skeleton "$T/sk.json" -o "$T/x.glb"
bad sample --times 0,zz "$T/tri.obj"
bad sample --times 0,inf "$T/tri.obj"
bad sample --influences 4x "$T/tri.obj"
# the exact wording of one of each kind
"$MAREY" render --fps abc 2> "$T/err"
grep -qx "marey render: --fps: 'abc' is not a number (see 'marey render --help')" "$T/err" ||
    fail "--fps abc message: $(cat "$T/err")"
"$MAREY" sample "$T/tri.obj" --times 0,zz 2> "$T/err"
grep -q "marey sample: --times: 'zz' in '0,zz' is not a number" "$T/err" || fail "--times message: $(cat "$T/err")"
"$MAREY" render --fps 300 2> "$T/err"
grep -q "marey render: --fps: '300' is not in (0, 240\]" "$T/err" || fail "--fps 300 message: $(cat "$T/err")"
"$MAREY" ik --random 10x --urdf x.urdf --tip t 2> "$T/err"
grep -q "marey ik: --random: '10x' is not a whole number\|marey ik: --random: '10x' is not a number" "$T/err" ||
    fail "--random message: $(cat "$T/err")"
"$MAREY" render --camera az=3x 2> "$T/err"; [ $? -eq 2 ] || fail "--camera az=3x must exit 2"
grep -q "'3x'" "$T/err" || fail "--camera az=3x message: $(cat "$T/err")"
"$MAREY" render --fps=abc 2> /dev/null; [ $? -eq 2 ] || fail "--fps=abc must exit 2"
"$MAREY" render --fps 2> "$T/err"; [ $? -eq 2 ] || fail "--fps without a value must exit 2"
grep -q "needs a value" "$T/err" || fail "--fps without a value: $(cat "$T/err")"
[ ! -e "$T/x.glb" ] && [ ! -e "$T/x.obj" ] && [ ! -e "$T/d" ] && [ ! -e "$T/l.json" ] ||
    fail "an output was written after a usage error"

# ---- --help: every command, every option of its table ----
for cmd in convert deform demo ffd ik info plot render rig sample; do
    "$MAREY" $cmd --help > "$T/help" 2> "$T/err" || fail "$cmd --help exits $?"
    grep -q "^usage: marey $cmd" "$T/help" || fail "$cmd --help: no usage line"
    grep -q "^options:" "$T/help" || fail "$cmd --help: no options"
    grep -q -- "-h, --help" "$T/help" || fail "$cmd --help lacks -h, --help"
    grep -q -- "-q, --quiet" "$T/help" || fail "$cmd --help lacks -q, --quiet"
    "$MAREY" $cmd -h > "$T/h2" 2> /dev/null && cmp -s "$T/help" "$T/h2" || fail "$cmd -h differs from --help"
    "$MAREY" $cmd --no-such-option > /dev/null 2> "$T/err"
    [ $? -eq 2 ] || fail "$cmd --no-such-option must exit 2"
    grep -q "unknown option '--no-such-option'" "$T/err" || fail "$cmd: unknown option message: $(cat "$T/err")"
done
check_help() { # CMD OPTION...: --help lists each
    local cmd=$1
    shift
    "$MAREY" "$cmd" --help > "$T/help"
    for o in "$@"; do grep -q -- "$o" "$T/help" || fail "$cmd --help lacks $o"; done
}
check_help convert "-o, --output" --bones --clip --frame-time --resample-rate
check_help deform "-o, --output" --twist --vortex --bend --taper --squash --ffd --time --threads
check_help demo "-o, --output" --size --fps --style --skeleton --format --still --no-film --json
check_help ffd "-o, --output" --divisions --basis --degree --margin --outside
check_help ik --urdf --base --tip --chain --target --solver --seed-pose --position-only --random --seed \
    --max-iterations --restarts --json
check_help info --json
check_help plot "-o, --output" --clip --joint --channel --derivative --samples --title --json
check_help render "-o, --output" --clip --fps --size --skinning --style --skeleton --chrono --trail \
    --spread --onion --camera --start --duration --json
check_help rig "-o, --output" --skeleton --weights --max-influences --falloff --prune --leaf-bones --threads --json
check_help sample "-o, --output" --clip --times --loop --normalize-rotations --skinning --influences --no-positions

# ---- warnings: one printer, "marey: warning: FILE: [line N: ]message"; -q silences it ----
printf 'v 0 0 0\nv 1 0 0\nv 0 1 0\nzz what is this\nf 1 2 3\n' > "$T/warn.obj"
"$MAREY" convert "$T/warn.obj" "$T/w.glb" > /dev/null 2> "$T/err" || fail "convert warn.obj exits $?"
grep -q "^marey: warning: $T/warn.obj: line 4: " "$T/err" || fail "no loader warning: $(cat "$T/err")"
"$MAREY" convert -q "$T/warn.obj" "$T/w2.glb" > /dev/null 2> "$T/err" || fail "convert -q exits $?"
[ ! -s "$T/err" ] || fail "-q printed: $(cat "$T/err")"
"$MAREY" sample "$T/warn.obj" > /dev/null 2> "$T/err" || fail "sample warn.obj exits $?"
grep -q "^marey: warning: $T/warn.obj: line 4: " "$T/err" || fail "sample: no loader warning: $(cat "$T/err")"
"$MAREY" sample -q "$T/warn.obj" > /dev/null 2> "$T/err"
[ ! -s "$T/err" ] || fail "sample -q printed: $(cat "$T/err")"
"$MAREY" ffd init "$T/warn.obj" --divisions 1 -o "$T/wl.json" 2> "$T/err" || fail "ffd warn.obj exits $?"
grep -q "^marey: warning: $T/warn.obj: line 4: " "$T/err" || fail "ffd: no loader warning: $(cat "$T/err")"
"$MAREY" ffd init "$T/warn.obj" --divisions 1 -q -o "$T/wl.json" 2> "$T/err"
[ ! -s "$T/err" ] || fail "ffd -q printed: $(cat "$T/err")"
# info lists the warnings in its output, not on stderr
"$MAREY" info "$T/warn.obj" > "$T/out" 2> "$T/err" || fail "info warn.obj exits $?"
grep -q "^warnings: 1" "$T/out" || fail "info does not list the warning: $(cat "$T/out")"
[ ! -s "$T/err" ] || fail "info printed the warning on stderr too"

# ---- --json: one JSON value on stdout ----
json_ok() { python3 -c 'import json, sys; json.load(open(sys.argv[1]))' "$1"; }
if command -v python3 > /dev/null; then
    "$MAREY" info --json "$T/tri.obj" > "$T/out" || fail "info --json exits $?"
    json_ok "$T/out" || fail "info --json is not JSON: $(head -c 300 "$T/out")"
    printf '{"curves": [{"keys": [{"time": 0, "value": 0}, {"time": 1, "value": 1}]}]}\n' > "$T/c.json"
    "$MAREY" plot "$T/c.json" -o "$T/c.svg" --json > "$T/out" || fail "plot --json exits $?"
    json_ok "$T/out" || fail "plot --json is not JSON: $(cat "$T/out")"
    grep -q '"output":' "$T/out" || fail "plot --json lacks output"
    awk 'BEGIN { for (i = 0; i <= 4; i++) for (k = 0; k < 6; k++)
                     printf "v %.4f %.4f %.4f\n", 0.2 * cos(k * 1.0472), 0.5 * i, 0.2 * sin(k * 1.0472);
                 for (i = 0; i < 4; i++) for (k = 0; k < 6; k++) {
                     a = 6 * i + k + 1; b = 6 * i + (k + 1) % 6 + 1;
                     printf "f %d %d %d\nf %d %d %d\n", a, a + 6, b + 6, a, b + 6, b } }' > "$T/tube.obj"
    "$MAREY" rig "$T/tube.obj" --skeleton "$T/sk.json" --weights euclid -o "$T/r.glb" --json > "$T/out" 2> "$T/err" ||
        fail "rig --json exits $?: $(cat "$T/err")"
    json_ok "$T/out" || fail "rig --json is not JSON: $(cat "$T/out")"
    grep -q '"vertices":30' "$T/out" || fail "rig --json: $(cat "$T/out")"
    grep -q "weights:" "$T/err" && fail "rig --json also printed the text report"
else
    echo "note: python3 is absent; the --json outputs are not parsed"
fi

# ---- -o and --output are the same option; convert takes OUT or -o OUT ----
"$MAREY" convert "$T/tri.obj" -o "$T/o1.glb" && [ -s "$T/o1.glb" ] || fail "convert -o"
"$MAREY" convert "$T/tri.obj" --output "$T/o2.glb" && cmp -s "$T/o1.glb" "$T/o2.glb" || fail "convert --output"
"$MAREY" convert "$T/tri.obj" "$T/o3.glb" -o "$T/o4.glb" 2> /dev/null; [ $? -eq 2 ] || fail "OUT and -o OUT must exit 2"
"$MAREY" sample "$T/tri.obj" --output "$T/s.json" && [ -s "$T/s.json" ] || fail "sample --output"

[ "$fails" -eq 0 ] || { echo "$fails failure(s)"; exit 1; }
echo "args: all checks passed"
