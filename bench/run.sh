#!/usr/bin/env bash
# `make bench`: every benchmark, 3 repetitions side by side; medians, CSV and a short summary
# under BUILD/bench/ (bench.csv, bench.json, summary.txt with the machine it ran on).
set -euo pipefail
BUILD=${1:-build}
OUT="$BUILD/bench"
mkdir -p "$OUT"
"$BUILD/bin/softcontact_bench" --benchmark_repetitions=3 --benchmark_report_aggregates_only=true \
  --benchmark_out="$OUT/bench.json" --benchmark_out_format=json "${@:2}" | tee "$OUT/console.txt"
/usr/bin/python3 - "$OUT" <<'PY'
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
    # Time per step against tets (BM_ModelStep/<method>/<spacing>): the log–log slope from the
    # smallest to the largest ball (the README's), by least squares over all sizes, and over each
    # factor of tets in turn (1 = linear).
    import math
    # A size-sweep family's rows (<family>/<method>/<spacing>) by method, smallest body first.
    def by_method(family):
        out = {}
        for b in rows:
            parts = b["run_name"].split("/")
            if parts[0] == family and len(parts) >= 3 and "tets" in b:
                out.setdefault(parts[1], []).append(b)
        return {m: sorted(bs, key=lambda b: b["tets"]) for m, bs in out.items()}
    for method, bs in by_method("BM_ModelStep").items():
        pts = [(b["tets"], b["real_time"], b.get("cg_iterations", 0)) for b in bs]
        if len(pts) < 2:
            continue
        xs = [math.log(t) for t, _, _ in pts]
        ys = [math.log(ms) for _, ms, _ in pts]
        mx, my = sum(xs) / len(xs), sum(ys) / len(ys)
        fit = sum((x - mx) * (y - my) for x, y in zip(xs, ys)) / sum((x - mx) ** 2 for x in xs)
        slope = (ys[-1] - ys[0]) / (xs[-1] - xs[0])
        local = " / ".join(f"{(ys[i + 1] - ys[i]) / (xs[i + 1] - xs[i]):.2f}" for i in range(len(pts) - 1))
        sizes = " / ".join(f"{t / 1000:.1f}k" for t, _, _ in pts)
        times = " / ".join(f"{ms:.3g}" for _, ms, _ in pts)
        its = " / ".join(f"{i:.2f}" for _, _, i in pts)
        f.write(f"scaling ({method}): log-log slope {slope:.2f} from {sizes} tets (least squares {fit:.2f}; "
                f"{times} ms a step; per factor of tets {local}; CG iterations a step {its})\n")
    # The contact pipeline against the body (BM_ContactScaling/<method>/<spacing>): the largest
    # kidney's contact time over the smallest's, and per colliding point (a finer mesh puts more
    # points into the same pressed region).
    for method, bs in by_method("BM_ContactScaling").items():
        s, l = bs[0], bs[-1]
        if len(bs) < 2 or min(s.get("colliding", 0), l.get("colliding", 0)) <= 0:
            continue
        per = lambda b: b["contact_us"] / b["colliding"]
        f.write(f"contact scaling ({method}): {l['contact_us'] / s['contact_us']:.2f}x the contact time for "
                f"{l['tets'] / s['tets']:.1f}x the tets ({s['tets'] / 1000:.1f}k -> {l['tets'] / 1000:.1f}k; "
                f"{s['contact_us']:.3g} -> {l['contact_us']:.3g} us; stage 4 {s['stage4_us']:.3g} -> "
                f"{l['stage4_us']:.3g} us); colliding points {s['colliding']:.3g} -> {l['colliding']:.3g}, "
                f"{per(s):.3g} -> {per(l):.3g} us per colliding point\n")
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
# The Python module's per-call overhead and array reads (when it is built).
if [ -d "$BUILD/python" ]; then
  /usr/bin/python3 "$(dirname "$0")/python_overhead.py" "$BUILD" "$OUT" "$(dirname "$0")/../scenes" | tee -a "$OUT/summary.txt"
fi
# Each step against its deadline: the shipped scenes, 1 and 2 threads, idle and beside a busy core.
if [ $# -le 1 ]; then
  /usr/bin/python3 "$(dirname "$0")/deadlines.py" "$BUILD" "$OUT" "$(dirname "$0")/../scenes" | tee -a "$OUT/summary.txt"
fi
# The tables of docs/performance.md from this run (only a full run: a filtered one would drop rows).
if [ $# -le 1 ]; then
  /usr/bin/python3 "$(dirname "$0")/report.py" "$OUT" "$(dirname "$0")/performance.md.in" "$(dirname "$0")/../docs/performance.md"
fi
echo "bench: results in $OUT/bench.csv, $OUT/bench.json, $OUT/summary.txt"
