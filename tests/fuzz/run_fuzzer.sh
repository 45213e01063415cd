#!/usr/bin/env bash
# Runs one fuzz target for a bounded time from its committed seed corpus.
# Usage: run_fuzzer.sh BINARY CORPUS_DIR SECONDS [SEED]
# SEED is libFuzzer's -seed: a fixed one (the build's default) makes a run
# reproducible, so that a CI failure is a change's and can be replayed; 0
# lets libFuzzer draw one, as a longer search for new findings should.
# The committed corpus is not changed: new inputs go to a scratch copy. A
# crash leaves its input as crash-* in the current folder, to be fixed and
# added to the corpus; the script then exits non-zero.
set -euo pipefail
binary=$1 corpus=$2 seconds=$3 seed=${4:-0}
[ -x "$binary" ] || { echo "no fuzz target $binary (is clang installed?)"; exit 1; }
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
mkdir "$work/corpus"
cp -r "$corpus"/. "$work/corpus/"
# A malloc the C libraries cannot satisfy returns NULL, as glibc's does
# (libhdf5 asks for 3x10^18 bytes on some corrupt files and copes); an
# unbounded C++ allocation still fails the target (bad_alloc is not an
# input error). Leaks in the libraries' global state are not findings.
export ASAN_OPTIONS=${ASAN_OPTIONS:-detect_leaks=0:allocator_may_return_null=1}
# Every seed first, alone: each must run clean.
"$binary" -runs=0 "$corpus" > "$work/log" 2>&1 || { cat "$work/log"; exit 1; }
status=0
"$binary" -seed="$seed" -max_total_time="$seconds" -timeout=10 -rss_limit_mb=2048 -max_len=65536 \
  -print_final_stats=1 -artifact_prefix="$PWD/" "$work/corpus" > "$work/log" 2>&1 || status=$?
# The run counts and, on a crash, its report.
if [ "$status" -ne 0 ]; then tail -n 80 "$work/log"; fi
grep -E "^(stat::|#[0-9]+ +DONE|INFO: seed corpus)" "$work/log" || true
exit "$status"
