"""``[run] pressure_coupling = "converged"`` (core/coupling.py): the step's pressure is its
own fixed point, the moving body's film force no longer depends on the time step, and the
scene keys are refused where they cannot apply.

The moving problem: the quick scene's disc moving at a constant 1 mm/s toward the wall in
Stokes flow, on 15 cells per diameter without the sub-eta R band, in an 8 R x 12 R half
domain (1363 cells), from 2 R to a gap of 0.2 R (about 2 cells)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from core.coupling import converged_step
from core.scene import SceneError
from core.simulation import Simulation
from theory.lubrication import jeffrey_onishi

R, V, GAP = 1e-3, 1e-3, 0.2


def _approach_scene(quick_scene, coupling: str, body_cfl: float):
    return quick_scene.with_overrides(**{
        "grid.wall_band": False, "grid.cells_per_diameter": 15.0, "fluid.model": "stokes",
        "body.motion": "prescribed", "body.velocity": [0.0, -V], "fluid.target_stokes": None,
        "fluid.viscosity": 0.017, "body.y": 2.0 * R, "domain.x_max": 8 * R,
        "domain.y_max": 12 * R, "run.body_cfl": body_cfl, "run.stop": "t_end",
        "run.t_end": (1.0 - GAP) * R / V, "run.pressure_coupling": coupling})


def _approach(quick_scene, coupling: str, body_cfl: float) -> Simulation:
    sim = Simulation.from_scene(_approach_scene(quick_scene, coupling, body_cfl))
    sim.run(progress=False)
    return sim


def _force_over_jo(sim: Simulation) -> float:
    gap = (sim.body_state.y - R) / R
    assert gap == pytest.approx(GAP, abs=1e-9)
    return float(sim.F_h[1] / (sim.mu * V * float(jeffrey_onishi(1.0 + gap))))


def test_converged_coupling_removes_the_time_step_lag_of_the_film_force(quick_scene):
    """One pass a step: the force at h = 0.2 R moves by a third between body_cfl 0.25 and
    0.1 (it lags by several steps); converged: by under 2 %, and it is the larger one."""
    single = [_force_over_jo(_approach(quick_scene, "single", b)) for b in (0.25, 0.1)]
    conv = [_force_over_jo(_approach(quick_scene, "converged", b)) for b in (0.25, 0.1)]
    assert abs(single[0] / single[1] - 1.0) > 0.2
    assert abs(conv[0] / conv[1] - 1.0) < 0.02
    assert min(conv) > max(single)


def test_the_converged_step_is_a_fixed_point_of_its_pressure(quick_scene):
    """Stepping again from the same start with the converged step's pressure as the
    predictor's reproduces that pressure (to the GMRES tolerance's order), while the
    ordinary step's pressure is far from its own fixed point."""
    sim = _approach(quick_scene, "single", 0.25)
    fl, b, bs = sim.fluid, sim.body, sim.body_state
    dt = sim.dt_prev  # the run's last step (it stopped at t_end)
    pred = b.advance(bs, dt, sim.F_h, record=False)
    c = fl.theta * fl.nu * dt

    def hook(u, v, t_new, dt_):
        sim.ibm.force(u, v, pred.x, pred.y, pred.u, pred.v, pred.omega, dt_, c=c)

    def p_out(start, q):
        w = start.copy()
        w.p[...] = q
        fl.step(w, dt, hook)
        return w.p[fl.sp]

    start = sim.state.copy()
    scale = float(np.max(np.abs(start.p[fl.sp])))
    ordinary = start.copy()
    fl.step(ordinary, dt, hook)
    miss_single = float(np.max(np.abs(p_out(start, ordinary.p) - ordinary.p[fl.sp]))) / scale
    s = start.copy()
    info = converged_step(fl, s, dt, hook, rtol=1e-8)
    assert info["converged"] and info["products"] > 2
    miss_conv = float(np.max(np.abs(p_out(start, s.p) - s.p[fl.sp]))) / scale
    assert miss_conv < 1e-5 and miss_single > 1e3 * miss_conv


def test_run_timings_count_the_coupling_work(quick_scene):
    sim = _approach(quick_scene, "converged", 0.25)
    t = sim.results()["timings"]
    assert t["coupling_steps"] == sim.state.step
    assert t["coupling_products"] >= 3 * t["coupling_steps"]
    assert t["coupling_products_max"] <= 402 and t["coupling_unconverged"] == 0
    assert "coupling_steps" not in _approach(quick_scene, "single", 0.25).results()["timings"]


def _refusal(scene, **over) -> str:
    with pytest.raises(SceneError) as e:
        scene.with_overrides(**over)
    return str(e.value)


def test_coupling_keys_are_validated(quick_scene):
    msg = _refusal(quick_scene, **{"run.pressure_coupling": "iterated"})
    assert "[run] pressure_coupling" in msg and "single" in msg and "converged" in msg
    msg = _refusal(quick_scene, **{"run.coupling_rtol": 1e-3})
    assert "[run] coupling_rtol" in msg and "not used with pressure_coupling" in msg
    msg = _refusal(quick_scene, **{"run.pressure_coupling": "converged",
                                   "run.coupling_rtol": 0.5})
    assert "[run] coupling_rtol" in msg and "0.1" in msg
    s = quick_scene.with_overrides(**{"run.pressure_coupling": "converged"})
    assert s.run.coupling_rtol == 1e-4
    assert quick_scene.run.pressure_coupling == "single" and quick_scene.run.coupling_rtol is None


def test_converged_coupling_is_refused_without_a_body_or_in_a_steady_solve():
    from core.scene import load_scene

    steady = load_scene(Path(__file__).resolve().parents[1] / "scenes"
                        / "stokes-cylinder-wall.toml")  # stop = "steady"
    msg = _refusal(steady, **{"run.pressure_coupling": "converged"})
    assert 'pressure_coupling = "converged"' in msg and 'stop = "steady"' in msg
    msg = _refusal(steady, **{"body": None, "run.stop": "t_end",
                              "run.pressure_coupling": "converged"})
    assert 'pressure_coupling = "converged"' in msg and "needs a [body]" in msg


def test_a_converged_run_restarts_bit_for_bit(quick_scene, series_diff, tmp_path):
    """Nothing but the state is carried between converged steps (GMRES starts from the
    previous pressure), so a run resumed from its checkpoint takes the same steps."""
    whole = _approach(quick_scene, "converged", 0.25)
    n = whole.state.step // 2
    whole_scene = _approach_scene(quick_scene, "converged", 0.25)
    first = Simulation.from_scene(whole_scene.with_overrides(**{
        "run.max_steps": n, "output.checkpoint_every": n}))
    first.run(out_dir=tmp_path, progress=False)
    resumed = Simulation.from_scene(_approach_scene(quick_scene, "converged", 0.25))
    resumed.load_checkpoint(tmp_path / "checkpoint.npz")
    resumed.run(progress=False)
    assert whole_scene.run.pressure_coupling == "converged"
    assert resumed.state.step == whole.state.step
    assert series_diff(whole.series_arrays(), resumed.series_arrays()) == {}
