#!/usr/bin/env bash
# Runs marey's libFuzzer targets for as long as asked: the long runs that CI's 20 seconds
# per target cannot be.
#   scripts/fuzz.sh [TARGET|all] [SECONDS] [JOBS]
# TARGET: a tests/fuzz/fuzz_TARGET.c (gltf, bvh, obj, urdf, stl, mcl, json, image,
# gltf_images, clip), or all (the default), one after the other; SECONDS per target
# (default 1800); JOBS parallel fuzzing processes per target (default 1).
#
# Each run starts from the committed seeds (tests/fuzz/corpus/TARGET) plus, for the
# formats that have them, the sample files of ../shared (models, mocap, robots), copied
# into a fresh working corpus at run time and never committed; it uses the format's
# dictionary (tests/fuzz/dict/TARGET.dict). Crashes are written to
# build-fuzz/findings/TARGET/ (crash-*, leak-*, timeout-*): make each a regression test,
# then keep the input under tests/fuzz/corpus/TARGET. The last lines of each run (the
# executions per second and the coverage reached: libFuzzer's "cov:" edges and "ft:"
# features) are printed, and kept in build-fuzz/findings/TARGET/log.txt.
#
# To keep a minimised corpus after a long run (new inputs that add coverage, without the
# shared files): MAREY_FUZZ_MERGE=1 scripts/fuzz.sh TARGET SECONDS. Only inputs of at most
# MAREY_FUZZ_KEEP_BYTES (default 16384) are kept: the mutations of the large shared models
# are theirs, not the project's, and stay out of the repository.
# To go on past a finding instead of stopping at the first (libFuzzer's fork mode: each
# crash, leak or timeout is written and the run continues): MAREY_FUZZ_KEEP_GOING=1.
set -eu
root=$(cd "$(dirname "$0")/.." && pwd)
cd "$root"
target=${1:-all}
seconds=${2:-1800}
jobs=${3:-1}
shared=${MAREY_SHARED_DIR:-$root/../shared}
build=${MAREY_FUZZ_BUILD:-$root/build-fuzz}

command -v clang >/dev/null || { echo "fuzz: needs clang (scripts/deps.sh installs it)" >&2; exit 1; }
all=$(cd tests/fuzz && ls fuzz_*.c | sed 's/^fuzz_//; s/\.c$//')
if [ "$target" = all ]; then
    targets=$all
else
    echo "$all" | grep -qx "$target" || { echo "fuzz: no target '$target'; targets:" $all >&2; exit 2; }
    targets=$target
fi
case "$seconds" in '' | *[!0-9]*) echo "fuzz: SECONDS must be a whole number, not '$seconds'" >&2; exit 2 ;; esac

if [ ! -f "$build/CMakeCache.txt" ]; then
    CC=clang CXX=clang++ cmake -S . -B "$build" -DCMAKE_BUILD_TYPE=RelWithDebInfo -DMAREY_FUZZ=ON \
        -DMAREY_EXAMPLES=OFF >/dev/null
fi
cmake --build "$build" -j "$(nproc)" --target $(for t in $targets; do printf 'fuzz_%s ' "$t"; done) >/dev/null

# The shared files that seed each format (copied, never linked, so a mutation cannot
# reach the originals).
seed_shared() {
    local t=$1 dir=$2
    [ -d "$shared" ] || return 0
    case "$t" in
    gltf | gltf_images) find "$shared/models" -name '*.glb' -size -4M -exec cp {} "$dir"/ \; 2>/dev/null || true
        find "$shared/models" -name '*.gltf' -size -1M -exec cp {} "$dir"/ \; 2>/dev/null || true ;;
    bvh) find "$shared/mocap" -name '*.bvh' -size -2M -exec cp {} "$dir"/ \; 2>/dev/null || true ;;
    urdf) find "$shared/robots" -name '*.urdf' -size -1M -exec cp {} "$dir"/ \; 2>/dev/null || true ;;
    stl) find "$shared/robots" -iname '*.stl' -size -1M -exec cp {} "$dir"/ \; 2>/dev/null || true ;;
    obj) find "$shared/robots" "$shared/models" -iname '*.obj' -size -1M -exec cp {} "$dir"/ \; 2>/dev/null || true ;;
    esac
}

status=0
for t in $targets; do
    work=$(mktemp -d "${TMPDIR:-/tmp}/marey-fuzz-$t-XXXXXX")
    mkdir -p "$work/corpus" "$build/findings/$t"
    [ -d "tests/fuzz/corpus/$t" ] && cp -r "tests/fuzz/corpus/$t"/. "$work/corpus"/
    seed_shared "$t" "$work/corpus"
    dict=()
    [ -f "tests/fuzz/dict/$t.dict" ] && dict=(-dict="tests/fuzz/dict/$t.dict")
    mode=(-jobs="$jobs" -workers="$jobs")
    [ "${MAREY_FUZZ_KEEP_GOING:-0}" = 1 ] &&
        mode=(-fork="$jobs" -ignore_crashes=1 -ignore_timeouts=1 -ignore_ooms=1)
    echo "== fuzz_$t: $seconds s, $jobs job(s), $(ls "$work/corpus" | wc -l) seeds"
    rc=0
    "$build/tests/fuzz_$t" "$work/corpus" "${dict[@]}" -max_total_time="$seconds" -rss_limit_mb=2048 \
        -timeout=10 -print_final_stats=1 "${mode[@]}" \
        -artifact_prefix="$build/findings/$t/" >"$build/findings/$t/log.txt" 2>&1 || rc=$?
    [ "$jobs" -gt 1 ] && cat fuzz-*.log >>"$build/findings/$t/log.txt" 2>/dev/null && rm -f fuzz-*.log
    grep -E "^#[0-9]+.*(DONE|pulse)|stat::number_of_executed_units|stat::average_exec_per_sec|cov:" \
        "$build/findings/$t/log.txt" | tail -n 3
    found=$(find "$build/findings/$t" -name 'crash-*' -o -name 'leak-*' -o -name 'timeout-*' -o -name 'oom-*' | wc -l)
    if [ "$found" -gt 0 ]; then echo "fuzz_$t: $found finding(s)" >&2; [ "$rc" -ne 0 ] || rc=1; fi
    if [ "$rc" -ne 0 ]; then
        echo "fuzz_$t: exit $rc; findings in $build/findings/$t/" >&2
        status=1
    fi
    if [ "${MAREY_FUZZ_MERGE:-0}" = 1 ]; then
        # Only inputs the fuzzer made: the shared seeds are dropped before the merge.
        minimised=$(mktemp -d)
        (cd "$work/corpus" && for f in *; do [ -e "$shared" ] && find "$shared" -name "$f" -print -quit | grep -q . && rm -f "$f"; done) || true
        find "$work/corpus" -type f -size +"${MAREY_FUZZ_KEEP_BYTES:-16384}"c -delete
        "$build/tests/fuzz_$t" -merge=1 "$minimised" "tests/fuzz/corpus/$t" "$work/corpus" >/dev/null 2>&1 || true
        mkdir -p "tests/fuzz/corpus/$t"
        cp -n "$minimised"/* "tests/fuzz/corpus/$t"/ 2>/dev/null || true
        echo "fuzz_$t: tests/fuzz/corpus/$t now holds $(ls "tests/fuzz/corpus/$t" | wc -l) inputs"
        rm -rf "$minimised"
    fi
    rm -rf "$work"
done
exit $status
