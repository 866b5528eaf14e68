"""`run --vtk` read back by VTK's own XML reader (Debian's python3-vtk9): every frame of the series
equals the state the module steps to (positions, tets, contact flags, forces, displacement)."""
import os
import subprocess
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
from vtkmodules.util.numpy_support import vtk_to_numpy
from vtkmodules.vtkIOXML import vtkXMLUnstructuredGridReader

import softcontact as sc

CLI = os.environ["SOFTCONTACT_CLI"]
FIG6 = Path(os.environ["SOFTCONTACT_SCENES"]) / "fig6_kidney_probe.json"


def read(path):
    r = vtkXMLUnstructuredGridReader()
    r.SetFileName(str(path))
    r.Update()
    assert r.GetErrorCode() == 0, path
    return r.GetOutput()


def test_the_series_is_the_run_frame_by_frame(tmp_path):
    frames = 14  # the probe meets tumour A in frame 10
    subprocess.run([CLI, "run", str(FIG6), "--no-images", "-q", "--frames", str(frames), "--vtk",
                    str(tmp_path / "vtk"), "--out", str(tmp_path / "run")], check=True)
    pvd = tmp_path / "vtk" / "series.pvd"
    root = ET.parse(pvd).getroot()  # ParaView's collection: a DataSet a body a frame, the probe last
    assert root.get("type") == "Collection"
    steps = {}
    for d in root.iter("DataSet"):
        steps.setdefault(d.get("timestep"), []).append(d)
    assert len(steps) == frames + 1  # the state at t = 0, then each frame
    assert list(steps)[0] == "0" and all(d.get("file").endswith("_start.vtu") for d in steps["0"])

    scene = sc.load_scene(FIG6, overrides={"/render/frames": frames})
    world = sc.World(scene)
    names = scene.body_names
    contact_frames = 0
    for k, (t, sets) in enumerate(steps.items()):
        if k > 0:
            world.step(scene.steps_per_frame)
        assert t == f"{world.t:.12g}"  # written as 0.033, not the steps' sum 0.033000000000000022
        assert len(t) <= 14, t
        assert [d.get("name") for d in sets] == names + ["probe"]
        for d in sets:
            g = read(pvd.parent / d.get("file"))
            assert vtk_to_numpy(g.GetFieldData().GetArray("TimeValue"))[0] == world.t
            x = vtk_to_numpy(g.GetPoints().GetData())
            if d.get("name") == "probe":
                np.testing.assert_allclose(x.mean(axis=0), world.probe_position, rtol=0, atol=1e-12)
                np.testing.assert_allclose(np.linalg.norm(x - world.probe_position, axis=1), world.probe_radius,
                                           rtol=1e-12)
                continue
            b = names[int(d.get("part"))]
            assert d.get("name") == b
            np.testing.assert_array_equal(x, world.vertices(b))
            conn = vtk_to_numpy(g.GetCells().GetConnectivityArray()).reshape(-1, 4)
            np.testing.assert_array_equal(conn, world.tets(b))
            assert set(vtk_to_numpy(g.GetCellTypesArray())) == {10}  # VTK_TETRA
            pd = g.GetPointData()
            for flag, mine in (("colliding", world.colliding(b)), ("border", world.border(b)),
                               ("stage4", np.sort(world.stage4(b)))):  # stage 4's in visiting order
                np.testing.assert_array_equal(np.flatnonzero(vtk_to_numpy(pd.GetArray(flag))), mine)
            np.testing.assert_array_equal(vtk_to_numpy(pd.GetArray("force")), world.response_forces(b))
            np.testing.assert_array_equal(vtk_to_numpy(pd.GetArray("displacement")),
                                          world.vertices(b) - world.rest_vertices(b))
            contact_frames += world.colliding(b).size > 0
    assert contact_frames >= 3


def test_a_frame_that_cannot_be_written_fails_the_run_and_leaves_a_readable_series(tmp_path):
    # The files are written off the stepping thread: an error there must still reach the run.
    vtk_dir = tmp_path / "vtk"
    (vtk_dir / "kidney_00003.vtu").mkdir(parents=True)  # frame 3's file name taken by a folder
    p = subprocess.run([CLI, "run", str(FIG6), "--no-images", "-q", "--frames", "8", "--vtk", str(vtk_dir),
                        "--out", str(tmp_path / "run")], capture_output=True, text=True)
    assert p.returncode == 1, p.stderr
    assert "output: " in p.stderr and "kidney_00003.vtu" in p.stderr, p.stderr
    root = ET.parse(vtk_dir / "series.pvd").getroot()  # the frames before it, each one complete
    stamps = sorted({float(d.get("timestep")) for d in root.iter("DataSet")})
    assert len(stamps) == 1 + 3  # t = 0 and frames 0-2
    for d in root.iter("DataSet"):
        read(vtk_dir / d.get("file"))
