#!/usr/bin/env python3
"""The Python module's overhead (bench/run.sh): world.step() called from Python once a step, against
the same steps run by one world.step(n) call (the C++ loop), on fig4 at rest against itself; and
the cost of reading the arrays. Two identical worlds step in lockstep, blocks alternated, so both
see the same states. Writes OUT/python.json. Usage: python_overhead.py BUILD OUT SCENES"""
import json
import statistics
import sys
import time

build, out, scenes = sys.argv[1:4]
sys.path.insert(0, f"{build}/python")
import softcontact as sc  # noqa: E402

scene = sc.load_scene(f"{scenes}/fig4_two_tumours.json", overrides={"/simulation/duration": 100, **({"/simulation/solver/threads": int(sys.argv[4])} if len(sys.argv) > 4 else {})})
single, batched = sc.World(scene), sc.World(scene)
single.step(50), batched.step(50)  # the tumours at rest against each other, as BM_SceneStep's window
BLOCK, REPS = 100, 9
per_single, per_batched, stage_total = [], [], []
for _ in range(REPS):
    t0 = time.perf_counter()
    for _ in range(BLOCK):
        single.step()
    t1 = time.perf_counter()
    batched.step(BLOCK)
    t2 = time.perf_counter()
    per_single.append((t1 - t0) / BLOCK * 1e3)
    per_batched.append((t2 - t1) / BLOCK * 1e3)
    stage_total.append(batched.report["ms"]["total"])
assert single.state_hash() == batched.state_hash()
ms_single, ms_batched = statistics.median(per_single), statistics.median(per_batched)
# The per-call cost alone: paired block differences (the same states in both worlds).
overhead_us = statistics.median([(a - b) * 1e3 for a, b in zip(per_single, per_batched)])


def per_call_us(f, n=2000):
    reps = []
    for _ in range(5):
        t0 = time.perf_counter()
        for _ in range(n):
            f()
        reps.append((time.perf_counter() - t0) / n * 1e6)
    return statistics.median(reps)


w = single
body = 0
reads = {
    "vertices(body)": lambda: w.vertices(body),
    "response_forces(body)": lambda: w.response_forces(body),
    "colliding(body)": lambda: w.colliding(body),
    "feedback_force": lambda: w.feedback_force,
    "report": lambda: w.report,
    "t": lambda: w.t,
}
result = {
    "scene": scene.name,
    "body_vertices": int(w.vertices(body).shape[0]),
    "colliding": int(w.colliding(body).size),
    "ms_per_step_python_loop": ms_single,
    "ms_per_step_cpp_loop": ms_batched,
    "stage_total_ms": statistics.median(stage_total),
    "overhead_us_per_call": overhead_us,
    "overhead_fraction": overhead_us / 1e3 / ms_batched,
    "reads_us": {k: per_call_us(f) for k, f in reads.items()},
}
json.dump(result, open(f"{out}/python.json", "w"), indent=2)
print(f"python: world.step() from Python {ms_single:.4g} ms, world.step({BLOCK}) {ms_batched:.4g} ms a step; "
      f"overhead {overhead_us:.3g} us a call ({100 * result['overhead_fraction']:.2f} % of the step)")
