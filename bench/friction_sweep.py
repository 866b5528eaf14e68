#!/usr/bin/env python3
"""Eq. 2's friction over λ, with its cap on and off: fig5 (the probe sliding over a tumour) and
fig4 (two tumours pressed into each other). λ is set on every body and on the probe, so a contact's
coefficient is λ². Prints a Markdown table (docs/validation.md, "Friction"):

    /usr/bin/python3 bench/friction_sweep.py build/bin/softcontact

Per run: the force's RMS step-to-step jump over its mean (`compare`'s force_continuity.csv), the
mean force, the largest depth, and which runs wrote byte-identical forces (the cap erasing λ).
"""
import csv
import hashlib
import json
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
LAMBDAS = ["0", "0.03", "0.1", "0.3", "1", "3"]


def run(cli, scene, lam, cap, out):
    doc = json.loads((ROOT / "scenes" / scene).read_text())
    sets = [f"/bodies/{i}/material/friction={lam}" for i in range(len(doc["bodies"]))]
    if "probe" in doc:
        sets.append(f"/probe/friction={lam}")
    sets.append(f"/simulation/response/friction_cap={'true' if cap else 'false'}")
    args = [cli, "compare", str(ROOT / "scenes" / scene), "--methods", "paper", "--no-images", "-q", "--out", str(out)]
    for s in sets:
        args += ["--set", s]
    r = subprocess.run(args, capture_output=True, text=True)
    if r.returncode != 0:
        return {"failed": r.stderr.strip().splitlines()[-1] if r.stderr.strip() else f"exit {r.returncode}"}
    row = next(csv.DictReader(open(out / "force_continuity.csv")))
    forces = (out / "forces_paper.csv").read_bytes()
    depth = max(float(x["max_depth"]) for x in csv.DictReader(open(out / "forces_paper.csv")))
    return {"rms_over_mean": float(row["rms_jump_over_mean"]), "mean": float(row["mean_force_N"]),
            "depth_mm": 1e3 * depth, "forces": hashlib.sha256(forces).hexdigest()[:8]}


def main():
    cli = sys.argv[1] if len(sys.argv) > 1 else str(ROOT / "build/bin/softcontact")
    print("| scene | cap | " + " | ".join(f"λ = {l}" for l in LAMBDAS) + " |")
    print("|---|---|" + "---|" * len(LAMBDAS))
    with tempfile.TemporaryDirectory() as tmp:
        for scene in ("fig5_force_continuity.json", "fig4_two_tumours.json"):
            for cap in (True, False):
                cells, seen = [], {}
                for lam in LAMBDAS:
                    r = run(cli, scene, lam, cap, Path(tmp) / f"{scene}_{cap}_{lam}")
                    if "failed" in r:
                        cells.append("fails: " + r["failed"][:60])
                        continue
                    same = seen.get(r["forces"])
                    seen.setdefault(r["forces"], lam)
                    cells.append(f"{r['rms_over_mean']:.4f} ({r['mean']:.3f} N, {r['depth_mm']:.2f} mm)" +
                                 (f", = λ {same}" if same else ""))
                print(f"| {scene.split('_')[0]} | {'on' if cap else 'off'} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
