#!/usr/bin/env bash
# `make bench`: every benchmark, 3 repetitions side by side; medians, CSV and a short summary
# under BUILD/bench/ (bench.csv, bench.json, summary.txt with the machine it ran on).
set -euo pipefail
BUILD=${1:-build}
OUT="$BUILD/bench"
mkdir -p "$OUT"
"$BUILD/bin/softcontact_bench" --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
  --benchmark_out="$OUT/bench.json" --benchmark_out_format=json "${@:2}" | tee "$OUT/console.txt"
python3 - "$OUT" <<'PY'
import csv, json, sys, platform, os
out = sys.argv[1]
d = json.load(open(f"{out}/bench.json"))
rows = [b for b in d["benchmarks"] if b.get("aggregate_name") == "median"]
keys = sorted({k for b in rows for k in b if k not in ("name", "run_name", "run_type", "aggregate_name",
               "aggregate_unit", "family_index", "per_family_instance_index", "repetitions", "threads",
               "repetition_index", "iterations")})
with open(f"{out}/bench.csv", "w", newline="") as f:
    w = csv.writer(f)
    w.writerow(["name"] + keys)
    for b in rows:
        w.writerow([b["run_name"]] + [b.get(k, "") for k in keys])
ctx = d["context"]
with open(f"{out}/summary.txt", "w") as f:
    f.write(f"machine: {platform.node()} {ctx.get('num_cpus')} cpus @ {ctx.get('mhz_per_cpu')} MHz, {ctx.get('date')}\n")
    for b in rows:
        extra = ", ".join(f"{k}={b[k]:.4g}" for k in keys if k not in ("real_time", "cpu_time", "time_unit") and isinstance(b.get(k), (int, float)))
        f.write(f"{b['run_name']}: {b['real_time']:.4g} {b['time_unit']} median" + (f" ({extra})" if extra else "") + "\n")
print(open(f"{out}/summary.txt").read(), end="")
PY
if [ -x "$BUILD/bin/softcontact_bullet_peer" ]; then
  # Single-threaded (the comparison the README quotes), then ours on both cores.
  "$BUILD/bin/softcontact_bullet_peer" --csv "$OUT/bullet_peer.csv" | grep -v '^\(Nodes\|Links\|Faces\|Tetras\):' \
    | tee "$OUT/bullet_peer.txt"
  "$BUILD/bin/softcontact_bullet_peer" --threads 2 --csv "$OUT/bullet_peer_2threads.csv" \
    | grep -v '^\(Nodes\|Links\|Faces\|Tetras\):' | sed 's/^softcontact (paper)  /softcontact, 2 threads/' \
    | tee -a "$OUT/bullet_peer.txt"
  cat "$OUT/bullet_peer.txt" >> "$OUT/summary.txt"
fi
echo "bench: results in $OUT/bench.csv, $OUT/bench.json, $OUT/summary.txt"
