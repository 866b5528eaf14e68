#!/usr/bin/env python3
"""Drive the probe from a haptic device in real time, as a device driver would: the world steps
at its Δt on one thread (each step started when it is due), while a device thread at its own rate
(1 kHz) moves the probe and reads the feedback force. World.step releases the GIL, set_probe()
and feedback() never wait for a running step.

    PYTHONPATH=build/python /usr/bin/python3 examples/device_driver.py --seconds 2 --csv out/device.csv
prints the device loop's rate and lateness and the steps against their deadline; the device's
samples (wall t, probe target, simulated t, force) go to --csv. The "hand" here presses the probe
down and back along a sine; a real driver reads the device instead.
"""
import argparse
import threading
import time
from pathlib import Path

import numpy as np

import softcontact as sc


def drive(world, seconds, rate_hz=1000.0, depth=0.004, period=1.0):
    """Steps `world` in real time for `seconds` of wall time while a device thread at `rate_hz`
    moves the probe down to `depth` (m) past the bodies' top and back every `period` (s). Returns a dict of what
    both loops did; samples: rows (wall t, target x, y, z, simulated t, fx, fy, fz)."""
    start = np.array(world.probe_position)
    # The probe's bottom meets the bodies' top after `gap`; the hand goes `depth` past that.
    top = max(world.vertices(b)[:, 2].max() for b in world.scene.body_names)
    reach = max(0.0, start[2] - world.probe_radius - top) + depth
    dt = world.dt
    stop = threading.Event()
    samples, steps = [], {"done": 0, "late": 0, "max_behind_ms": 0.0, "wall_ms": []}
    t0 = time.perf_counter()

    def stepper():
        k = 0
        while not stop.is_set():
            due = t0 + k * dt
            now = time.perf_counter()
            if due > now:
                time.sleep(due - now)
            rep = world.step()
            k += 1
            behind = time.perf_counter() - (t0 + k * dt)
            steps["done"] += 1
            steps["wall_ms"].append(rep["wall_ms"])
            if behind > 0:
                steps["late"] += 1
                steps["max_behind_ms"] = max(steps["max_behind_ms"], 1e3 * behind)

    def device():
        tick, late, max_late = 0, 0, 0.0
        while True:
            due = t0 + tick / rate_hz
            if due - t0 >= seconds:
                break
            now = time.perf_counter()
            if due > now:
                time.sleep(due - now)
            else:
                late += 1
                max_late = max(max_late, now - due)
            w = time.perf_counter() - t0
            target = start - np.array([0.0, 0.0, reach * 0.5 * (1 - np.cos(2 * np.pi * w / period))])
            world.set_probe(target)
            t_sim, f = world.feedback()
            samples.append((w, *target, t_sim, *f))
            tick += 1
        return tick, late, max_late

    th = threading.Thread(target=stepper)
    th.start()
    try:
        ticks, late_ticks, max_late = device()
    finally:
        stop.set()
        th.join()
    wall = time.perf_counter() - t0
    ms = np.array(steps["wall_ms"]) if steps["wall_ms"] else np.zeros(1)
    return {"wall_s": wall, "ticks": ticks, "rate_hz": ticks / seconds, "late_ticks": late_ticks,
            "max_tick_late_ms": 1e3 * max_late, "steps": steps["done"], "sim_s": world.t,
            "late_steps": steps["late"], "max_behind_ms": steps["max_behind_ms"],
            "step_p99_ms": float(np.percentile(ms, 99)), "step_max_ms": float(ms.max()),
            "samples": np.array(samples)}


if __name__ == "__main__":
    here = Path(__file__).resolve().parent
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scene", default=here.parent / "scenes" / "fig6_kidney_probe.json")
    ap.add_argument("--seconds", type=float, default=2.0, help="wall time to drive, s")
    ap.add_argument("--rate", type=float, default=1000.0, help="the device loop's rate, Hz")
    ap.add_argument("--depth", type=float, default=0.004, help="how far the hand presses down, m")
    ap.add_argument("--csv", help="write the device's samples here")
    args = ap.parse_args()
    r = drive(sc.World(sc.load_scene(args.scene)), args.seconds, args.rate, args.depth)
    print(f"device: {r['ticks']} ticks in {args.seconds:g} s ({r['rate_hz']:.0f} Hz of {args.rate:g}), "
          f"{r['late_ticks']} late (max {r['max_tick_late_ms']:.2f} ms); max |F| "
          f"{np.linalg.norm(r['samples'][:, 5:8], axis=1).max():.3f} N")
    print(f"world: {r['steps']} steps to t = {r['sim_s']:.3f} s, {r['late_steps']} ended after they were due "
          f"(max {r['max_behind_ms']:.2f} ms); step p99 {r['step_p99_ms']:.3f}, max {r['step_max_ms']:.3f} ms")
    if args.csv:
        Path(args.csv).parent.mkdir(parents=True, exist_ok=True)
        np.savetxt(args.csv, r["samples"], delimiter=",", header="wall_t,x,y,z,t,fx,fy,fz", comments="")
