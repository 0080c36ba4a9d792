#!/usr/bin/env bash
# Runs the libFuzzer targets of fuzz/ (README.md, "Sanitizers and fuzzing").
#
#   scripts/fuzz.sh TARGET SECONDS [BUILD_DIR]    one target, e.g. scripts/fuzz.sh stl 60
#   scripts/fuzz.sh all SECONDS [BUILD_DIR]       every target in turn, SECONDS each
#   scripts/fuzz.sh list [BUILD_DIR]              the target names
#
# BUILD_DIR (default build-san) is a build configured with -DFGE_FUZZ=ON (clang, with sanitizers):
#   cmake -S . -B build-san -DCMAKE_CXX_COMPILER=clang++-14 -DCMAKE_BUILD_TYPE=RelWithDebInfo \
#         -DFGE_SANITIZE=address,undefined -DFGE_FUZZ=ON -DFGE_BUILD_BENCH=OFF
#   cmake --build build-san -j2
# Each run starts from the seeds in fuzz/corpus/TARGET (never written to) plus the corpus that
# earlier runs grew in BUILD_DIR/fuzz/work/TARGET. A crash, leak, sanitizer report, hang (an input
# taking over FUZZ_TIMEOUT s, default 30: the machine may be loaded) or an input needing over 2 GB is a failure: the input is saved under
# BUILD_DIR/fuzz/artifacts/TARGET/, the log's end is printed and the script exits 1.
# Reproduce one with: BUILD_DIR/fuzz/fuzz_TARGET ARTIFACT
set -euo pipefail
root="$(cd "$(dirname "$0")/.." && pwd)"

usage() { sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//'; exit 2; }
[ $# -ge 1 ] || usage
if [ "$1" = "list" ]; then
  cat "${2:-$root/build-san}/fuzz/targets.txt"
  exit 0
fi
[ $# -ge 2 ] || usage
target="$1"
seconds="$2"
build="$(cd "${3:-$root/build-san}" && pwd)"
[[ "$seconds" =~ ^[0-9]+$ ]] && [ "$seconds" -ge 1 ] || { echo "fuzz: SECONDS must be a whole number >= 1" >&2; exit 2; }
list="$build/fuzz/targets.txt"
[ -f "$list" ] || { echo "fuzz: $build has no fuzz targets (configure it with -DFGE_FUZZ=ON)" >&2; exit 2; }

# Sanitizer reports end the run (the build has no recovery); symbolised stacks; leaks checked.
export ASAN_OPTIONS="${ASAN_OPTIONS:-detect_leaks=1:abort_on_error=1:symbolize=1}"
export UBSAN_OPTIONS="${UBSAN_OPTIONS:-print_stacktrace=1:halt_on_error=1}"

run_one() {
  local name="$1"
  local binary="$build/fuzz/fuzz_$name" seeds="$root/fuzz/corpus/$name"
  local work="$build/fuzz/work/$name" artifacts="$build/fuzz/artifacts/$name" log="$build/fuzz/logs/$name.log"
  [ -x "$binary" ] || { echo "fuzz: $binary is not built (cmake --build $build --target fuzz_$name)" >&2; return 2; }
  [ -d "$seeds" ] || { echo "fuzz: no seed corpus $seeds" >&2; return 2; }
  mkdir -p "$work" "$artifacts" "$(dirname "$log")"
  local status=0
  "$binary" -max_total_time="$seconds" -timeout="${FUZZ_TIMEOUT:-30}" -rss_limit_mb=2048 -max_len="${FUZZ_MAX_LEN:-65536}" -print_final_stats=1 \
    -artifact_prefix="$artifacts/" "$work" "$seeds" >"$log" 2>&1 || status=$?
  local execs rate units
  execs=$(sed -n 's/^stat::number_of_executed_units: *//p' "$log" | tail -1)
  rate=$(sed -n 's/^stat::average_exec_per_sec: *//p' "$log" | tail -1)
  units=$(find "$work" -type f | wc -l)
  if [ "$status" -ne 0 ]; then
    echo "fuzz: $name FAILED (exit $status) after ${execs:-?} executions; log $log" >&2
    tail -n 60 "$log" >&2
    ls -1 "$artifacts" >&2 || true
    return 1
  fi
  echo "fuzz: $name: ${execs:-?} executions in ${seconds} s (${rate:-?} exec/s), corpus $units units, no crash, leak or hang"
}

if [ "$target" = "all" ]; then
  passed=0 failed=0
  while read -r name; do
    [ -n "$name" ] || continue
    if run_one "$name"; then passed=$((passed + 1)); else failed=$((failed + 1)); fi
  done <"$list"
  echo "fuzz: $passed passed, $failed failed"
  [ "$failed" -eq 0 ] && exit 0
  exit 1
fi
grep -qx "$target" "$list" || { echo "fuzz: unknown target '$target' (scripts/fuzz.sh list)" >&2; exit 2; }
run_one "$target"
