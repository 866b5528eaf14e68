#!/usr/bin/env bash
# Runs every libFuzzer target for a bounded time (default 60 s each) from the seed corpus in
# tests/fuzz/corpus/<target>/, the scene target also from the shipped scenes/*.json (copied: the
# repository's files are never modified). A crash,
# leak, sanitizer report, timeout or out-of-memory fails the run and leaves the reproducer in
# build-fuzz/findings/<target>/. Prints executions per target (also in build-fuzz/fuzz_summary.txt).
set -euo pipefail
cd "$(dirname "$0")/../.."
SECONDS_EACH=${1:-60}
BUILD=build-fuzz
cmake --preset fuzz >/dev/null
cmake --build "$BUILD" -j "$(nproc 2>/dev/null || echo 2)" >/dev/null
summary="$BUILD/fuzz_summary.txt"
: >"$summary"
status=0
for t in scene gmsh vtk tetgen surface; do
  work="$BUILD/corpus/$t" findings="$BUILD/findings/$t"
  rm -rf "$work" "$findings"
  mkdir -p "$work" "$findings"
  cp -r tests/fuzz/corpus/$t/. "$work/"
  if [ "$t" = scene ]; then cp scenes/*.json "$work/"; fi
  log="$BUILD/fuzz_$t.log"
  if "$BUILD/bin/fuzz_$t" "$work" -max_total_time="$SECONDS_EACH" -timeout=30 -rss_limit_mb=2048 \
       -artifact_prefix="$findings/" -print_final_stats=1 >"$log" 2>&1; then
    result=ok
  else
    result=FAILED
    status=1
  fi
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo 0)
  line="fuzz_$t: $result, $execs executions in ${SECONDS_EACH} s, coverage $cov edges"
  echo "$line" | tee -a "$summary"
  if [ "$result" = FAILED ]; then
    grep -E "ERROR|SUMMARY|Test unit written" "$log" | head -5 >&2 || true
  fi
done
exit $status
