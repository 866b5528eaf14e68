#!/usr/bin/env python3
"""Press the fig. 6 kidney with the probe along a path computed in NumPy; plot the feedback force.

    PYTHONPATH=build/python /usr/bin/python3 examples/probe_press.py --out out/press
writes out/press/force.png, out/press/force.csv and out/press/last.png (the last state, rendered).
"""
import argparse
import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import softcontact as sc

HERE = Path(__file__).resolve().parent
ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
ap.add_argument("--scene", default=HERE.parent / "scenes" / "fig6_kidney_probe.json")
ap.add_argument("--seconds", type=float, default=1.0, help="simulated time, s")
ap.add_argument("--depth", type=float, default=0.004, help="how far past first touch the probe presses, m")
ap.add_argument("--out", default="out/press")
args = ap.parse_args()

world = sc.World(sc.load_scene(args.scene))
start = world.probe_position
top = world.vertices("kidney")[:, 2].max()  # the probe touches about where its bottom meets the kidney's top
touch = top + world.probe_radius - start[2]
T = args.seconds
# Down to the surface and `depth` past it and back, as a raised cosine: z(t) and its exact derivative.
z = lambda t: start[2] + (touch - args.depth) * 0.5 * (1 - np.cos(2 * np.pi * t / T))
vz = lambda t: (touch - args.depth) * 0.5 * (2 * np.pi / T) * np.sin(2 * np.pi * t / T)

t, f = [], []
for _ in range(int(round(T / world.dt))):
    t1 = world.t + world.dt
    world.set_probe([start[0], start[1], z(t1)], velocity=[0.0, 0.0, vz(t1)])
    r = world.step()
    t.append(r["t"])
    f.append(r["probe_force"])
t, f = np.array(t), np.array(f)

os.makedirs(args.out, exist_ok=True)
np.savetxt(Path(args.out) / "force.csv", np.column_stack([t, f]), delimiter=",", header="t,fx,fy,fz", comments="")
fig, ax = plt.subplots(figsize=(6, 3.2))
ax.plot(t, np.linalg.norm(f, axis=1), label="|F|")
ax.plot(t, f[:, 2], label="$F_z$")
ax.set_xlabel("t (s)")
ax.set_ylabel("feedback force (N)")
ax.legend()
fig.tight_layout()
fig.savefig(Path(args.out) / "force.png", dpi=150)
plt.imsave(Path(args.out) / "last.png", sc.render(world, 640, 360))
print(f"peak |F| = {np.linalg.norm(f, axis=1).max():.3f} N; {args.out}/force.png")
