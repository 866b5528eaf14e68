"""The Python module against the CLI it wraps: same states, forces and pixels; every misuse raises."""
import ast
import json
import os
import subprocess
import threading
import time
from pathlib import Path

import numpy as np
import pytest

import softcontact as sc

CLI = os.environ["SOFTCONTACT_CLI"]
SCENES = Path(os.environ["SOFTCONTACT_SCENES"])
BUILD = Path(os.environ["SOFTCONTACT_BUILD"])
FIG6 = SCENES / "fig6_kidney_probe.json"
FIG4 = SCENES / "fig4_two_tumours.json"


def cli(*args):
    r = subprocess.run([CLI, *map(str, args)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return r


def run_json(folder):
    return json.loads((Path(folder) / "run.json").read_text())


def test_steps_fig6_to_the_cli_state_hash(tmp_path):
    frames = 12  # 12 · 33 steps: the probe is in the kidney from about step 300 on
    cli("run", FIG6, "--no-images", "--quiet", "--frames", frames, "--out", tmp_path)
    scene = sc.load_scene(FIG6, overrides={"/render/frames": frames})
    world = sc.World(scene)
    contact = 0
    for _ in range(scene.steps):
        contact = max(contact, world.step()["n_colliding"])
    assert contact > 0, "the comparison should cover steps with contact"
    assert world.steps == run_json(tmp_path)["steps"]
    assert f"{world.state_hash():016x}" == run_json(tmp_path)["state_hash"]


def test_a_probe_driven_along_the_scene_path_gives_the_scripted_forces():
    scene = sc.load_scene(FIG6)
    scripted, driven = sc.World(scene), sc.World(scene)
    path = driven.probe_path
    assert path.interp == "catmull_rom" and path.keys.shape[1] == 4
    worst, contact = 0.0, 0
    for _ in range(420):
        t1 = driven.t + driven.dt
        driven.set_probe(path.position(t1), path.velocity(t1))
        a, b = scripted.step(), driven.step()
        worst = max(worst, float(np.max(np.abs(a["probe_force"] - b["probe_force"]))))
        contact = max(contact, a["n_colliding"])
    assert contact > 0
    assert worst <= 1e-12
    np.testing.assert_array_equal(scripted.probe_position, driven.probe_position)
    assert scripted.state_hash() == driven.state_hash()


def test_probe_position_setter_uses_the_backward_difference_and_then_rests():
    world = sc.World(sc.load_scene(FIG6))
    p0 = world.probe_position
    target = p0 + np.array([0.0, 0.0, -1e-4])
    world.probe_position = target
    world.step()
    np.testing.assert_array_equal(world.probe_position, target)
    world.step()  # no new position: the probe stays
    np.testing.assert_array_equal(world.probe_position, target)
    # The scene's path again, from the current time.
    world.set_probe_path(np.array([[0.0, 0.0, 0.0, 0.1], [1.0, 0.0, 0.0, 0.2]]))
    np.testing.assert_allclose(world.probe_position, [0, 0, 0.1 + 0.1 * world.t], rtol=0, atol=1e-15)


def test_render_gives_the_cli_frame(tmp_path):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.image

    sets = {"/render/frames": 2, "/render/width": 320, "/render/height": 180}
    cli("run", FIG6, "--quiet", "--frames", 2, "--width", 320, "--height", 180, "--out", tmp_path)
    scene = sc.load_scene(FIG6, overrides=sets)
    world = sc.World(scene)
    world.step(2 * scene.steps_per_frame)
    img = sc.render(world)
    assert img.shape == (180, 320, 4) and img.dtype == np.uint8
    png = matplotlib.image.imread(tmp_path / "frame_00001.png")
    cli_px = np.round(png * 255).astype(np.uint8)  # the CLI writes RGB: the frame is opaque
    assert cli_px.shape == (180, 320, 3) and np.all(img[..., 3] == 255)
    assert np.count_nonzero(np.any(cli_px != img[..., :3], axis=2)) == 0
    # Another size and no HUD differ, as asked.
    assert sc.render(world, 200, 100, hud=False).shape == (100, 200, 4)


def test_every_report_field_reaches_csv_run_json_and_the_dict(tmp_path):
    # forces.csv's columns between f_mag and frame, run.json's step_report and the step dict are
    # the same list of fields; the last step's values agree between the CSV row and the dict.
    cli("run", FIG4, "--no-images", "--quiet", "--frames", 2, "--out", tmp_path / "cli")
    rows = (tmp_path / "cli" / "forces.csv").read_text().splitlines()
    head = rows[0].split(",")
    csv_fields = head[head.index("f_mag") + 1 : head.index("frame")]
    summary = run_json(tmp_path / "cli")["step_report"]
    world = sc.World(sc.load_scene(FIG4))
    scene_steps = run_json(tmp_path / "cli")["steps"]
    report = world.step(scene_steps)
    dict_fields = [k for k in report if k not in ("t", "step", "probe_force", "ms", "wall_ms")]
    assert len(csv_fields) >= 13 and csv_fields == dict_fields and sorted(summary) == sorted(csv_fields)
    last = dict(zip(head, rows[-1].split(",")))
    for k in csv_fields:
        assert float(last[k]) == pytest.approx(float(report[k]), rel=1e-8, abs=0), k
    for k in ("torque_error", "momentum_capped", "max_residual", "depth_fallbacks", "n_self", "bodies_integrated"):
        assert k in dict_fields
    assert summary["n_colliding"] == report["n_colliding"]  # "Last": the final step's
    assert report["wall_ms"] > 0 and report["ms"]["total"] <= report["wall_ms"] * 1.01 + 1e-3


def test_run_does_what_the_cli_run_does(tmp_path):
    cli("run", FIG6, "--no-images", "--quiet", "--frames", 3, "--out", tmp_path / "cli")
    sc.run(FIG6, out=str(tmp_path / "py"), frames=3, images=False)
    a, b = run_json(tmp_path / "cli"), run_json(tmp_path / "py")
    assert a["state_hash"] == b["state_hash"] and a["steps"] == b["steps"]
    assert (tmp_path / "cli" / "forces.csv").read_text() == (tmp_path / "py" / "forces.csv").read_text()
    # A Scene with overrides runs as the same file with those overrides.
    scene = sc.load_scene(FIG6, overrides={"/simulation/dt": 5e-4})
    sc.run(scene, out=str(tmp_path / "dt"), frames=1, images=True)
    assert (tmp_path / "dt" / "frame_00000.png").is_file()
    assert run_json(tmp_path / "dt")["overrides"][0] == "/simulation/dt=0.0005"
    # Keywords only, each checked: a misspelt one or a wrong type raises before anything is written.
    with pytest.raises(TypeError, match="unexpected keyword argument 'frame'"):
        sc.run(FIG6, out=str(tmp_path / "typo"), frame=3)
    with pytest.raises(TypeError, match="run\\(\\): frames: unexpected type str"):
        sc.run(FIG6, out=str(tmp_path / "type"), frames="3")
    with pytest.raises(TypeError):
        sc.run(FIG6, str(tmp_path / "pos"), 3)
    assert not (tmp_path / "typo").exists() and not (tmp_path / "type").exists()


def test_run_writes_the_clis_contact_sheet(tmp_path):
    cli("run", FIG6, "--no-images", "-q", "--frames", 4, "--width", 320, "--height", 180,
        "--sheet", tmp_path / "cli.png", "--sheet-frames", "1,3", "--out", tmp_path / "cli")
    sc.run(FIG6, out=str(tmp_path / "py"), frames=4, width=320, height=180, images=False,
           sheet=str(tmp_path / "py.png"), sheet_frames=[1, 3])
    assert (tmp_path / "cli.png").read_bytes() == (tmp_path / "py.png").read_bytes()
    assert run_json(tmp_path / "py")["sheet"]["frames"] == [1, 3]
    with pytest.raises(sc.SceneError, match="--sheet-frames: expected frame indices from 0 to 3, found 7"):
        sc.run(FIG6, out=str(tmp_path / "bad"), frames=4, images=False, sheet=str(tmp_path / "b.png"),
               sheet_frames=[7])


def test_arrays_have_their_documented_shapes_and_are_copies():
    scene = sc.load_scene(FIG6)
    world = sc.World(scene)
    world.step(450)
    for b in scene.body_names:
        v, r, t, f = world.vertices(b), world.rest_vertices(b), world.tets(b), world.faces(b)
        assert v.dtype == np.float64 and v.shape == r.shape and v.shape[1] == 3
        assert t.dtype == np.int32 and t.shape[1] == 4 and t.max() < v.shape[0]
        assert f.dtype == np.int32 and f.shape[1] == 3
        assert world.response_forces(b).shape == v.shape
    cols = [world.colliding(b) for b in scene.body_names]
    assert all(c.dtype == np.int32 for c in cols)
    assert sum(c.size for c in cols) == world.report["n_colliding"] > 0
    for b, c in zip(scene.body_names, cols):
        assert world.depths(b).shape == c.shape and np.all(world.depths(b) >= 0)
    # Forces sum to zero over the bodies and the probe (the World's invariant), read back here.
    total = sum(world.response_forces(b).sum(axis=0) for b in scene.body_names) + world.feedback_force
    assert np.max(np.abs(total)) < 1e-9 * max(1.0, np.abs(world.feedback_force).max())
    v = world.vertices(0)
    v[:] = 0
    assert np.any(world.vertices(0) != 0)
    assert set(world.stage_times) >= {"detect", "depth", "penalty", "stage3", "stage4", "integrate", "total"}


def test_load_scene_from_a_dict_and_its_errors_name_the_pointer():
    doc = sc.load_scene(FIG4).document
    s = sc.load_scene(doc, base_dir=SCENES)
    assert s.body_names == sc.load_scene(FIG4).body_names
    doc["simulation"]["dt"] = "fast"
    with pytest.raises(sc.SceneError, match=r"<dict>: /simulation/dt: expected"):
        sc.load_scene(doc, base_dir=SCENES)
    with pytest.raises(sc.SceneError, match=r"fig6_kidney_probe.json: /simulation/dt: expected"):
        sc.load_scene(FIG6, overrides={"/simulation/dt": -1})
    with pytest.raises(sc.SceneError, match=r"nope.json"):
        sc.load_scene(SCENES / "nope.json")
    assert issubclass(sc.SceneError, ValueError)


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda w: setattr(w, "probe_position", [0.0, np.nan, 0.0]), r"position: expected finite"),
        (lambda w: setattr(w, "probe_position", [0.0, 0.0]), r"position: expected 3 numbers.*shape \(2,\)"),
        (lambda w: setattr(w, "probe_position", ["a", "b", "c"]), r"position: .*dtype"),
        (lambda w: w.set_probe([0, 0, 0], velocity=[np.inf, 0, 0]), r"velocity: expected finite"),
        (lambda w: w.set_probe_path(np.zeros((3, 3))), r"keys: expected an array of shape \(K, 4\)"),
        (lambda w: w.set_probe_path(np.zeros((2, 4))), r"keys: "),  # times must increase
        (lambda w: w.set_probe_path([[0, 0, 0, 0], [1, 0, 0, 0]], interp="cubic"), r"interp: "),
        (lambda w: w.set_probe_path("/nonexistent/path.csv"), r"keys: .*path.csv"),
        (lambda w: w.vertices("liver"), r"body: no body named 'liver'"),
        (lambda w: w.vertices(7), r"body: expected an index in \[0, 3\)"),
        (lambda w: w.vertices(1.5), r"body: expected a body's index or name"),
        (lambda w: w.step(0), r"n: expected 1 \.\.\. 2147483647 steps"),
        (lambda w: w.step(10**12), r"n: expected 1 \.\.\. .*got 1000000000000"),
        (lambda w: sc.render(w, 64, 48, backend="vulkan"), r"backend: expected 'osmesa' or 'egl', got 'vulkan'"),
        (lambda w: sc.World(FIG6, method="magic"), r"^method: expected one of"),
        (lambda w: sc.load_scene({"simulation": {"dt": float("nan")}}), r"^source/simulation/dt: expected a finite"),
        (lambda w: sc.load_scene(FIG6, overrides={"/simulation/dt": float("inf")}),
         r"overrides\[/simulation/dt\]: expected a finite number, got inf"),
        (lambda w: sc.load_scene({"bodies": [{"a/b": [1, np.int64(2)]}]}), r"source/bodies/0/a~1b/1: expected a JSON"),
        (lambda w: sc.render(w, 0, 10), r"width: "),
        (lambda w: sc.World(w.scene, method="magic"), r"method: "),
        (lambda w: sc.load_scene(42), r"source: "),
        (lambda w: sc.load_scene(FIG6, overrides={"/simulation/dt": object()}), r"overrides\[/simulation/dt\]"),
        (lambda w: sc.load_scene(FIG6, overrides="dt=1"), r"overrides: "),
    ],
)
def test_misuse_raises_a_value_error_naming_the_argument(call, message):
    world = sc.World(sc.load_scene(FIG6))
    with pytest.raises(ValueError, match=message):
        call(world)


def test_step_counts_are_python_ints_and_world_takes_what_load_scene_takes():
    world = sc.World(str(FIG6))  # a path, as run() takes
    assert world.body_names == sc.World(sc.load_scene(FIG6)).body_names
    with pytest.raises(TypeError, match="n: expected an int"):
        world.step(True)
    with pytest.raises(TypeError, match="n: expected an int"):
        world.step(2.0)
    with pytest.raises(TypeError, match="built already"):
        world.__init__(sc.load_scene(FIG4))
    assert world.scene.path == str(FIG6)  # unchanged


def test_cancel_stops_a_step_running_on_another_thread():
    world = sc.World(sc.load_scene(FIG4))
    caught = {}

    def stepper():
        try:
            world.step(2**31 - 1)
        except sc.Cancelled as e:
            caught["e"] = e

    th = threading.Thread(target=stepper)
    th.start()
    time.sleep(0.2)
    world.cancel()
    th.join(timeout=20)
    assert not th.is_alive(), "cancel() should stop a running step()"
    assert "cancelled after" in str(caught["e"]) and isinstance(caught["e"], RuntimeError)
    done = world.steps
    assert done > 0
    world.step(3)  # it steps on
    assert world.steps == done + 3
    world.cancel()  # with none running: the next step() raises at once, having done nothing
    with pytest.raises(sc.Cancelled, match="after 0 of 5"):
        world.step(5)
    assert world.steps == done + 3
    world.step()


EXIT_WHILE_STEPPING = """
import os, signal, sys, threading, time
import softcontact as sc
world = sc.World(sys.argv[1])
threading.Thread(target=lambda: world.step(2**31 - 1), daemon=sys.argv[2] == "daemon").start()
time.sleep(0.3)
if sys.argv[3] == "sigint":
    try:
        os.kill(os.getpid(), signal.SIGINT)
        time.sleep(5)
    except KeyboardInterrupt:
        sys.exit(1)
sys.exit(1)
"""


@pytest.mark.parametrize("how", ["daemon-exit", "daemon-sigint"])
def test_leaving_the_interpreter_while_another_thread_steps_exits_cleanly(tmp_path, how):
    script = tmp_path / "exit.py"
    script.write_text(EXIT_WHILE_STEPPING)
    daemon, way = how.split("-")
    for _ in range(5):  # it aborted in some runs, not all
        r = subprocess.run(["/usr/bin/python3", script, FIG4, daemon, way], capture_output=True, text=True,
                           timeout=60, env=os.environ)
        assert r.returncode == 1, r.stderr
        assert "terminate" not in r.stderr and "Fatal" not in r.stderr, r.stderr


def test_a_scene_without_a_probe_says_so():
    world = sc.World(sc.load_scene(FIG4))
    assert not world.has_probe
    with pytest.raises(ValueError, match="probe_position: the scene has no probe"):
        world.probe_position = [0, 0, 0]


def test_a_world_that_diverged_raises_again_and_does_not_step():
    world = sc.World(sc.load_scene(FIG6))
    world.step(300)
    world.set_probe(world.probe_position + [0, 0, -0.02], velocity=[0, 0, -1e5])  # a blow no step can take
    with pytest.raises(sc.NumericalError, match="diverged"):
        world.step(50)
    t = world.t
    with pytest.raises(sc.NumericalError, match="stopped"):
        world.step()
    assert world.t == t
    assert np.all(np.isfinite(world.vertices("kidney")))


def test_step_releases_the_gil():
    world = sc.World(sc.load_scene(FIG4))
    span = {}

    def stepper():  # long enough to see the main thread run, however fast the machine steps
        span["enter"] = time.perf_counter()
        while time.perf_counter() - span["enter"] < 0.3:
            world.step(100)
        span["exit"] = time.perf_counter()

    th = threading.Thread(target=stepper)
    ticks = []
    th.start()
    while th.is_alive():
        ticks.append(time.perf_counter())
    th.join()
    inside = [x for x in ticks if span["enter"] + 0.02 < x < span["exit"] - 0.02]
    assert span["exit"] - span["enter"] > 0.1
    assert len(inside) > 1000, "the main thread should run while the world steps"


def test_render_from_another_thread():
    world = sc.World(sc.load_scene(FIG4))
    world.step(10)
    out = {}
    th = threading.Thread(target=lambda: out.setdefault("img", sc.render(world, 64, 48)))
    th.start()
    th.join()
    np.testing.assert_array_equal(out["img"], sc.render(world, 64, 48))


def test_stubs_name_every_public_attribute_and_help_explains():
    stub = Path(sc.__file__).with_name("softcontact.pyi")
    tree = ast.parse(stub.read_text())
    names = {n.name for n in tree.body if isinstance(n, (ast.FunctionDef, ast.ClassDef))}
    names |= {t.id for n in tree.body if isinstance(n, ast.AnnAssign) for t in [n.target]}
    public = {n for n in dir(sc) if not n.startswith("_")} | {"__version__"}
    assert public <= names, f"missing from the stubs: {sorted(public - names)}"
    classes = {n.name: n for n in tree.body if isinstance(n, ast.ClassDef)}
    for cls in ("World", "Scene", "ProbePath"):
        members = {n for n in dir(getattr(sc, cls)) if not n.startswith("_")}
        stubbed = {getattr(n, "name", None) for n in classes[cls].body}
        stubbed |= {n.target.id for n in classes[cls].body if isinstance(n, ast.AnnAssign)}
        assert members <= stubbed, f"{cls}: missing from the stubs: {sorted(members - stubbed)}"
        for n in members:
            assert getattr(getattr(sc, cls), n).__doc__ or cls == "Scene", f"{cls}.{n} has no docstring"
    assert "GIL" in sc.World.step.__doc__ and "step" in sc.World.__doc__


def test_installs_into_a_virtual_environment(tmp_path):
    venv = tmp_path / "venv"
    subprocess.run(["/usr/bin/python3", "-m", "venv", "--without-pip", "--system-site-packages", venv], check=True)
    subprocess.run(["cmake", "--install", BUILD, "--component", "python", "--prefix", venv], check=True,
                   capture_output=True)
    env = {k: v for k, v in os.environ.items() if k != "PYTHONPATH"}
    r = subprocess.run([venv / "bin" / "python", "-c",
                        "import softcontact, pathlib; print(softcontact.__file__); "
                        "assert pathlib.Path(softcontact.__file__).with_name('softcontact.pyi').is_file()"],
                       capture_output=True, text=True, env=env)
    assert r.returncode == 0, r.stderr
    assert str(venv) in r.stdout


def test_the_examples_run_as_documented(tmp_path):
    import csv

    src = Path(os.environ["SOFTCONTACT_SOURCE"]) / "examples"
    py = "/usr/bin/python3"
    subprocess.run([py, src / "probe_press.py", "--seconds", "0.8", "--out", tmp_path / "press"], check=True,
                   capture_output=True)
    f = np.loadtxt(tmp_path / "press" / "force.csv", delimiter=",", skiprows=1)
    assert f.shape == (800, 4) and np.abs(f[:, 1:]).max() > 0.1
    assert (tmp_path / "press" / "force.png").stat().st_size > 10000
    subprocess.run([py, src / "sweep.py", "--mu", "0.1,0.6", "--seconds", "0.5", "--out", tmp_path / "sweep.csv"],
                   check=True, capture_output=True)
    rows = list(csv.DictReader(open(tmp_path / "sweep.csv")))
    assert [float(r["mu"]) for r in rows] == [0.1, 0.6]
    assert int(rows[1]["max_stage4_points"]) > int(rows[0]["max_stage4_points"]) > 0
