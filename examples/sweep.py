#!/usr/bin/env python3
"""A parameter sweep: stage 4's proportion mu against the peak feedback force and the step time.

    PYTHONPATH=build/python /usr/bin/python3 examples/sweep.py --out out/sweep.csv
Each value is its own World over the same scene; one CSV row a value.
"""
import argparse
import csv
import os
from pathlib import Path

import numpy as np

import softcontact as sc

HERE = Path(__file__).resolve().parent
ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--scene", default=HERE.parent / "scenes" / "fig6_kidney_probe.json")
ap.add_argument("--mu", default="0.1,0.3,0.6", help="comma-separated values of /simulation/response/mu")
ap.add_argument("--seconds", type=float, default=1.0, help="simulated time of each run, s")
ap.add_argument("--out", default="out/sweep.csv")
args = ap.parse_args()

rows = []
for mu in [float(x) for x in args.mu.split(",")]:
    scene = sc.load_scene(args.scene, overrides={"/simulation/response/mu": mu, "/simulation/duration": args.seconds})
    world = sc.World(scene)
    peak, ms, stage4 = 0.0, [], 0
    for _ in range(scene.steps):
        r = world.step()
        peak = max(peak, float(np.linalg.norm(r["probe_force"])))
        stage4 = max(stage4, r["n_stage4"])
        ms.append(r["ms"]["total"])
    rows.append({"mu": mu, "peak_force_N": peak, "max_stage4_points": stage4, "median_step_ms": float(np.median(ms))})
    print(rows[-1])

os.makedirs(Path(args.out).parent, exist_ok=True)
with open(args.out, "w", newline="") as f:
    w = csv.DictWriter(f, fieldnames=list(rows[0]))
    w.writeheader()
    w.writerows(rows)
print(f"{len(rows)} rows: {args.out}")
