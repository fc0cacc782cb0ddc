#!/usr/bin/env bash
# Fuzzes the record parsers and FMU-state deserialisation (docs/RELIABILITY.md, "Fuzzing"):
# every cargo-fuzz target in fuzz/ runs for SECONDS (default 60) under libFuzzer's limits on
# input size, memory and time per input. Exits non-zero if any target crashes, allocates beyond
# the limit or hangs; the input that did it is kept in fuzz/artifacts/<target>/.
#
# Usage: scripts/fuzz.sh [SECONDS]. Needs cargo (stable) and g++; cargo-fuzz is installed if
# missing. Builds go to $CARGO_TARGET_DIR, by default fuzz/target.
set -euo pipefail
seconds="${1:-60}"
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
cd "$root/fuzz"

# cargo-fuzz passes nightly-only flags (-Zsanitizer=address, …); this lets stable rustc take them.
export RUSTC_BOOTSTRAP=1
export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$root/fuzz/target}"
# A small ASan quarantine, so that freed memory held for use-after-free detection does not
# count against the RSS limit below.
export ASAN_OPTIONS="${ASAN_OPTIONS:-quarantine_size_mb=16}"

if ! cargo fuzz --version >/dev/null 2>&1; then
    cargo install cargo-fuzz --locked
fi
# Debug assertions on: arithmetic overflow panics, so it is found too.
cargo fuzz build --debug-assertions

# The limits (docs/RELIABILITY.md): RSS of the whole process, the largest single allocation,
# seconds per input, and per target the largest input.
limits=(-rss_limit_mb=256 -malloc_limit_mb=64 -timeout=5 -max_total_time="$seconds" -print_final_stats=1)
declare -A target_args=(
    [records]="-max_len=65536 -dict=records.dict"
    [fmu_state]="-max_len=8192"
)

# Fuzz a scratch copy of the corpus, so that what libFuzzer adds stays out of the repository.
scratch="$(mktemp -d)"
trap 'rm -rf "$scratch"' EXIT
# One of libFuzzer's final statistics (-print_final_stats) from the log.
final_stat() { sed -n "s/^stat::$1: *//p" "$log" | tail -n 1; }
failed=0
for target in records fmu_state; do
    corpus="$scratch/corpus/$target"
    mkdir -p "$corpus"
    cp corpus/"$target"/* "$corpus"/
    if [ "$target" = fmu_state ]; then
        # Fresh states of real runs: the checked-in ones stop decoding when the GUID changes.
        DLST_FUZZ_SEEDS="$corpus" cargo fuzz run --debug-assertions "$target" >"$scratch/seeds.log" 2>&1 \
            || { cat "$scratch/seeds.log"; exit 1; }
    fi
    log="$scratch/$target.log"
    start=$SECONDS
    # shellcheck disable=SC2086 # target_args holds several arguments
    if cargo fuzz run --debug-assertions "$target" "$corpus" -- "${limits[@]}" ${target_args[$target]} \
        >"$log" 2>&1; then
        status=ok
    else
        status=FAILED
        failed=1
        tail -n 40 "$log"
    fi
    echo "fuzz $target: $status, $(final_stat number_of_executed_units) executions in $((SECONDS - start)) s" \
        "($(final_stat average_exec_per_sec)/s), peak RSS $(final_stat peak_rss_mb) MB, corpus $(ls "$corpus" | wc -l) inputs"
done
exit "$failed"
