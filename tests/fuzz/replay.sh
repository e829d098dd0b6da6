#!/usr/bin/env bash
# Replays a fuzz target's committed corpus, then the inputs of ../shared/findings made for
# it (named fuzz_NAME-...), through replay_NAME (tests/fuzz/replay_main.c).
#   replay.sh REPLAY_BINARY NAME CORPUS_DIR SHARED_DIR
set -u
bin=$1 name=$2 corpus=$3 shared=$4
if [ -d "$corpus" ]; then
    "$bin" "$corpus" || exit 1
else
    echo "no committed corpus for fuzz_$name"
fi
if [ ! -d "$shared/findings" ]; then
    echo "SKIP: $shared/findings is absent: only the committed corpus was replayed"
    exit 77
fi
"$bin" --prefix "fuzz_$name-" "$shared/findings" || exit 1
