#!/usr/bin/env python3
"""`make bench`'s deadline section: each shipped scene (and its real-time variant, when there is
one) run by the CLI with no frames, one and two threads, on an idle machine and with one core kept
busy by another process; each step's wall time against its deadline Δt, from run.json's step_ms.
A real-time variant's one-thread idle run is made three times in a row (its promise is for three).
Usage: deadlines.py BUILD OUT SCENES. Writes OUT/deadlines.json and prints a line a run."""
import json
import os
import subprocess
import sys
import time
from pathlib import Path

build, out, scenes = Path(sys.argv[1]), Path(sys.argv[2]), Path(sys.argv[3])
cli = build / "bin" / "softcontact"
names = ["fig4_two_tumours", "fig5_force_continuity", "fig6_kidney_probe"]
names += [p.stem for p in sorted(scenes.glob("*_realtime.json"))]
rows = []
for busy in (False, True):
    hog = subprocess.Popen([sys.executable, "-c", "while True: pass"]) if busy else None
    try:
        for name in names:
            repeats = 3 if name.endswith("_realtime") and not busy else 1
            for threads in (1, 2):
                for run in range(1, (repeats if threads == 1 else 1) + 1):
                    run_dir = out / "deadlines" / f"{name}_{threads}_{int(busy)}_{run}"
                    t0 = time.perf_counter()
                    subprocess.run([str(cli), "run", str(scenes / f"{name}.json"), "--no-images", "-q", "--threads",
                                    str(threads), "--out", str(run_dir)], check=True)
                    wall = time.perf_counter() - t0
                    s = json.loads((run_dir / "run.json").read_text())["step_ms"]
                    row = {"scene": name, "threads": threads, "busy_core": busy, "run": run, "wall_s": wall, **s}
                    rows.append(row)
                    print(f"deadline {name} threads={threads} busy={int(busy)} run {run}: {wall:.2f} s, "
                          f"{s['over_deadline']} of {s['steps']} steps over {s['deadline_ms']:g} ms, p50 {s['p50']:.3f} "
                          f"p99 {s['p99']:.3f} p99.9 {s['p999']:.3f} max {s['max']:.3f} ms")
    finally:
        if hog:
            hog.kill()
            hog.wait()
(out / "deadlines.json").write_text(json.dumps(rows, indent=1) + "\n")
