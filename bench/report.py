#!/usr/bin/env python3
"""Writes docs/performance.md from bench/performance.md.in and one `make bench` run's results.

Usage: report.py BENCH_DIR TEMPLATE OUT. BENCH_DIR holds bench.json (Google Benchmark's JSON, with
repetitions aggregated) and, when the Bullet peer ran, bullet_peer.csv and bullet_peer_2threads.csv.
Each table names its benchmarks by their full run names, so a reader (and tests/test_perf_doc.py)
can find every benchmark of the binary in the document. OUT is written atomically.
"""
import csv
import json
import math
import os
import sys
import tempfile


def fmt(v, digits=3):
    if v is None or v == "":
        return ""
    if isinstance(v, str):
        return v
    if isinstance(v, int):
        return str(v)
    if v == 0:
        return "0"
    return f"{v:.{digits}g}"


def table(header, rows):
    out = ["| " + " | ".join(header) + " |", "|" + "---|" * len(header)]
    out += ["| " + " | ".join(fmt(c) for c in r) + " |" for r in rows]
    return "\n".join(out)


def medians(path):
    d = json.load(open(path))
    rows = [b for b in d["benchmarks"] if b.get("aggregate_name") == "median"]
    return d["context"], {b["run_name"]: b for b in rows}


def to_ms(b):
    unit = b.get("time_unit", "ns")
    return b["real_time"] * {"ns": 1e-6, "us": 1e-3, "ms": 1.0, "s": 1e3}[unit]


def scene_step(rows):
    keys = ["detect_us", "depth_us", "penalty_us", "stage3_us", "stage4_us", "contact_us", "rotate_ms",
            "assemble_ms", "solve_ms", "integrate_ms", "cg_iterations"]
    head = ["benchmark", "step (ms)", "detect", "depth", "penalty", "stage 3", "stage 4", "contact (µs)", "rotate",
            "assemble", "solve", "integrate (ms)", "CG its"]
    body = [[f"`{n}`", to_ms(b)] + [b.get(k, "") for k in keys] for n, b in rows.items() if n.startswith("BM_SceneStep/")]
    return table(head, body)


def model_step(rows):
    head = ["benchmark", "tets", "step (ms)", "rotate", "assemble", "solve", "CG its", "set changes"]
    body = [[f"`{n}`", int(b.get("tets", 0)), to_ms(b), b.get("rotate_ms", ""), b.get("assemble_ms", ""),
             b.get("solve_ms", ""), b.get("cg_iterations", ""), b.get("set_changes", "")]
            for n, b in rows.items() if n.startswith("BM_ModelStep/")]
    return table(head, body)


def slopes(rows):
    by = {}
    for n, b in rows.items():
        p = n.split("/")
        if p[0] == "BM_ModelStep" and "tets" in b:
            by.setdefault(p[1], []).append((b["tets"], to_ms(b)))
    lines = []
    for m, pts in by.items():
        pts.sort()
        if len(pts) < 2:
            continue
        s = (math.log(pts[-1][1]) - math.log(pts[0][1])) / (math.log(pts[-1][0]) - math.log(pts[0][0]))
        lines.append(f"- {m}: log–log slope **{s:.2f}** from {pts[0][0] / 1e3:.1f}k to {pts[-1][0] / 1e3:.1f}k tets "
                     f"({pts[0][1]:.3g} → {pts[-1][1]:.3g} ms a step)")
    return "\n".join(lines) if lines else "(no BM_ModelStep rows in this run)"


def contact_scaling(rows):
    head = ["benchmark", "tets", "colliding", "contact (µs)", "detect", "penalty", "stage 3", "stage 4",
            "µs per colliding point", "haptic tick (µs)"]
    body = []
    for n, b in rows.items():
        if n.startswith("BM_ContactScaling/"):
            c = b.get("colliding", 0)
            body.append([f"`{n}`", int(b.get("tets", 0)), c, b.get("contact_us", ""), b.get("detect_us", ""),
                         b.get("penalty_us", ""), b.get("stage3_us", ""), b.get("stage4_us", ""),
                         b["contact_us"] / c if c else "", b.get("haptic_us", "")])
    return table(head, body)


def other(rows):
    head = ["benchmark", "time", "frames/s", "encode (ms)", "step (ms)"]
    body = []
    for n, b in rows.items():
        if n.split("/")[0] in ("BM_FrameOutput", "BM_FrameSequence", "BM_RenderOnly", "BM_HapticFeedback", "BM_IdleBody"):
            body.append([f"`{n}`", f"{fmt(b['real_time'])} {b.get('time_unit', 'ns')}", b.get("fps", ""),
                         b.get("encode_ms", ""), b.get("step_ms", "")])
    return table(head, body)


def bullet(bench_dir):
    head = ["run", "engine", "median ms/step", "mean ms/step", "max penetration (mm)", "mean ‖F‖ (N)", "RMS jump / mean"]
    body, ratios = [], []
    for name, label in (("bullet_peer.csv", "ours on 1 thread"), ("bullet_peer_2threads.csv", "ours on 2 threads")):
        path = os.path.join(bench_dir, name)
        if not os.path.exists(path):
            continue
        rs = list(csv.DictReader(open(path)))
        for r in rs:
            body.append([label, r["engine"], float(r["median_ms_step"]), float(r["mean_ms_step"]),
                         1e3 * float(r["max_penetration_m"]), float(r["mean_force_N"]), float(r["force_jump_over_mean"])])
        if len(rs) == 2:
            ratios.append(f"{label}: Bullet / ours **{float(rs[1]['median_ms_step']) / float(rs[0]['median_ms_step']):.2f}** "
                          f"by the median step, {float(rs[1]['mean_ms_step']) / float(rs[0]['mean_ms_step']):.2f} by the mean")
    if not body:
        return "(the Bullet peer did not run: Debian's libbullet-dev is not installed)"
    return table(head, body) + "\n\n" + "\n".join(f"- {r}" for r in ratios)


def python_overhead(bench_dir):
    path = os.path.join(bench_dir, "python.json")
    if not os.path.exists(path):
        return "(the Python module was not built)"
    p = json.load(open(path))
    head = ["fig4, a step", "ms"]
    body = [["`world.step()` called from Python once a step", fmt(p["ms_per_step_python_loop"])],
            ["`world.step(100)`: the same steps in the C++ loop", fmt(p["ms_per_step_cpp_loop"])],
            ["overhead a call (paired blocks, µs)", fmt(p["overhead_us_per_call"])],
            ["overhead / step", f"{100 * p['overhead_fraction']:.1f} %"]]
    reads = table(["read (body 0: %d vertices)" % p["body_vertices"], "µs a call"],
                  [[f"`{k}`", fmt(v)] for k, v in p["reads_us"].items()])
    return table(head, body) + "\n\n" + reads


def deadlines(bench_dir):
    path = os.path.join(bench_dir, "deadlines.json")
    if not os.path.exists(path):
        return "(the deadline runs did not run)"
    head = ["scene", "threads", "machine", "run (s)", "steps over Δt", "Δt (ms)", "p50", "p99", "p99.9", "max (ms)"]
    body = [[r["scene"] + (f" (run {r['run']})" if r.get("run", 1) > 1 else ""), r["threads"],
             "one core busy" if r["busy_core"] else "idle", r["wall_s"],
             f"{r['over_deadline']} of {r['steps']}", r["deadline_ms"], r["p50"], r["p99"], r["p999"], r["max"]]
            for r in json.load(open(path))]
    return table(head, body)


def main():
    bench_dir, template, out = sys.argv[1:4]
    ctx, rows = medians(os.path.join(bench_dir, "bench.json"))
    cpu = "unknown CPU"
    try:
        cpu = next(l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name"))
    except (OSError, StopIteration):
        pass
    machine = (f"Machine: {cpu}, {ctx.get('num_cpus')} CPUs at {ctx.get('mhz_per_cpu')} MHz "
               f"(the machine `make bench` ran on); run of {ctx.get('date', '?')}.")
    text = open(template).read()
    for key, value in {"{{MACHINE}}": machine, "{{TABLE:scene_step}}": scene_step(rows),
                       "{{TABLE:model_step}}": model_step(rows), "{{SLOPES}}": slopes(rows),
                       "{{TABLE:contact_scaling}}": contact_scaling(rows), "{{TABLE:other}}": other(rows),
                       "{{TABLE:bullet}}": bullet(bench_dir),
                       "{{TABLE:python}}": python_overhead(bench_dir),
                       "{{TABLE:deadlines}}": deadlines(bench_dir)}.items():
        text = text.replace(key, value)
    fd, tmp = tempfile.mkstemp(dir=os.path.dirname(os.path.abspath(out)), prefix=".performance.")
    with os.fdopen(fd, "w") as f:
        f.write(text)
    os.chmod(tmp, 0o644)
    os.replace(tmp, out)
    print(f"bench: wrote {out}")


if __name__ == "__main__":
    main()
