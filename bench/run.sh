#!/usr/bin/env bash
# `make bench`: every benchmark, 3 repetitions side by side, medians reported; JSON beside the build.
set -euo pipefail
BUILD=${1:-build}
"$BUILD/bin/softcontact_bench" --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
  --benchmark_out="$BUILD/bench.json" --benchmark_out_format=json "${@:2}"
echo "bench: results in $BUILD/bench.json"
