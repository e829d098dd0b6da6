#!/usr/bin/env bash
# Every example of the docs runs as written: each line that starts with `marey ` (or
# `$ marey `, or `xvfb-run -a marey ` for the viewer) inside a ```sh block of README.md or docs/*.md is run, file by file in file
# order, with the built marey in place of `marey`, from a scratch folder laid out as a
# clone is: docs/ copied, an empty out/, and ../shared next to it. A line ending in a
# backslash continues on the next. A line ending in `# not run: REASON` is listed, not
# run. An example that fails fails the test with its file, line and output; an example
# that cannot open a graphics device is skipped (no_device). The examples must leave
# docs/ as it was (outputs go to out/). Also: README.md links every page of docs/ and
# names every command of `marey --help`.
# Usage: test_docs_examples.sh /path/to/marey [shared-dir]
set -u
MAREY=${1:?usage: test_docs_examples.sh /path/to/marey [shared-dir]}
SHARED=${2:-}
. "$(dirname "$0")/lib.sh"
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
MAREY=$(cd "$(dirname "$MAREY")" && pwd)/$(basename "$MAREY")
case "$SHARED" in /*) ;; ?*) SHARED=$(cd "$SHARED" 2>/dev/null && pwd) ;; esac
[ -n "$SHARED" ] && [ -d "$SHARED/models" ] || skip "the shared data folder is absent (${SHARED:-not given}): the examples read it"

dir=$(mktemp -d "${TMPDIR:-/tmp}/marey-docs-XXXXXX")
trap 'rm -rf "$dir"' EXIT
mkdir -p "$dir/bin"
ln -s "$MAREY" "$dir/bin/marey"
# `xvfb-run -a` in an example runs through tests/cli/xvfb_run.sh, which has no race on the
# display number with the viewer tests that ctest -j runs beside this one.
ln -s "$ROOT/tests/cli/xvfb_run.sh" "$dir/bin/xvfb-run"
ln -s "$SHARED" "$dir/shared"
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

# The README's links and command table.
for page in "$ROOT"/docs/*.md; do
    name=$(basename "$page")
    grep -q "(docs/$name)" "$ROOT/README.md" || fail "README.md does not link docs/$name"
done
for cmd in $("$MAREY" --help | awk '/^commands:/ {on = 1; next} on && /^  [a-z]/ {print $1}'); do
    grep -q "^| \`marey $cmd\` |" "$ROOT/README.md" || fail "README.md's table of commands lacks marey $cmd"
done

# The examples: "LINE<TAB>COMMAND" for each, continuation lines joined.
examples() {
    awk '
        /^ *```/ { if (inb) inb = 0; else inb = ($0 ~ /^ *```sh[ \t]*$/); cont = 0; next }
        !inb { next }
        { line = $0; sub(/^ +/, "", line) }
        cont { cmd = cmd " " line; start_more(); next }
        { sub(/^\$ /, "", line) }
        line ~ /^(xvfb-run -a )?marey / { n = NR; cmd = line; start_more() }
        function start_more() {
            if (cmd ~ /\\$/) { sub(/\\$/, "", cmd); cont = 1 }
            else { cont = 0; printf "%d\t%s\n", n, cmd }
        }
    ' "$1"
}

# docs/ as it was when the test started: the copy each file's examples run beside, and
# what they must leave it as
cp -r "$ROOT/docs" "$dir/docs"
ran=0 not_run=""
for doc in "$ROOT/README.md" "$ROOT"/docs/*.md; do
    rel=${doc#"$ROOT"/}
    list=$(examples "$doc")
    [ -n "$list" ] || continue
    # a fresh clone-like folder per file: examples build on earlier ones of the same file
    work="$dir/clone"
    rm -rf "$work"
    mkdir -p "$work/out"
    cp -r "$dir/docs" "$work/docs"
    while IFS="$(printf '\t')" read -r line cmd; do
        case "$cmd" in
        *"# not run:"*)
            not_run="$not_run
  $rel:$line: ${cmd##*# not run: }"
            continue ;;
        esac
        asan=${ASAN_OPTIONS:-}
        case "$cmd" in
        xvfb-run*)
            if ! command -v Xvfb >/dev/null; then
                skip_part "$rel:$line: Xvfb (Debian xvfb) is not installed: $cmd"
                continue
            fi
            # the GL driver of a window leaks at exit (as in test_view.sh)
            asan=${asan:+$asan:}detect_leaks=0 ;;
        esac
        start=$(date +%s.%N)
        (cd "$work" && PATH="$dir/bin:$PATH" ASAN_OPTIONS=$asan timeout 300 bash -c "$cmd" </dev/null >"$dir/stdout" 2>"$dir/stderr")
        rc=$?
        secs=$(awk -v a="$start" -v b="$(date +%s.%N)" 'BEGIN { printf "%.1f", b - a }')
        if [ "$rc" -ne 0 ] && no_device "$dir/stderr"; then
            skip_part "$rel:$line: no graphics device: $cmd"
        elif [ "$rc" -ne 0 ]; then
            fail "$rel:$line: exit $rc: $cmd
--- stdout
$(tail -n 20 "$dir/stdout")
--- stderr
$(tail -n 20 "$dir/stderr")"
        else
            echo "ok ${secs}s $rel:$line: $cmd"
            ran=$((ran + 1))
        fi
    done <<EOF
$list
EOF
    diff -r "$dir/docs" "$work/docs" >"$dir/diff" 2>&1 ||
        fail "$rel: its examples changed docs/ (outputs belong in out/):
$(head -n 20 "$dir/diff")"
done
[ "$ran" -gt 0 ] || fail "no example found"
echo "$ran example(s) ran"
[ -z "$not_run" ] || echo "not run (by their own comment):$not_run"
finish "$failures"
