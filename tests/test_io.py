"""Field and series output (core/io.py) and the command line (core/__main__.py).

- Fields: on a random stretched grid, linear fields make every cell/node value exact
  (cell-centre interpolation, corner vorticity ``dv/dx - du/dy``, pressure in Pa), so the
  ``.vtr`` must reproduce them to round-off, read back through pyvista bit for bit, in VTK's
  x-fastest cell order; the wall vorticity of a Couette flow (ghosts from the boundary
  conditions) is ``-gamma`` on the walls too; the disc's solid fraction integrates to its
  exact area.
- ``.pvd``: lists the files with their times, relative to the collection, readable by
  pyvista, rewritten atomically, resumable and truncated at a restart.
- PNG snapshots, both renderers: the image has the asked size and real content.
- The field writer of a run writes what the scene asks at the right steps and never changes
  the run.
- Command line: an invalid scene exits 2 with the one message naming the key and writes
  nothing; a short run exits 0 with its files; ``--restart`` resumes, and refuses another
  scene's checkpoint.
"""

from __future__ import annotations

import json
import math
import subprocess
import sys
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

from core import io
from core.boundaries import Boundaries
from core.fluid import FluidState
from core.grid import Axis, Grid
from core.scene import load_scene
from core.simulation import Simulation

ROOT = Path(__file__).resolve().parents[1]
CU, CV, CP = (0.3, -1.7, 2.9), (-0.4, 1.3, 0.6), (5.0, -2.0, 7.0)  # a + b x + c y
RHO_F = 998.0


def _axis(rng, n, lo=0.0, length=1.0, bc=("wall", "wall")) -> Axis:
    w = rng.uniform(0.3, 1.0, n)
    faces = lo + length * np.concatenate([[0.0], np.cumsum(w)]) / w.sum()
    faces[-1] = lo + length
    return Axis(faces, *bc)


@pytest.fixture
def linear():
    """A random stretched grid with linear u, v, p set on every padded node (ghosts too)."""
    rng = np.random.default_rng(7)
    g = Grid(_axis(rng, 13, bc=("symmetry", "wall")), _axis(rng, 17, lo=-0.2, length=1.5))
    xf, xc = g.x.padded_faces(), g.x.padded_centres()
    yf, yc = g.y.padded_faces(), g.y.padded_centres()
    lin = lambda c, X, Y: c[0] + c[1] * X[:, None] + c[2] * Y[None, :]  # noqa: E731
    s = FluidState(lin(CU, xf, yc), lin(CV, xc, yf), lin(CP, xc, yc), t=0.125, step=42)
    return g, s


def _centres(g: Grid):
    return np.meshgrid(g.x.centres, g.y.centres, indexing="ij")


def test_cell_fields_are_exact_for_linear_fields(linear):
    g, s = linear
    X, Y = _centres(g)
    f = io.cell_fields(g, s, RHO_F)
    nx, ny = g.shape
    assert f["velocity"].shape == (nx, ny, 3) and f["pressure"].shape == (nx, ny)
    np.testing.assert_allclose(f["velocity"][..., 0], CU[0] + CU[1] * X + CU[2] * Y,
                               rtol=0, atol=1e-13)
    np.testing.assert_allclose(f["velocity"][..., 1], CV[0] + CV[1] * X + CV[2] * Y,
                               rtol=0, atol=1e-13)
    assert np.all(f["velocity"][..., 2] == 0.0)
    np.testing.assert_allclose(f["pressure"], RHO_F * (CP[0] + CP[1] * X + CP[2] * Y),
                               rtol=1e-14)
    omega = CV[1] - CU[2]  # dv/dx - du/dy
    wn = io.node_vorticity(g, s)
    assert wn.shape == (nx + 1, ny + 1)
    np.testing.assert_allclose(wn, omega, rtol=1e-12)
    np.testing.assert_allclose(f["vorticity"], omega, rtol=1e-12)


def test_wall_vorticity_of_couette_flow():
    """u = gamma y between a wall at rest and a lid at gamma H (x periodic): the ghosts
    filled by the boundary conditions give omega = -gamma on every node, walls included."""
    rng = np.random.default_rng(3)
    g = Grid(_axis(rng, 8, bc=("periodic", "periodic")), _axis(rng, 21, length=2.0))
    gamma, H = 3.5, 2.0
    B = Boundaries(g, {"top": gamma * H})
    s = FluidState.zeros(g)
    s.u[:] = gamma * g.y.padded_centres()[None, :]
    B.fill_u(s.u)
    B.fill_v(s.v)
    np.testing.assert_allclose(io.node_vorticity(g, s), -gamma, rtol=1e-12)
    np.testing.assert_allclose(io.cell_vorticity(g, s), -gamma, rtol=1e-12)


def test_solid_fraction_integrates_to_the_disc_area(linear):
    g, _ = linear
    areas = g.cell_areas()
    R = 0.2
    full = io.solid_fraction(g, (0.5, 0.6, R))
    assert np.all((full >= 0) & (full <= 1)) and full.max() == 1.0
    assert np.sum(full * areas) == pytest.approx(math.pi * R * R, rel=1e-12)
    half = io.solid_fraction(g, io.Disc(0.0, 0.6, R))  # on the symmetry line x = 0
    assert np.sum(half * areas) == pytest.approx(0.5 * math.pi * R * R, rel=1e-12)


def test_vtr_round_trip(linear, tmp_path):
    g, s = linear
    nx, ny = g.shape
    disc = io.Disc(0.0, 0.6, 0.2)
    extra = {"cellwise": np.arange(nx * ny, dtype=float).reshape(nx, ny),
             "nodewise": np.ones((nx + 1, ny + 1))}
    path = io.write_vtr(tmp_path / "f.vtr", g, s, RHO_F, extra=extra, body=disc)
    assert path.exists() and not list(tmp_path.glob("*.tmp*"))
    m = io.read_vtr(path)
    assert m.n_cells == nx * ny and m.n_points == (nx + 1) * (ny + 1)
    assert np.array_equal(m.x, g.x.faces) and np.array_equal(m.y, g.y.faces)
    f = io.cell_fields(g, s, RHO_F, disc)
    for k in ("pressure", "vorticity", "solid_fraction", "cellwise"):
        ref = extra[k] if k == "cellwise" else f[k]
        assert m.cell_data[k].shape == (nx * ny,)
        assert np.array_equal(m.cell_data[k], ref.ravel(order="F")), k
    assert m.cell_data["velocity"].shape == (nx * ny, 3)
    assert np.array_equal(m.cell_data["velocity"][:, 1], f["velocity"][..., 1].ravel("F"))
    assert np.array_equal(m.point_data["vorticity_node"],
                          io.node_vorticity(g, s).ravel(order="F"))
    assert np.all(m.point_data["nodewise"] == 1.0)
    # cell order: the pressure read back is the linear field at VTK's own cell centres
    c = m.cell_centers().points
    np.testing.assert_allclose(m.cell_data["pressure"],
                               RHO_F * (CP[0] + CP[1] * c[:, 0] + CP[2] * c[:, 1]), rtol=1e-13)
    assert m.field_data["TimeValue"][0] == 0.125 and m.field_data["step"][0] == 42
    assert np.array_equal(m.field_data["body"], [0.0, 0.6, 0.2])
    with pytest.raises(ValueError, match="extra field 'bad'"):
        io.write_vtr(tmp_path / "g.vtr", g, s, RHO_F, extra={"bad": np.ones((2, 2))})
    with pytest.raises(ValueError, match=".vtr"):
        io.write_vtr(tmp_path / "g.vtk", g, s, RHO_F)


def test_pvd_collection(linear, tmp_path):
    import pyvista as pv

    g, s = linear
    pvd = io.PvdCollection(tmp_path / "run.pvd")
    times = [0.0, 0.25, 0.5]
    for i, t in enumerate(times):
        s.t = t
        pvd.add(io.write_vtr(tmp_path / "fields" / f"f{i}.vtr", g, s, RHO_F), t)
    assert not list(tmp_path.glob("*.tmp"))
    root = ET.parse(tmp_path / "run.pvd").getroot()
    assert root.get("type") == "Collection"
    ds = list(root.iter("DataSet"))
    assert [float(d.get("timestep")) for d in ds] == times
    assert [d.get("file") for d in ds] == [f"fields/f{i}.vtr" for i in range(3)]
    assert all(f.exists() for f in pvd.files)
    reader = pv.get_reader(str(tmp_path / "run.pvd"))
    assert list(reader.time_values) == times
    reader.set_active_time_value(0.25)
    block = reader.read()[0]
    assert block.field_data["TimeValue"][0] == 0.25
    # a second add of the same file replaces its entry; resume + truncate (a restart)
    pvd.add(tmp_path / "fields" / "f1.vtr", 0.25)
    assert len(pvd) == 3
    again = io.PvdCollection(tmp_path / "run.pvd", resume=True)
    assert again.times == times
    again.truncate(0.3)
    assert io.PvdCollection.read(tmp_path / "run.pvd") == [
        (0.0, "fields/f0.vtr", 0), (0.25, "fields/f1.vtr", 0)]


def _vortex_state(g: Grid) -> FluidState:
    """A Gaussian vortex near the wall, with a jet along the symmetry line."""
    xf, xc = g.x.padded_faces(), g.x.padded_centres()
    yf, yc = g.y.padded_faces(), g.y.padded_centres()

    def vel(X, Y):
        r2 = (X - 0.3) ** 2 + (Y - 0.2) ** 2
        w = np.exp(-r2 / 0.01)
        return -(Y - 0.2) * w, (X - 0.3) * w - np.exp(-X**2 / 0.02)

    u, _ = vel(xf[:, None], yc[None, :])
    _, v = vel(xc[:, None], yf[None, :])
    s = FluidState(u, v, np.zeros(g.shape_p), t=0.01, step=3)
    B = Boundaries(g)
    B.fill_u(s.u)
    B.fill_v(s.v)
    return s


@pytest.mark.parametrize("backend", ["pyvista", "matplotlib"])
def test_snapshot_png_has_content(tmp_path, backend):
    from PIL import Image

    rng = np.random.default_rng(11)
    g = Grid(_axis(rng, 60, bc=("symmetry", "wall")), _axis(rng, 90, length=1.5))
    s = _vortex_state(g)
    disc = io.Disc(0.0, 0.45, 0.1, cutoff=0.01, wall_y=0.0)
    if backend == "pyvista" and not io.rendering_check()["pyvista"]:
        pytest.skip("pyvista cannot render off-screen on this machine")
    used = io.snapshot_png(tmp_path / "s.png", g, s, disc, backend=backend,
                           panel_size=(300, 240))
    assert used == backend
    img = np.asarray(Image.open(tmp_path / "s.png").convert("RGB"))
    assert img.shape == (240, 3 * 300, 3)  # three views side by side
    assert img.std() > 20.0
    assert len(np.unique(img.reshape(-1, 3), axis=0)) > 100
    # the colour map is used both ways (a vortex: red and blue)
    r, b = img[..., 0].astype(int), img[..., 2].astype(int)
    assert np.sum(r - b > 80) > 50 and np.sum(b - r > 80) > 50
    assert not list(tmp_path.glob("*.tmp*"))


def test_headless_rendering_here():
    """Documents the machine: VTK renders off-screen without a display (EGL, llvmpipe)."""
    info = io.rendering_check()
    if not info["pyvista"]:
        pytest.skip(f"no off-screen VTK here: {info.get('error')}")
    assert info["render_window"] in ("vtkEGLRenderWindow", "vtkOSOpenGLRenderWindow",
                                     "vtkXOpenGLRenderWindow", "vtkWin32OpenGLRenderWindow",
                                     "vtkCocoaRenderWindow")


def test_series_csv_round_trip(tmp_path):
    ser = {"t": [0.1, 0.2, 1 / 3], "v": [-1e-300, math.nan, 2.0**-1074], "gap": [1, 2, 3]}
    io.write_series_csv(tmp_path / "s.csv", ser)
    back = io.read_series_csv(tmp_path / "s.csv")
    assert list(back) == ["t", "v", "gap"]
    for k in ser:
        assert np.array_equal(back[k], np.asarray(ser[k], float), equal_nan=True)
    io.write_series_csv(tmp_path / "e.csv", {"t": [], "v": []})
    assert {k: a.size for k, a in io.read_series_csv(tmp_path / "e.csv").items()} == \
        {"t": 0, "v": 0}
    with pytest.raises(ValueError, match="different lengths"):
        io.write_series_csv(tmp_path / "x.csv", {"t": [1.0], "v": [1.0, 2.0]})


# --- the field writer of a run --------------------------------------------------------------------

def _stepped(scene, n, out=None, writer_kw=None, restart_from=None):
    sim = Simulation.from_scene(scene)
    if restart_from is not None:
        sim.load_checkpoint(restart_from)
    fw = io.field_writer(sim, out, **(writer_kw or {})) if out is not None else None
    if fw is not None:
        fw.start(sim)
    while sim.state.step < n:
        dt = sim.step()
        sim.record(dt)
        if fw is not None:
            fw.after_step(sim)
        if sim.state.step == 5 and out is not None and restart_from is None:
            sim.save_checkpoint(out / "checkpoint.npz")
    return sim, fw


def test_field_writer_steps_files_and_restart(small_scene, tmp_path):
    twin, _ = _stepped(small_scene, 12)
    t = twin.series["t"]
    t_snap = 0.5 * (t[6] + t[7])  # between steps 7 and 8: written at step 8
    scene = small_scene.with_overrides(**{"output.fields_every": 5, "output.vtk": True,
                                    "output.snapshot_times": [0.0, t_snap]})
    sim, fw = _stepped(scene, 12, tmp_path, {"png_kw": {"backend": "matplotlib"}})
    assert io.field_writer(sim, tmp_path) is fw  # one writer per simulation
    # writing fields does not change the run
    assert np.array_equal(sim.state.u, twin.state.u) and sim.series == twin.series
    steps = [0, 5, 8, 10]
    idx = json.loads((tmp_path / "fields" / "index.json").read_text())
    assert [r["step"] for r in idx] == steps
    assert idx[0]["why"] == ["every", "snapshot_times[0]"] and idx[2]["why"] == [
        "snapshot_times[1]"]
    assert sorted(p.name for p in (tmp_path / "fields").glob("*.npz")) == [
        f"step_{k:07d}.npz" for k in steps]
    assert sorted(p.name for p in (tmp_path / "snapshots").glob("*.png")) == [
        "snap_00_step_0000000.png", "snap_01_step_0000008.png"]
    st, meta = io.read_fields_npz(tmp_path / "fields" / "step_0000010.npz")
    assert st.step == 10 and st.t == t[9] and np.array_equal(meta["x_faces"], sim.grid.x.faces)
    assert meta["body"][2] == small_scene.body.radius
    pvd = io.PvdCollection.read(tmp_path / "fields.pvd")
    assert [e[1] for e in pvd] == [f"fields/step_{k:07d}.vtr" for k in steps]
    assert [e[0] for e in pvd] == [0.0, t[4], t[7], t[9]]
    # restart from step 5: the later records are dropped, then written again, once each
    sim2, _ = _stepped(scene, 12, tmp_path, {"png_kw": {"backend": "matplotlib"}},
                       restart_from=tmp_path / "checkpoint.npz")
    idx2 = json.loads((tmp_path / "fields" / "index.json").read_text())
    assert [r["step"] for r in idx2] == steps
    assert [e[1] for e in io.PvdCollection.read(tmp_path / "fields.pvd")] == [
        f"fields/step_{k:07d}.vtr" for k in steps]


# --- command line ---------------------------------------------------------------------------------

@pytest.fixture
def core_cli(subprocess_env):
    """``core_cli(*args, timeout=300)``: ``python -m core *args`` in a child process."""
    def run(*args, timeout=300):
        return subprocess.run([sys.executable, "-m", "core", *map(str, args)], cwd=ROOT,
                              capture_output=True, text=True, timeout=timeout,
                              env=subprocess_env)

    return run


def test_cli_bad_scene_exits_2_naming_the_key(quick_scene, core_cli, tmp_path, capsys):
    from core.__main__ import main

    text = (ROOT / "scenes" / "seed-rebound-quick.toml").read_text()
    bad = tmp_path / "bad.toml"
    bad.write_text(text.replace("radius = 0.001", "radius = -0.001"))
    out = tmp_path / "out"
    p = core_cli("run", bad, "--out", out, "--no-progress")  # a real process: no traceback
    assert p.returncode == 2
    assert "[body] radius" in p.stderr and "-0.001" in p.stderr
    assert "Traceback" not in p.stderr and p.stdout == ""
    assert not out.exists()  # nothing written
    typo = tmp_path / "typo.toml"
    typo.write_text(text.replace("cfl = 0.5", "cfll = 0.5"))
    cases = [(["check", typo], "cfll"),
             (["run", typo, "--out", out], "cfll"),
             (["run", quick_scene.source, "--out", out, "--fields-every", "-3"],
              "[output] fields_every"),
             (["run", tmp_path / "missing.toml", "--out", out], "cannot read the file"),
             (["run", quick_scene.source], "--out")]  # a usage error
    for argv, named in cases:
        try:
            code = main([str(a) for a in argv])
        except SystemExit as e:  # argparse
            code = e.code
        assert code == 2, argv
        err = capsys.readouterr().err
        assert named in err, (argv, err)
        assert not out.exists()
    assert main(["check", str(ROOT / "scenes" / "seed-rebound-quick.toml")]) == 0
    assert "warning: [grid] gap_cells" in capsys.readouterr().out


def test_cli_run_restart_and_refusal(small_scene, core_cli, tmp_path):
    scene = tmp_path / "small.toml"
    # stop = "t_end": t_end is this scene's stop condition, the run finishes (exit 0)
    scene.write_text(small_scene.with_overrides(**{"run.stop": "t_end"}).to_toml())
    out = tmp_path / "out"
    p = core_cli("run", scene, "--out", out, "--no-progress", "--fields-every", "20", "--vtk",
             "--checkpoint-every", "20")
    assert p.returncode == 0, p.stderr
    assert "Scene 'seed-rebound-quick'" in p.stdout and "Estimated V_t" in p.stdout
    for key in ("V_t", "V_c", "e = -V_r/V_t", "St", "min gap", "status", "ms per step"):
        assert key in p.stdout
    res = json.loads((out / "results.json").read_text())
    assert res["status"] == "finished" and res["message"] == "t_end"
    assert res["t"] == pytest.approx(small_scene.run.t_end, rel=1e-12)
    ser = io.read_series_csv(out / "series.csv")
    assert ser["t"].size == res["steps"] and ser["t"][-1] == res["t"]
    assert (out / "checkpoint.npz").exists() and load_scene(out / "scene.toml").hash() == \
        res["scene_hash"]
    pvd = io.PvdCollection.read(out / "fields.pvd")
    every = list(range(0, res["steps"] + 1, 20))
    written = sorted({*every, res["steps"]})  # every 20 steps and the final state (--vtk)
    assert [e[1] for e in pvd] == [f"fields/step_{k:07d}.vtr" for k in written]
    assert all((out / e[1]).exists() for e in pvd)
    assert pvd[-1][0] == res["t"]
    # resume from the last checkpoint: same end, same steps
    p = core_cli("run", scene, "--out", out, "--no-progress", "--restart", "--fields-every",
             "20", "--vtk", "--checkpoint-every", "20")
    assert p.returncode == 0, p.stderr
    assert f"Resuming from {out / 'checkpoint.npz'}: step {every[-1]}," in p.stdout
    res2 = json.loads((out / "results.json").read_text())
    assert res2["status"] == "finished" and res2["steps"] == res["steps"]
    assert res2["t"] == res["t"]
    assert [e[1] for e in io.PvdCollection.read(out / "fields.pvd")] == [
        f"fields/step_{k:07d}.vtr" for k in written]  # truncated at the restart, rewritten
    # another scene's checkpoint is refused
    other = tmp_path / "other.toml"
    other.write_text(small_scene.with_overrides(**{"body.density": 7000.0}).to_toml())
    p = core_cli("run", other, "--out", out, "--restart", "--no-progress")
    assert p.returncode == 2 and "another scene" in p.stderr


# --- atomic writes (core/atomic.py) ---------------------------------------------------------

def test_a_writer_that_fails_half_way_leaves_the_old_file_and_no_temporary(small_scene, tmp_path,
                                                                         monkeypatch):
    """checkpoint.npz, series.csv and the fields go through core/atomic.py: a writer that
    dies half-way (disk full, a kill) leaves the previous file as it was and nothing else."""
    sim = Simulation.from_scene(small_scene)
    sim.record(sim.step())
    ckpt, csv = tmp_path / "checkpoint.npz", tmp_path / "series.csv"
    sim.save_checkpoint(ckpt)
    io.write_series_csv(csv, sim.series_arrays())
    io.write_fields_npz(tmp_path / "f.npz", sim.grid, sim.state, sim.rho_f)
    before = {p.name: p.read_bytes() for p in tmp_path.iterdir()}

    def half_then_fail(path, *args, **kwargs):
        Path(path).write_bytes(b"PK\x03\x04 half a file")
        raise OSError(28, "No space left on device")

    monkeypatch.setattr(np, "savez", half_then_fail)
    monkeypatch.setattr(np, "savetxt", half_then_fail)
    sim.record(sim.step())
    for write in (lambda: sim.save_checkpoint(ckpt),
                  lambda: io.write_series_csv(csv, sim.series_arrays()),
                  lambda: io.write_fields_npz(tmp_path / "f.npz", sim.grid, sim.state,
                                              sim.rho_f)):
        with pytest.raises(OSError, match="No space left"):
            write()
    assert {p.name: p.read_bytes() for p in tmp_path.iterdir()} == before
