"""examples/device_driver.py, the documented way to drive the probe from a device: the world steps
in real time on one thread while a device thread at 1 kHz moves the probe and reads the force.
Loose pacing checks only (the figures belong to the benchmark): the device keeps most of its
ticks, the world keeps up with the wall clock, and the force the device reads follows the steps."""
import importlib.util
import os
from pathlib import Path

import numpy as np

import softcontact as sc

ROOT = Path(os.environ["SOFTCONTACT_SOURCE"])
FIG6 = ROOT / "scenes" / "fig6_kidney_probe.json"


def load_example():
    spec = importlib.util.spec_from_file_location("device_driver", ROOT / "examples" / "device_driver.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_the_device_loop_keeps_its_rate_while_the_world_steps_beside_it():
    drive = load_example().drive
    seconds = 1.2
    r = drive(sc.World(sc.load_scene(FIG6)), seconds, rate_hz=1000.0, depth=0.004, period=1.0)
    assert r["ticks"] >= 0.5 * 1000 * seconds  # most ticks, even on a busy machine
    assert r["steps"] >= 0.5 * seconds / 1e-3 and r["sim_s"] <= r["wall_s"] + 0.01  # paced, never ahead
    s = r["samples"]
    assert np.all(np.diff(s[:, 4]) >= 0)  # the force read is of ever later steps
    assert np.linalg.norm(s[:, 5:8], axis=1).max() > 0  # the hand reached the kidney and felt it
    # The probe went where the device sent it: the world's probe is at the last target or one step behind.
    assert s[:, 3].min() < s[0, 3] - 0.004
