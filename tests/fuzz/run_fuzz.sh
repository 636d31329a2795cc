#!/usr/bin/env bash
# Runs every Kestrel libFuzzer target for N seconds from its seed corpus (tests/fuzz/corpus/<t>)
# and fails on any crash, leak, timeout or sanitizer report.
# Usage: tests/fuzz/run_fuzz.sh <build-dir> <seconds-per-target>
#   e.g. cmake --preset host-fuzz && cmake --build --preset host-fuzz
#        tests/fuzz/run_fuzz.sh build/host-fuzz 60
# CI runs KESTREL_FUZZ_SECONDS (60) per target; the nightly-style run meant to give every target
# at least 10^6 executions (fuzz_fcu_protocol is the slowest) is
#        tests/fuzz/run_fuzz.sh build/host-fuzz 300
set -uo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
build="${1:?usage: run_fuzz.sh <build-dir> <seconds-per-target>}"
secs="${2:?usage: run_fuzz.sh <build-dir> <seconds-per-target>}"
targets=(fuzz_mavlink_parser fuzz_tfmini_parser fuzz_y4m_reader fuzz_fcu_protocol fuzz_flight_log)
work="$(mktemp -d /tmp/kestrel_fuzz.XXXXXX)"
export ASAN_OPTIONS="detect_leaks=1:abort_on_error=1:${ASAN_OPTIONS:-}"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1:${UBSAN_OPTIONS:-}"
failed=0
printf '%-22s %10s %8s %8s %s\n' target execs secs corpus result
for t in "${targets[@]}"; do
  bin="$(find "$build" -type f -name "$t" -perm -u+x | head -n1)"
  if [ -z "$bin" ]; then
    echo "run_fuzz: $t not found under $build (build the host-fuzz preset first)" >&2
    failed=1
    continue
  fi
  mkdir -p "$work/$t/corpus" "$work/$t/artifacts"
  cp -r "$here/corpus/${t#fuzz_}/." "$work/$t/corpus/" 2>/dev/null || true  # seeds: corpus/<target without fuzz_>
  start=$(date +%s)
  "$bin" -max_total_time="$secs" -timeout=10 -rss_limit_mb=2048 -print_final_stats=1 \
    -artifact_prefix="$work/$t/artifacts/" "$work/$t/corpus" >"$work/$t/log" 2>&1
  rc=$?
  end=$(date +%s)
  execs="$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$work/$t/log" | grep -o '[0-9]*$' | tail -n1)"
  ncorp="$(ls "$work/$t/corpus" | wc -l)"
  if [ $rc -ne 0 ] || ls "$work/$t/artifacts/"* >/dev/null 2>&1; then
    result="FAIL (rc=$rc; log $work/$t/log)"
    failed=1
    tail -n 40 "$work/$t/log" >&2
  else
    result=ok
  fi
  printf '%-22s %10s %8s %8s %s\n' "$t" "${execs:-?}" "$((end - start))" "$ncorp" "$result"
done
if [ $failed -eq 0 ]; then
  echo "run_fuzz: all targets clean"
  rm -rf "$work"
fi
exit $failed
