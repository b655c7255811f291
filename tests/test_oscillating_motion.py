"""The prescribed sinusoidal body motion (``[body] motion = "oscillating"``): its exact
kinematics, the validation of its keys (messages naming the key, the allowed range and the
fix; exit code 2 from the command line), the default scenes unchanged, and a physical check
of the in-line force in the Stokes-layer regime (small KC)."""

from __future__ import annotations

import math
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from core.body import BodyState, RigidDisc
from core.scene import SceneError, load_scene, parse_scene

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "scenes"
OSC = SCENES / "oscillating-cylinder.toml"

# the canonical hashes of the presets without the motion (main at e1f4f9c plus the [run]
# viscous_solve key, whose default enters every canonical form): adding the motion's keys
# must leave every other scene's canonical form, hence its identity and every cached result,
# unchanged (verified on the merge: the motion's branch alone kept main's hashes)
PRESET_HASHES = {
    "seed-rebound-quick": "7137117ec6341b5a2aee405c5f4304d3d9f957b98c16b4ae03941a8fd9673da2",
    "seed-rebound": "4d54cb794bf792c04f95ce780ea5f9fac332b63d04fd601afb322ee615461126",
    "settling-channel": "21178cb86dac4ad5d229f8cc9503e4f465765f8b4a3f2aa9f433b1bc6d1291d4",
    "stokes-cylinder-wall": "42f074438a569dcbf73e72d87059850f12b34ed42c725305b834e7b4d9cfaeeb",
}


def _osc_dict(**body) -> dict:
    d = load_scene(OSC).to_dict()
    d["body"].update(body)
    return d


def _errors(d: dict) -> list[str]:
    with pytest.raises(SceneError) as exc:
        parse_scene(d)
    return exc.value.errors


# --- kinematics ------------------------------------------------------------------------------

def _disc(A=0.002, f=3.0, y0=0.01) -> RigidDisc:
    return RigidDisc(radius=0.001, density=1000.0, rho_f=1000.0, motion="oscillating",
                     amplitude=A, frequency=f, y0=y0)


@given(st.floats(1e-4, 1e-2), st.floats(0.1, 50.0), st.floats(-1.0, 1.0),
       st.floats(0.0, 10.0))
def test_kinematics_are_the_exact_sinusoid(A, f, y0, t):
    """y(t) = y0 - A sin(2 pi f t), v = dy/dt, a = dv/dt (Duetsch et al.'s convention)."""
    b = _disc(A, f, y0)
    y, v, a = b.kinematics(t)
    w = 2.0 * math.pi * f
    assert y == pytest.approx(y0 - A * math.sin(w * t), abs=1e-15)
    assert v == pytest.approx(-A * w * math.cos(w * t), rel=1e-12, abs=1e-15)
    assert a == pytest.approx(A * w * w * math.sin(w * t), rel=1e-12, abs=1e-12)
    assert b.max_speed == pytest.approx(w * A, rel=1e-15)


def test_advance_lands_on_the_kinematics_whatever_the_force_and_the_steps():
    b = _disc()
    s = BodyState(t=0.0, x=0.0, y=0.01, theta=0.0, u=0.0, v=b.kinematics(0.0)[1], omega=0.0)
    rng = np.random.default_rng(1)
    for dt in rng.uniform(1e-4, 0.05, 40):
        s = b.advance(s, float(dt), np.array([5.0, -3.0, 1.0]))  # the force is ignored
    y, v, _ = b.kinematics(s.t)
    assert (s.y, s.v, s.u, s.omega, s.x) == (y, v, 0.0, 0.0, 0.0)
    # quarter period: at rest at the lowest point; half period: back at y0 at -(-U) = +U
    T = 1.0 / b.frequency
    assert b.kinematics(T / 4) == pytest.approx((0.01 - 0.002, 0.0, 0.002 * (2 * math.pi
                                                 * 3.0) ** 2), abs=1e-15)
    assert b.kinematics(T / 2)[1] == pytest.approx(b.max_speed, rel=1e-12)


def test_disc_refuses_a_missing_amplitude_or_frequency():
    with pytest.raises(ValueError, match="amplitude"):
        RigidDisc(radius=0.001, density=1.0, rho_f=1.0, motion="oscillating", frequency=1.0)
    with pytest.raises(ValueError, match="frequency"):
        RigidDisc(radius=0.001, density=1.0, rho_f=1.0, motion="oscillating", amplitude=1e-3)


def test_simulation_starts_on_the_kinematics_and_keeps_a_constant_step():
    from core.simulation import Simulation

    sc = load_scene(OSC).with_overrides(**{
        "grid.x_bands": [[0.0, 0.004, 0.0004]],
        "grid.y_bands": [[-0.03, -0.016, 0.001], [-0.006, 0.006, 0.0004]],
        "run.t_end": 0.02})
    sim = Simulation.from_scene(sc)
    b = sim.body
    assert (sim.body_state.y, sim.body_state.v) == (0.0, -b.max_speed)
    dts = []
    while sim.state.t < 0.02 * (1 - 1e-12):
        dts.append(sim.step())
        sim.record(dts[-1])
    s = sim.series_arrays()
    y, v, _ = np.vectorize(b.kinematics)(s["t"])
    assert np.array_equal(s["y"], y) and np.array_equal(s["v"], v)
    # dt = body_cfl h / U_max, constant (the peak speed, not the current one)
    assert max(dts[:-2]) == min(dts[:-2]) == pytest.approx(0.25 * 0.0004 / b.max_speed)
    assert np.all(np.isfinite(s["Fy"])) and np.all(s["Fx"] == 0.0)


# --- keys: validation --------------------------------------------------------------------------

def test_the_preset_parses_with_its_values():
    s = load_scene(OSC)
    b = s.body
    assert b.motion == "oscillating" and b.frequency == 5.0
    assert 2 * math.pi * b.amplitude / b.diameter == pytest.approx(5.0)  # KC
    U = 2 * math.pi * b.frequency * b.amplitude
    assert U * b.diameter / (s.fluid.viscosity / s.fluid.density) == pytest.approx(100.0)
    assert s.body_symmetry_sides == ("left",) and s.warnings == ()
    assert parse_scene(s.to_dict()) == s and parse_scene(s.to_dict()).hash() == s.hash()


@pytest.mark.parametrize("name", sorted(PRESET_HASHES))
def test_default_scenes_unchanged(name):
    s = load_scene(SCENES / f"{name}.toml")
    assert s.hash() == PRESET_HASHES[name]
    assert "amplitude" not in s.to_dict()["body"] and "frequency" not in s.to_dict()["body"]
    assert s.body.amplitude is None and s.body.frequency is None


def test_missing_keys_name_the_key_and_its_range():
    d = _osc_dict()
    del d["body"]["amplitude"], d["body"]["frequency"]
    errs = _errors(d)
    assert any(e.startswith("[body] amplitude: required key missing (float > 0, m") for e in errs)
    assert any(e.startswith("[body] frequency: required key missing (float > 0, Hz")
               for e in errs)


@given(st.sampled_from(["amplitude", "frequency"]),
       st.one_of(st.floats(max_value=0.0, allow_nan=False), st.just(float("nan")),
                 st.just(float("inf")), st.text(max_size=5), st.booleans()))
@settings(max_examples=40, deadline=None)
def test_bad_values_are_refused_with_the_allowed_range(key, value):
    errs = _errors(_osc_dict(**{key: value}))
    assert len(errs) == 1 and errs[0].startswith(f"[body] {key} = ")
    assert "allowed: float > 0" in errs[0]


@pytest.mark.parametrize("motion", ["free", "prescribed", "fixed"])
def test_keys_refused_with_another_motion(motion):
    errs = _errors(_osc_dict(motion=motion))
    assert sorted(errs) == sorted(
        f'[body] {k}: not used with motion = "{motion}" (only with motion in {{"oscillating"}})'
        for k in ("amplitude", "frequency"))


def test_velocity_must_be_left_to_the_oscillation():
    errs = _errors(_osc_dict(velocity=[0.0, 0.01]))
    assert len(errs) == 1 and errs[0].startswith("[body] velocity = [0.0, 0.01]")
    assert "the oscillation sets the velocity" in errs[0] and "remove them" in errs[0]


def test_the_excursion_must_stay_off_the_walls():
    errs = _errors(_osc_dict(amplitude=0.0295))
    assert len(errs) == 2
    assert errs[0].startswith("[body] amplitude = 0.0295: the oscillation y = 0.0 +- 0.0295 "
                              "brings the body within R = 0.001 of the bottom side")
    assert "lower amplitude" in errs[0] and "top side" in errs[1]


def test_refused_on_a_symmetry_line_normal_to_the_motion():
    d = _osc_dict(y=-0.03, x=0.01)
    d["domain"]["bottom"] = "symmetry"
    errs = _errors(d)
    assert any("lies on the bottom symmetry line, normal to the motion along y" in e
               for e in errs)


def test_refused_with_a_contact():
    d = load_scene(SCENES / "seed-rebound-quick.toml").to_dict()
    d["body"].update(motion="oscillating", amplitude=0.002, frequency=2.0)
    del d["body"]["dofs"]
    d["run"]["stop"] = "t_end"
    errs = _errors(d)
    assert '[contact]: not with [body] motion = "oscillating" (the prescribed oscillation ' \
           "cannot respond to a contact force); remove the [contact] table" in errs


def test_cli_refuses_a_bad_oscillation_with_exit_code_2(tmp_path):
    text = OSC.read_text().replace("frequency = 5.0", "frequency = -5.0")
    bad = tmp_path / "bad.toml"
    bad.write_text(text)
    r = subprocess.run([sys.executable, "-m", "core", "run", str(bad), "--out",
                        str(tmp_path / "out")], capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2, r.stderr
    assert "[body] frequency = -5.0: " in r.stderr and "allowed: float > 0" in r.stderr
    assert "Traceback" not in r.stderr and not (tmp_path / "out").exists()


# --- physics: the Stokes-layer regime -------------------------------------------------------

def test_inertia_coefficient_in_the_stokes_layer_regime():
    """At small KC the in-line force of a cylinder oscillating in fluid at rest is linear:
    the potential-flow added mass (C_i = 1) plus the Stokes layer's share. Wang's (1968)
    expansion in beta = D^2 f/nu (as compared with by Sarpkaya, J. Fluid Mech. 165, 1986):
    C_i = 1 + 4 (pi beta)^-1/2 + (pi beta)^-3/2, here 1.507 at beta = 20 (KC = 0.5,
    Re = 10). The volume-fraction IBM is first order and the Stokes layer (thickness
    sqrt(nu T/pi) = 0.126 D) has 2 to 4 cells here, so the assertion is the physics, not
    the digits: C_i lies above the potential-flow value 1, approaches Wang's value as the
    grid is refined, and is within 10 % of it on the finer grid."""
    import verification.cases.oscillating_cylinder as oc

    pb = math.pi * 20.0
    wang = 1.0 + 4.0 * pb**-0.5 + pb**-1.5
    ci = []
    for cpd in (16.0, 32.0):
        sc = oc.osc_scene(cpd, 3).with_overrides(**{"body.amplitude": 0.5 * 0.002
                                                    / (2 * math.pi)})
        r = oc.run_scene_timed(sc)
        ci.append(oc.per_period(r, 1000.0, 0.002)[-1]["ci"])
    assert 1.0 < ci[0] < ci[1] < wang
    assert abs(ci[1] / wang - 1.0) < 0.10


# --- the case's force analysis ------------------------------------------------------------

@given(st.floats(0.5, 5.0), st.floats(0.5, 3.0), st.integers(200, 2000))
@settings(max_examples=20, deadline=None)
def test_morison_coefficients_of_a_morison_force_are_exact(cd, ci, n):
    """A force of exactly Morison's form over whole periods gives back its C_d and C_i,
    by the Fourier fundamental (v|v|'s fundamental is 8/(3 pi) of its peak) and by least
    squares, also with uneven steps (each sample weighted by its step)."""
    import verification.cases.oscillating_cylinder as oc

    b = _disc(A=0.0016, f=5.0, y0=0.0)
    rho, D = 1000.0, 0.002
    T = 1.0 / b.frequency
    # uneven steps: the even step jittered by up to 40 % (uniformly random points instead
    # leave gaps of 5 % of a period at n = 267, where the rectangle rule's O(dt) error
    # reached 5 % of C_d)
    steps = 1.0 + 0.4 * np.random.default_rng(n).uniform(-1.0, 1.0, n + 1)
    edges = np.concatenate([[0.0], np.cumsum(steps)]) * (2 * T / steps.sum())
    t, dt = edges[1:], np.diff(edges)
    v = -b.max_speed * np.cos(b.angular_frequency * t)
    acc = b.max_speed * b.angular_frequency * np.sin(b.angular_frequency * t)
    F = -0.5 * rho * D * cd * v * np.abs(v) - 0.25 * math.pi * rho * D * D * ci * acc
    m = oc.morison(t, F, dt, b, rho, D)
    assert m["cd_ls"] == pytest.approx(cd, rel=1e-9) and m["ci_ls"] == pytest.approx(ci,
                                                                                     rel=1e-9)
    # Fourier with the step-end rectangle rule: exact for even steps, O(dt) otherwise
    assert m["cd"] == pytest.approx(cd, rel=0.05) and m["ci"] == pytest.approx(ci, rel=0.05)
    even = np.linspace(0.0, 2 * T, n + 1)
    te, dte = even[1:], np.diff(even)
    ve = -b.max_speed * np.cos(b.angular_frequency * te)
    ae = b.max_speed * b.angular_frequency * np.sin(b.angular_frequency * te)
    Fe = -0.5 * rho * D * cd * ve * np.abs(ve) - 0.25 * math.pi * rho * D * D * ci * ae
    me = oc.morison(te, Fe, dte, b, rho, D)
    assert me["cd"] == pytest.approx(cd, rel=1e-3) and me["ci"] == pytest.approx(ci, rel=1e-9)
