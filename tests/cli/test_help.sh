#!/usr/bin/env bash
# The help texts and the docs say what the code does: every option of a command's --help is
# on the command's page of docs/ (an option that three or more commands share, on any
# page); every exit status a command's --help names beyond 0, 1 and 2 is in README.md
# ("`marey CMD` exits N"); the axis a deformer's --help shows is its default; the formats
# that `info`, `sample` and `convert` name are those the loaders read; `plot --help` names
# PNG. Usage: test_help.sh /path/to/marey [shared-dir]
set -u
MAREY=${1:?usage: test_help.sh /path/to/marey [shared-dir]}
. "$(dirname "$0")/lib.sh"
ROOT=$(cd "$(dirname "$0")/../.." && pwd)
dir=$(mktemp -d "${TMPDIR:-/tmp}/marey-help-XXXXXX")
trap 'rm -rf "$dir"' EXIT
failures=0
fail() { echo "FAIL: $*"; failures=$((failures + 1)); }

commands=$("$MAREY" --help | awk '/^commands:/ {on = 1; next} on && /^  [a-z]/ {print $1}')
[ -n "$commands" ] || fail "marey --help lists no command"
# the page of docs/ that documents each command
page() {
    case $1 in
    info | sample) echo gltf.md ;;
    plot) echo curves.md ;;
    deform | ffd) echo deformers.md ;;
    rig | mesh) echo weights.md ;;
    view) echo viewer.md ;;
    compress) echo compression.md ;;
    *) echo "$1.md" ;;
    esac
}
options_of() { "$MAREY" "$1" --help | grep -oE '^  (-[a-zA-Z], )?--[a-z0-9-]+' | grep -oE -- '--[a-z0-9-]+'; }
for cmd in $commands; do options_of "$cmd"; done | sort | uniq -c | awk '$1 >= 3 {print $2}' >"$dir/shared"

# 1. every option documented
for cmd in $commands; do
    p="$ROOT/docs/$(page "$cmd")"
    [ -f "$p" ] || { fail "marey $cmd: no page docs/$(page "$cmd")"; continue; }
    for opt in $(options_of "$cmd"); do
        [ "$opt" = --help ] && continue
        grep -q -- "$opt\b" "$p" && continue
        if grep -qx -- "$opt" "$dir/shared" && grep -q -- "$opt\b" "$ROOT"/docs/*.md "$ROOT/README.md"; then
            continue
        fi
        fail "marey $cmd $opt is not in docs/$(page "$cmd")"
    done
done

# 2. exit statuses beyond 0, 1, 2 are in the README
for cmd in $commands; do
    text=$("$MAREY" "$cmd" --help | sed -n '/^Exit status:/,$p' | tr '\n' ' ')
    [ -n "$text" ] || { fail "marey $cmd --help says nothing of its exit status"; continue; }
    for code in $(printf '%s\n' "$text" | grep -oE '(^|[ ,:])[0-9]+ [a-z(]' | grep -oE '[0-9]+'); do
        case $code in 0 | 1 | 2) continue ;; esac
        grep -q "\`marey $cmd\` exits $code" "$ROOT/README.md" ||
            fail "marey $cmd exits $code (its --help says so), which README.md does not say"
    done
done

# 3. the axis a deformer's help shows is its default: the same output without it
"$MAREY" mesh bar -o "$dir/bar.obj" || fail "marey mesh bar exited $?"
for spec in "twist angle=40" "vortex angle=40" "bend angle=30" "taper scale=0.5" "squash s=0.8"; do
    flag=${spec%% *} keys=${spec#* }
    shown=$("$MAREY" deform --help | grep -oE -- "--$flag axis=[a-z-]+" | sed 's/.*axis=//')
    [ -n "$shown" ] || { fail "deform --help shows no axis for --$flag"; continue; }
    "$MAREY" deform "$dir/bar.obj" "--$flag" "$keys" -o "$dir/a.obj" -q &&
        "$MAREY" deform "$dir/bar.obj" "--$flag" "axis=$shown,$keys" -o "$dir/b.obj" -q ||
        { fail "deform --$flag exited $?"; continue; }
    cmp -s "$dir/a.obj" "$dir/b.obj" || fail "deform --help shows --$flag axis=$shown, which is not the default"
done

# 4. the formats named are the formats read
for ext in gltf glb bvh obj urdf; do
    for cmd in info sample convert; do
        "$MAREY" "$cmd" --help | head -n 6 | grep -q "\.$ext\|$ext|\||$ext" ||
            fail "marey $cmd --help does not name .$ext"
    done
    grep -q "IN\.([a-z|]*$ext" "$ROOT/docs/convert.md" || fail "docs/convert.md's usage does not name .$ext"
done
"$MAREY" plot --help | grep -qi "png" || fail "marey plot --help does not say it writes PNG"
finish "$failures"
