#!/usr/bin/env bash
# Runs every libFuzzer target for a bounded time (default 60 s each), as many at once as there are
# cores, from the seed corpus in tests/fuzz/corpus/<target>/, the scene target also from the
# shipped scenes/*.json (copied: the repository's files are never modified). The targets live in
# the sanitizer tree (build-asan, the asan preset). A crash, leak, sanitizer report, timeout or
# out-of-memory fails the run and leaves the reproducer in build-asan/findings/<target>/. Prints
# executions per target (also in build-asan/fuzz_summary.txt).
set -euo pipefail
cd "$(dirname "$0")/../.."
SECONDS_EACH=${1:-60}
BUILD=build-asan
JOBS=$(nproc 2>/dev/null || echo 2)
cmake --preset asan >/dev/null
cmake --build "$BUILD" -j "$JOBS" --target fuzz_scene fuzz_gmsh fuzz_vtk fuzz_tetgen fuzz_surface fuzz_csv fuzz_result >/dev/null
summary="$BUILD/fuzz_summary.txt"
: >"$summary"

fuzz_one() {  # target → its summary line; exit 1 on a finding
  local t=$1 work="$BUILD/corpus/$1" findings="$BUILD/findings/$1" log="$BUILD/fuzz_$1.log" result=ok
  rm -rf "$work" "$findings"
  mkdir -p "$work" "$findings"
  cp -r tests/fuzz/corpus/$t/. "$work/"
  if [ "$t" = scene ]; then cp scenes/*.json "$work/"; fi
  "$BUILD/bin/fuzz_$t" "$work" -max_total_time="$SECONDS_EACH" -timeout=30 -rss_limit_mb=2048 \
    -artifact_prefix="$findings/" -print_final_stats=1 >"$log" 2>&1 || result=FAILED
  local execs cov
  execs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$log" | grep -o '[0-9]*$' || echo 0)
  cov=$(grep -o 'cov: [0-9]*' "$log" | tail -1 | grep -o '[0-9]*' || echo 0)
  echo "fuzz_$t: $result, $execs executions in ${SECONDS_EACH} s, coverage $cov edges"
  if [ "$result" = FAILED ]; then
    grep -E "ERROR|SUMMARY|Test unit written" "$log" | head -5 >&2 || true
    return 1
  fi
}

status=0
pids=()
targets=(scene gmsh vtk tetgen surface csv result)
for t in "${targets[@]}"; do
  fuzz_one "$t" >"$BUILD/fuzz_$t.line" &
  pids+=($!)
  # At most JOBS targets at once: wait for the oldest before starting another.
  if [ ${#pids[@]} -ge "$JOBS" ]; then wait "${pids[0]}" || status=1; pids=("${pids[@]:1}"); fi
done
for p in "${pids[@]}"; do wait "$p" || status=1; done
for t in "${targets[@]}"; do cat "$BUILD/fuzz_$t.line" | tee -a "$summary"; done
exit $status
