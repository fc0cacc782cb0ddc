#!/usr/bin/env bash
# Leak and memory-safety check of DLST.fmu (docs/RELIABILITY.md): the C host tests/leak/host.c
# runs CYCLES (default 1000) load → instantiate → simulate → free → unload cycles.
#
#   scripts/leakcheck.sh [CYCLES]          under valgrind memcheck (the check CI runs)
#   scripts/leakcheck.sh --asan [CYCLES]   host built with AddressSanitizer, natively: seconds
#                                          instead of minutes, finds leaks in the library too
#                                          (malloc is interposed) but invalid accesses only in
#                                          the host (the Rust library is not instrumented)
#
# The FMU is $DLST_FMU, else target/fmu/DLST.fmu. Fails on a wrong FMI status or output (the
# host checks them), on any memcheck error (invalid read or write, use of uninitialised memory,
# bad free), on any definitely, indirectly or possibly lost block, and on still-reachable
# memory that grows with the number of cycles: the library's one-time allocations (variable
# table, GUID, std internals) stay reachable by design, but 1000 cycles must leave exactly as
# much reachable as 10 do. Needs gcc, python3 (to unzip) and valgrind (Debian package
# `valgrind`; exit code 3 if it is missing).
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
asan=false
if [ "${1:-}" = "--asan" ]; then
  asan=true
  shift
fi
cycles="${1:-1000}"
fmu="${DLST_FMU:-$root/target/fmu/DLST.fmu}"
# The host's variants repeat every 10 cycles, so 10 cycles make every one-time allocation.
baseline=10

[ -f "$fmu" ] || { echo "leakcheck: FMU $fmu not found" >&2; exit 2; }
if ! $asan && ! command -v valgrind >/dev/null 2>&1; then
  echo "leakcheck: valgrind not found (install the Debian package valgrind)" >&2
  exit 3
fi

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cflags=(-g -O1 -Wall -Wextra -Werror -pthread)
$asan && cflags+=(-fsanitize=address)
gcc "${cflags[@]}" -o "$work/host" "$root/tests/leak/host.c" -ldl
python3 -m zipfile -e "$fmu" "$work/fmu"

if $asan; then
  start=$SECONDS
  echo "leakcheck: $cycles cycles with AddressSanitizer/LeakSanitizer"
  ASAN_OPTIONS=detect_leaks=1 "$work/host" "$work/fmu" "$cycles"
  echo "  time: $((SECONDS - start)) s"
  echo "leakcheck: OK"
  exit 0
fi

# run CYCLES LOG: the host under memcheck; non-zero if the host or memcheck found a problem.
# --keep-debuginfo: name the functions of the library even if it was unloaded before the end.
run() {
  valgrind --tool=memcheck --leak-check=full \
    --show-leak-kinds=definite,indirect,possible \
    --errors-for-leak-kinds=definite,indirect,possible \
    --error-exitcode=99 --keep-debuginfo=yes --log-file="$2" \
    "$work/host" "$work/fmu" "$1"
}

# reachable LOG: still-reachable bytes at exit (valgrind omits the line when it is 0).
reachable() {
  local n
  n="$(sed -n 's/.*still reachable: \([0-9,]*\) bytes.*/\1/p' "$1" | tr -d ,)"
  echo "${n:-0}"
}

summary() {
  grep -E 'ERROR SUMMARY|definitely lost:|indirectly lost:|possibly lost:|still reachable:|All heap' "$1" |
    sed 's/^==[0-9]*== */  /'
}

# show_log LOG: the log, or for a long one (a leak per cycle gives one record per cycle) its
# head (memcheck errors come first) and tail (the largest leaks and the summary).
show_log() {
  local n
  n="$(wc -l <"$1")"
  if [ "$n" -le 300 ]; then
    cat "$1"
  else
    head -n 100 "$1"
    echo "… ($((n - 250)) of $n lines omitted) …"
    tail -n 150 "$1"
  fi
}

check() { # check CYCLES LOG
  local start=$SECONDS
  echo "leakcheck: $1 cycles under valgrind memcheck"
  if ! run "$1" "$2"; then
    show_log "$2" >&2
    echo "leakcheck: FAILED ($1 cycles; valgrind log above)" >&2
    exit 1
  fi
  summary "$2"
  echo "  time: $((SECONDS - start)) s"
}

check "$cycles" "$work/main.log"
if [ "$cycles" -gt "$baseline" ]; then
  check "$baseline" "$work/baseline.log"
  many="$(reachable "$work/main.log")"
  few="$(reachable "$work/baseline.log")"
  if [ "$many" -ne "$few" ]; then
    echo "leakcheck: FAILED: still-reachable memory grows with the cycles" \
      "($few bytes after $baseline cycles, $many after $cycles)" >&2
    exit 1
  fi
  echo "leakcheck: still reachable does not grow: $few bytes after $baseline and after $cycles cycles"
fi
echo "leakcheck: OK"
