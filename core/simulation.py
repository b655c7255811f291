"""The simulation driver: fluid + immersed body + contact, assembled from a scene.

One step (free body, explicit predictor-corrector coupling):

1. predict the body at ``t + dt`` with last step's hydrodynamic force (exact integrator);
2. advance the fluid, the immersed boundary forcing the predicted body velocity at the
   predicted position;
3. hydrodynamic force = forcing integral + change of the fluid momentum inside the body;
4. correct the body with that force, from ``t``; contact events are recorded here.

Only what the scene declares is built ("model only what a scene needs"): a Stokes scene has
no advection, a fixed or prescribed body has no body equation, no contact model is built
where none is declared, no body at all gives a plain fluid run.

The time step adapts to the advective CFL, to the body's displacement across the local cell
size, and to contact (``alpha T_H / N_c`` while in or entering contact). Non-finite fields
or a runaway CFL stop the run at once with the step, time and place; the last good
checkpoint is kept.

Why a run stopped is its ``status`` (the vocabulary of ``scenes/README.md``, "Results of a
run"): ``"finished"`` when the scene's own stop condition was met (``message``: "rebound",
"settled", "steady", or "t_end" with ``stop = "t_end"``), ``"incomplete"`` when a limit came
first (``message``: "t_end", "max_steps" or "wall_time_limit"), the kind of the
``SimulationError`` for a failure; the command line adds "running" and "interrupted". The
derived results (``core/diagnostics.py``) give ``e`` only when the run measured it.
"settled" (``stop = "rebound"``, ``e = 0``) is a body at rest near the wall before any
contact (below ``settle_fraction`` of its peak speed), or at rest in a contact that never
ended (an over-damped one: below ``settle_fraction |V_c|`` for the contact's natural time
``pi sqrt(m/k_n)``, see ``Simulation._rests_in_contact``).

Checkpoints (``save_checkpoint``, ``load_checkpoint``) hold everything a resumed run needs
to continue bit for bit; :func:`read_checkpoint` refuses a damaged file, one that is not a
checkpoint, or one of another grid, with a :class:`CheckpointError` that says so.
"""

from __future__ import annotations

import bisect
import json
import math
import time
import zipfile
import zlib
from collections.abc import Callable
from dataclasses import asdict, dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np

from core import atomic
from core.body import BodyState, ContactEvent, RigidDisc
from core.boundaries import Boundaries
from core.contact import SpringContact
from core.coupling import converged_step
from core.diagnostics import derived_results
from core.film import FilmCorrection
from core.fluid import FluidSolver, FluidState
from core.fused import all_finite
from core.fused import finite as finite_array
from core.grid import Grid
from core.ibm import DiscIBM

SERIES_KEYS = ("t", "x", "y", "u", "v", "omega", "gap", "delta_n", "Fx", "Fy", "torque",
               "F_contact", "dt", "cfl")
CFL_STABLE = 1.0  # AB2/CN: above this the explicit advection is no longer stable
CFL_RUNAWAY = 5.0  # an adaptive run whose CFL exceeds this has blown up
GROWTH = 1.2  # largest step-to-step growth of dt (keeps AB2 variable-step accurate)
HOLD = 1.25  # dt is kept until the limits allow this much more
SHRINK = 0.9  # a dt that must decrease goes this much below its limit
APPROACH_STEPS = 3.0  # steps, at least, from the current gap to contact onset
# the scene's own stop conditions, per [run] stop: reaching one finishes a run
STOP_CONDITIONS = {"t_end": ("t_end",), "rebound": ("rebound", "settled"),
                   "steady": ("steady",)}
LIMITS = ("t_end", "max_steps", "wall_time_limit")  # a limit first: the run is incomplete
# arrays every checkpoint has (series_<key> for each SERIES_KEYS column too)
CHECKPOINT_KEYS = ("fluid_u", "fluid_v", "fluid_p", "fluid_t", "fluid_step", "F_h", "S_int",
                   "dt_prev", "peak_speed", "wall_time")


class CheckpointError(ValueError):
    """A checkpoint file that cannot be resumed from; the message names the file, the cause
    and what to do."""


class SimulationError(RuntimeError):
    """A run stopped for a reason it can state (blow-up, wall reached, unstable step)."""

    def __init__(self, message: str, *, step: int | None = None, t: float | None = None,
                 kind: str = "failed"):
        where = f" (step {step}, t = {t:.6g} s)" if step is not None else ""
        super().__init__(message + where)
        self.step, self.t, self.kind = step, t, kind


@dataclass
class RunSettings:
    t_end: float
    cfl: float = 0.5
    body_cfl: float = 0.25
    dt_max: float | None = None
    dt: float | None = None  # forced fixed step
    stop: str = "t_end"  # "t_end" | "rebound" | "steady"
    after_rebound: float = 0.0
    steady_tol: float = 1e-6
    max_steps: int = 10_000_000
    wall_time_limit: float | None = None
    # "single": one pass a step (the predictor uses the previous pressure); "converged":
    # the step's pressure converged (core.coupling), to coupling_rtol
    pressure_coupling: str = "single"
    coupling_rtol: float = 1e-4
    series_every: int = 1
    checkpoint_every: int = 0
    fields_every: int = 0
    snapshot_times: tuple[float, ...] = ()
    vtk: bool = False
    # a body slower than this fraction of its peak speed near the wall, before any
    # contact, has settled without contact; one in contact (no end yet) slower than this
    # fraction of its onset speed V_c for the contact's natural time pi sqrt(m/k_n) has
    # settled in contact (Simulation._rests_in_contact): both "settled", no rebound, e = 0
    settle_fraction: float = 0.01


@dataclass
class Simulation:
    grid: Grid
    fluid: FluidSolver
    state: FluidState
    settings: RunSettings
    rho_f: float
    mu: float
    body: RigidDisc | None = None
    body_state: BodyState | None = None
    ibm: DiscIBM | None = None
    frozen: bool = False  # prescribed velocity on a body that does not move (quasi-steady)
    name: str = "run"
    series: dict[str, list[float]] = field(default_factory=lambda: {k: [] for k in SERIES_KEYS})
    F_h: np.ndarray = field(default_factory=lambda: np.zeros(3))
    S_int: np.ndarray = field(default_factory=lambda: np.zeros(3))
    dt_prev: float | None = None
    peak_speed: float = 0.0
    slow_since: float | None = None  # since when a body in contact is at rest (None: not)
    status: str = "running"
    message: str = ""
    wall_time: float = 0.0
    setup_time: float | None = None  # wall time of from_scene (and a checkpoint's load)
    field_writer: Any = field(default=None, repr=False)  # core.io's, made by run() if asked
    _cfl_at: int = -1
    _cfl_value: float = 0.0
    _axes_lists: tuple | None = None  # the grid's faces and widths as lists (_local_spacing)

    # --- construction ----------------------------------------------------------------------
    @classmethod
    def from_scene(cls, scene) -> Simulation:
        t0 = time.perf_counter()
        sim = cls._build(scene)
        sim.setup_time = time.perf_counter() - t0
        return sim

    @classmethod
    def _build(cls, scene) -> Simulation:
        from core.scene import build_grid

        grid = build_grid(scene)
        dom, fl, b, c, r, o = (scene.domain, scene.fluid, scene.body, scene.contact,
                               scene.run, scene.output)
        walls = {s: getattr(dom, f"{s}_velocity") for s in ("left", "right", "bottom", "top")}
        B = Boundaries(grid, {k: v for k, v in walls.items() if v})
        mu = float(scene.fluid_viscosity)
        stokes = fl.model == "stokes"
        steady = r.stop == "steady"
        fs = FluidSolver(grid, mu / fl.density, B, advection=not stokes,
                         theta=1.0 if steady else 0.5, timed=True,
                         viscous_solve=r.viscous_solve)
        settings = RunSettings(
            t_end=r.t_end, cfl=r.cfl, body_cfl=r.body_cfl, dt_max=r.dt_max, dt=r.dt,
            stop=r.stop, after_rebound=r.after_rebound, steady_tol=r.steady_tol,
            max_steps=r.max_steps, wall_time_limit=r.wall_time_limit,
            pressure_coupling=r.pressure_coupling,
            coupling_rtol=r.coupling_rtol if r.coupling_rtol is not None else 1e-4,
            series_every=o.series_every, checkpoint_every=o.checkpoint_every,
            fields_every=o.fields_every, snapshot_times=tuple(o.snapshot_times), vtk=o.vtk)
        sim = cls(grid=grid, fluid=fs, state=FluidState.zeros(grid), settings=settings,
                  rho_f=fl.density, mu=mu, name=scene.name)
        if b is not None:
            contact = None
            if c is not None:
                contact = SpringContact(
                    eta=c.eta, alpha=c.alpha, youngs_modulus=c.youngs_modulus,
                    steps_per_contact=c.steps_per_contact, dry_restitution=c.dry_restitution,
                    wall_y=dom.y_min,
                    min_onset_speed=1e-3 * math.sqrt(max(fl.gravity, 1e-30) * b.radius))
            sim.body = RigidDisc(radius=b.radius, density=b.density, rho_f=fl.density,
                                 gravity=fl.gravity, motion=b.motion, dofs=tuple(b.dofs),
                                 contact=contact, film=_film_of(scene, mu),
                                 **_oscillation_of(b))
            sim.body_state = BodyState(t=0.0, x=b.x, y=b.y, theta=0.0, u=b.velocity[0],
                                       v=b.velocity[1], omega=b.angular_velocity)
            if b.motion == "oscillating":  # its own kinematics at t = 0: v(0) = -U_max
                y0, v0, _ = sim.body.kinematics(0.0)
                sim.body_state = replace(sim.body_state, y=y0, v=v0)
            sim.frozen = bool(getattr(b, "frozen_position", False))
            lub = scene.lubrication
            sim.ibm = DiscIBM(grid, B, b.radius, fl.density,
                              mirror=bool(scene.body_symmetry_sides),
                              unforced_wall_rows=lub.unforced_wall_rows if lub else 0)
            if contact is not None:
                g0 = contact.gap(b.y, b.radius)
                if g0 < 0:  # released in contact: start the contact now
                    k, cn, th = contact.stiffness_and_damping(sim.body.mass, b.radius,
                                                              b.velocity[1])
                    sim.body_state = replace(sim.body_state, in_contact=True, k_n=k, c_n=cn)
                    sim.body.events.append(ContactEvent("onset", 0.0, b.y, b.velocity[1],
                                                        k, th))
        return sim

    # --- time step -------------------------------------------------------------------------
    def _local_spacing(self) -> float:
        """Smallest cell size at the body's extreme points, in its directions of motion."""
        b, s = self.body, self.body_state
        if self._axes_lists is None:  # bisect on lists: numpy's searchsorted costs more on
            # a scalar than the search itself, and this runs every step
            g = self.grid
            self._axes_lists = tuple((a.faces.tolist(), a.widths.tolist()) for a in (g.x, g.y))
        (xf, xw), (yf, yw) = self._axes_lists
        h = math.inf
        for yy in (s.y - b.radius, s.y + b.radius):  # the cell holding yy (np.searchsorted)
            h = min(h, yw[min(max(bisect.bisect_left(yf, yy) - 1, 0), len(yw) - 1)])
        if "x" in b.dofs:
            for xx in (s.x - b.radius, s.x + b.radius):
                h = min(h, xw[min(max(bisect.bisect_left(xf, xx) - 1, 0), len(xw) - 1)])
        return float(h)

    def _cfl_rate(self) -> float:
        """``max(|u|/dx + |v|/dy)`` of the current state (computed once per step)."""
        if self._cfl_at != self.state.step:
            self._cfl_value = self.fluid.max_cfl(self.state, 1.0)
            self._cfl_at = self.state.step
        return self._cfl_value

    def stable_dt_limit(self) -> float:
        """The largest stable step for the current flow (advective CFL = CFL_STABLE)."""
        c1 = self._cfl_rate() if self.fluid.advection else 0.0
        return CFL_STABLE / c1 if c1 > 0 else math.inf

    def choose_dt(self) -> float:
        st = self.settings
        if st.dt is not None:
            return min(st.dt, st.t_end - self.state.t) if st.stop != "steady" else st.dt
        lim = [st.dt_max or math.inf]
        if self.fluid.advection:
            c1 = self._cfl_rate()
            if c1 > 0:
                lim.append(st.cfl / c1)
        b, s = self.body, self.body_state
        if b is not None and b.motion == "free":
            h = self._local_spacing()
            speed = math.hypot(s.u, s.v)
            if speed > 0:
                lim.append(st.body_cfl * h / speed)
            a = abs(b.buoyant_weight) / b.mass
            if a > 0:  # from rest: the distance fallen in one step stays a fraction of h;
                # the fluid it drags along then moves ~2x as far (first-step CFL 0.97-1.07
                # at body_cfl 0.25), so a lower CFL target lowers that fraction too (at the
                # default CFL 0.5 it does not: the seed's runs are unchanged)
                lim.append(math.sqrt(2.0 * min(st.body_cfl, 0.5 * st.cfl) * h / a))
            c = b.contact
            if c is not None:
                gap = c.gap(s.y, b.radius)
                if s.in_contact:  # this contact's own duration, set at its onset
                    lim.append(math.pi * math.sqrt(b.mass / s.k_n) / c.steps_per_contact)
                elif s.v < 0.0:
                    # approaching: at least APPROACH_STEPS steps to the onset, never below the
                    # contact's limit; a sudden drop of dt (up to 80x, measured) kicks the
                    # forcing and the force with it (30-270 W), a ramp does not (0.3-8 W)
                    dt_c = c.dt_limit(b.mass, b.radius, abs(s.v))
                    lim.append(max(gap / (APPROACH_STEPS * abs(s.v)), dt_c))
        elif b is not None and b.motion == "prescribed" and not self.frozen:
            speed = math.hypot(s.u, s.v)
            if speed > 0:
                lim.append(st.body_cfl * self._local_spacing() / speed)
        elif b is not None and b.motion == "oscillating":
            # the peak speed, not the current one: dt stays constant over the period
            lim.append(st.body_cfl * self._local_spacing() / b.max_speed)
        dt = min(lim)
        if not math.isfinite(dt):
            raise SimulationError("nothing limits the time step here (no advection, no moving "
                                  "body): set [run] dt or dt_max", kind="refused")
        if self.dt_prev is not None:
            # hysteresis: keep dt while it is allowed and not much below what is allowed;
            # a constant dt keeps the implicit operators (and their factorizations) valid
            if dt >= self.dt_prev:
                dt = self.dt_prev if dt < HOLD * self.dt_prev else min(dt, GROWTH * self.dt_prev)
            else:
                dt = SHRINK * dt
        if st.stop != "steady":
            left = st.t_end - self.state.t
            # never a sliver of a last step (its force is garbage): split what is left
            dt = left if left <= dt else (0.5 * left if left < 2.0 * dt else dt)
        return dt

    # --- one step --------------------------------------------------------------------------
    def step(self) -> float:
        c0 = time.process_time()
        dt = self._step()
        T = self.fluid.timings
        if T is not None:  # the whole step's CPU time, driver included
            T.extra["step_total"] = T.extra.get("step_total", 0.0) + time.process_time() - c0
        return dt

    def _step(self) -> float:
        dt = self.choose_dt()
        s = self.state
        b, bs = self.body, self.body_state
        if b is None:
            self.fluid.step(s, dt)
        else:
            if self.frozen or b.motion == "fixed":
                pred = replace(bs, t=bs.t + dt) if self.frozen else b.advance(bs, dt, self.F_h)
            else:
                pred = b.advance(bs, dt, self.F_h, record=False)
            box: dict[str, np.ndarray] = {}
            c = self.fluid.theta * self.fluid.nu * dt

            def hook(u, v, t_new, dt_):
                box["F"] = self.ibm.force(u, v, pred.x, pred.y, pred.u, pred.v, pred.omega,
                                          dt_, c=c)

            if self.settings.pressure_coupling == "converged":
                self._count_coupling(converged_step(self.fluid, s, dt, hook,
                                                    self.settings.coupling_rtol))
            else:
                self.fluid.step(s, dt, hook)
            S_new = self.ibm.internal_momentum(s.u, s.v, pred.x, pred.y)
            F = box["F"] + (S_new - self.S_int) / dt
            self.S_int = S_new
            self.F_h = F
            if b.motion == "free":
                self.body_state = b.advance(bs, dt, F)
            else:
                self.body_state = pred
        self.dt_prev = dt
        self._check(dt)
        return dt

    def _count_coupling(self, info: dict) -> None:
        """The converged coupling's work, in the run's timings: fluid steps per step (mean
        and largest) and the steps whose pressure did not reach coupling_rtol."""
        T = self.fluid.timings
        if T is None:
            return
        x = T.extra
        x["coupling_steps"] = x.get("coupling_steps", 0) + 1
        x["coupling_products"] = x.get("coupling_products", 0) + info["products"]
        x["coupling_products_max"] = max(x.get("coupling_products_max", 0), info["products"])
        x["coupling_unconverged"] = x.get("coupling_unconverged", 0) + (not info["converged"])

    def _check(self, dt: float) -> None:
        s = self.state
        if self.fluid.advection:
            # the CFL rate, which the next step needs anyway, sums |u| and |v| over every
            # interior value of u and v: it is non-finite if one of them is (tested in
            # tests/test_operators.py), so that pass checks the velocity too (the ghosts are
            # the fills' images of those values); the pressure has its own pass
            finite = math.isfinite(self._cfl_rate()) and finite_array(s.p)
        else:
            finite = all_finite(s.u, s.v, s.p)
        if not finite:
            bad = np.argwhere(~np.isfinite(s.u))
            where = ""
            if bad.size:
                i, j = bad[0]
                xf, yc = self.grid.x.padded_faces(), self.grid.y.padded_centres()
                xi, yj = xf[min(i, xf.size - 1)], yc[min(j, yc.size - 1)]
                where = f" first at x = {xi:.4g}, y = {yj:.4g}"
            raise SimulationError(f"non-finite velocity or pressure{where}",
                                  step=s.step, t=s.t, kind="blow-up")
        if self.fluid.advection:
            cfl = self._cfl_rate() * dt
            st = self.settings
            if st.dt is not None and cfl > CFL_STABLE:
                raise SimulationError(
                    f"the forced time step dt = {st.dt:.4g} s exceeds the stable limit: "
                    f"CFL = {cfl:.3g} > {CFL_STABLE} (largest stable dt here "
                    f"~ {dt * CFL_STABLE / cfl:.4g} s); remove [run] dt or lower it",
                    step=s.step, t=s.t, kind="unstable-dt")
            if st.dt is None and cfl > CFL_RUNAWAY * max(st.cfl, 1e-12):
                raise SimulationError(f"runaway CFL = {cfl:.3g} (target {st.cfl})",
                                      step=s.step, t=s.t, kind="blow-up")
        if self.body is not None:
            bs, b = self.body_state, self.body
            if not all(math.isfinite(q) for q in (bs.x, bs.y, bs.u, bs.v, bs.omega)):
                raise SimulationError("non-finite body state", step=s.step, t=s.t,
                                      kind="blow-up")
            wall = b.contact.wall_y if b.contact is not None else self.grid.y.faces[0]
            if bs.y - b.radius <= wall and self.grid.y.lo == "wall":
                detail = ""
                if b.contact is not None:
                    detail = (f"; the contact overlap exceeded the cut-off eta R = "
                              f"{b.contact.eta * b.radius:.3g} m: the contact is too soft "
                              f"(alpha = {b.contact.alpha:g}); lower alpha, raise the Young's "
                              f"modulus or raise eta")
                raise SimulationError(f"the body reached the wall (gap "
                                      f"{bs.y - b.radius - wall:.3g} m){detail}",
                                      step=s.step, t=s.t, kind="wall-reached")

    # --- records ---------------------------------------------------------------------------
    def record(self, dt: float) -> None:
        s = self.state
        rec = self.series
        rec["t"].append(s.t)
        rec["dt"].append(dt)
        rec["cfl"].append(self._cfl_rate() * dt if self.fluid.advection else 0.0)
        if self.body is not None:
            bs, b = self.body_state, self.body
            wall = b.contact.wall_y if b.contact is not None else self.grid.y.faces[0]
            rec["x"].append(bs.x)
            rec["y"].append(bs.y)
            rec["u"].append(bs.u)
            rec["v"].append(bs.v)
            rec["omega"].append(bs.omega)
            rec["gap"].append(bs.y - b.radius - wall)
            dn = b.contact.gap(bs.y, b.radius) if b.contact is not None else math.nan
            rec["delta_n"].append(dn)
            rec["Fx"].append(float(self.F_h[0]))
            rec["Fy"].append(float(self.F_h[1]))
            rec["torque"].append(float(self.F_h[2]))
            fc = -bs.k_n * dn - bs.c_n * bs.v if bs.in_contact else 0.0
            rec["F_contact"].append(fc)
        else:
            for k in ("x", "y", "u", "v", "omega", "gap", "delta_n", "Fx", "Fy", "torque",
                      "F_contact"):
                rec[k].append(math.nan)

    def series_arrays(self) -> dict[str, np.ndarray]:
        return {k: np.asarray(v, dtype=float) for k, v in self.series.items()}

    # --- stop conditions -------------------------------------------------------------------
    def _finished(self, last_F: float | None) -> str | None:
        """Why the run stops after this step (None: it goes on). The scene's own stop
        condition is checked first, so a rebound at the step that also reaches a limit
        counts as a rebound."""
        return self._stop_condition(last_F) or self._limit_reached()

    def _limit_reached(self) -> str | None:
        st, s = self.settings, self.state
        if s.t >= st.t_end * (1 - 1e-12) and st.stop != "steady":
            return "t_end"
        if s.step >= st.max_steps:
            return "max_steps"
        if st.wall_time_limit is not None and self.wall_time >= st.wall_time_limit:
            return "wall_time_limit"
        return None

    def stopped_as(self, reason: str) -> str:
        """The status of a run that stopped for ``reason``: "finished" for the scene's own
        stop condition, "incomplete" for a limit reached before it."""
        return "finished" if reason in STOP_CONDITIONS[self.settings.stop] else "incomplete"

    def _stop_condition(self, last_F: float | None) -> str | None:
        st, s = self.settings, self.state
        if st.stop == "t_end" and s.t >= st.t_end * (1 - 1e-12):
            return "t_end"
        b = self.body
        if st.stop == "rebound" and b is not None:
            ev = b.events
            ends = [e for e in ev if e.kind == "end"]
            if ends:
                onset = next(e for e in ev if e.kind == "onset")
                if s.t >= ends[0].t + st.after_rebound * (ends[0].t - onset.t):
                    return "rebound"
            bs = self.body_state
            self.peak_speed = max(self.peak_speed, -bs.v)
            if (not ev and self.peak_speed > 0 and -bs.v < st.settle_fraction * self.peak_speed
                    and bs.y - b.radius < b.radius):
                return "settled"
            if ev and not ends and self._rests_in_contact(ev[0]):
                return "settled"
        if st.stop == "steady" and last_F is not None:
            F = float(self.F_h[1]) if b is not None else float(np.max(np.abs(s.v)))
            if abs(F - last_F) <= st.steady_tol * max(abs(F), 1e-300) and s.step > 2:
                return "steady"
        return None

    def _rests_in_contact(self, onset: ContactEvent) -> bool:
        """Whether the body, in contact since ``onset`` (no end yet), has come to rest: its
        speed below ``settle_fraction |V_c|`` continuously for the contact's natural time
        ``pi/omega_0 = pi sqrt(m/k_n)`` (the undamped spring's half period, the dry contact
        time ``alpha T_H``). An under-damped rebound is that slow only around its largest
        compression, for ~``2 settle_fraction/omega_0`` (its deceleration there is ~``omega_0
        V_c``), before it speeds up to its exit; staying that slow for ``pi/omega_0`` means
        the motion has died out (an over-damped contact: a film's ``c ~ eta^-3/2`` against a
        soft spring), and a later exit would be slower than ``settle_fraction |V_c|``: no
        rebound. Relative to ``V_c``, not the peak speed: a contact reached at ~1 % of V_t
        is slower than 1 % of the peak speed throughout and rebounds all the same. (A body
        released at rest in contact, ``V_c = 0``, takes the peak speed.)"""
        bs, st = self.body_state, self.settings
        ref = abs(onset.v) or self.peak_speed
        if not abs(bs.v) < st.settle_fraction * ref:
            self.slow_since = None
            return False
        if self.slow_since is None:
            self.slow_since = self.state.t
        return self.state.t - self.slow_since >= math.pi * math.sqrt(self.body.mass / onset.k_n)

    # --- running ---------------------------------------------------------------------------
    def run(self, out_dir: str | Path | None = None, progress: bool = True,
            on_step: Callable[[Simulation], None] | None = None) -> dict[str, Any]:
        """Run to the stop condition; write ``results.json`` and ``series.csv`` if asked.

        ``on_step(sim)`` is called after each step is recorded (pictures at chosen moments,
        say); it must only read the simulation, so it cannot change the run."""
        from tqdm import tqdm

        from core.io import field_writer

        out = Path(out_dir) if out_dir is not None else None
        st = self.settings
        if self.solves_steady():
            return self._run_steady(out)
        t_start = time.perf_counter() - self.wall_time
        bar = tqdm(total=st.t_end, unit="s", disable=not progress, leave=False,
                   bar_format="{l_bar}{bar}| t={n:.4g}/{total:.4g} s [{elapsed}<{remaining}]"
                              "{postfix}")
        bar.update(self.state.t)
        fw = field_writer(self, out)  # None unless [output] fields_every / snapshot_times
        if fw is not None:
            fw.start(self)
        try:
            if not self._stopped_at_resume():
                self._loop(out, fw, bar, t_start, progress, on_step)
        except SimulationError as exc:
            self.status, self.message = exc.kind, str(exc)
            self.wall_time = time.perf_counter() - t_start  # a failed step took time too
            bar.close()
            if out is not None:
                self._write(out)
            raise
        except BaseException:  # an interrupt or a write error: the caller reports it
            self.wall_time = time.perf_counter() - t_start
            bar.close()
            raise
        bar.close()
        return self._write(out) if out is not None else self.results()

    def solves_steady(self) -> bool:
        """Whether :meth:`run` solves the steady Stokes problem at once (no time steps)."""
        return self.settings.stop == "steady" and not self.fluid.advection and (
            self.body is None or self.frozen or self.body.motion == "fixed")

    def _stopped_at_resume(self) -> bool:
        """A resumed run checks its stop first, as the uninterrupted run did right after
        saving the checkpoint (that check also counts the checkpoint step's speed in the
        peak speed): a checkpoint taken at the stop returns at once, without a step of
        zero length."""
        if self.state.step == 0:
            return False
        reason = self._finished(None)
        if reason is not None:
            self.status, self.message = self.stopped_as(reason), reason
        return reason is not None

    def _loop(self, out: Path | None, fw, bar, t_start: float, progress: bool,
              on_step: Callable[[Simulation], None] | None) -> None:
        """Step until a stop reason; sets ``status`` and ``message``."""
        st = self.settings
        last_F = None
        while True:
            dt = self.step()
            if fw is not None:
                fw.after_step(self)
            self.wall_time = time.perf_counter() - t_start
            if self.state.step % st.series_every == 0:
                self.record(dt)
            if on_step is not None:
                on_step(self)
            bar.update(dt)
            if progress and self.state.step % 20 == 0 and self.body is not None:
                bs = self.body_state
                bar.set_postfix_str(f"y/R={bs.y / self.body.radius:.4g} "
                                    f"V={bs.v:.3g} dt={dt:.2e}")
            if out is not None and st.checkpoint_every and \
                    self.state.step % st.checkpoint_every == 0:
                self.save_checkpoint(out / "checkpoint.npz")
            reason = self._finished(last_F)
            last_F = float(self.F_h[1]) if self.body is not None else \
                float(np.max(np.abs(self.state.v)))
            if reason is not None:
                self.status, self.message = self.stopped_as(reason), reason
                return

    def _run_steady(self, out: Path | None) -> dict[str, Any]:
        from core.steady import steady_stokes

        b, bs = self.body, self.body_state
        dt = self.settings.dt or self.settings.dt_max or 1.0
        box: dict[str, np.ndarray] = {}
        c = self.fluid.theta * self.fluid.nu * dt
        hook = None
        if b is not None:
            def hook(u, v, t_new, dt_):
                box["F"] = self.ibm.force(u, v, bs.x, bs.y, bs.u, bs.v, bs.omega, dt_, c=c)
        t0 = time.perf_counter()
        self.state, info = steady_stokes(self.fluid, dt, hook, self.state,
                                         rtol=self.settings.steady_tol)
        self.wall_time = time.perf_counter() - t0
        if b is not None:
            self.F_h = box["F"]
        self.state.t = 0.0
        self.record(dt)
        if info["converged"]:
            self.status, self.message = "finished", "steady"
        else:
            self.status = "not-converged"
            self.message = (f"steady solve stopped after {info['iterations']} GMRES iterations "
                            f"at a relative residual {info['relative_residual']:.2e} > "
                            f"{self.settings.steady_tol:g}")
        self.steady_info = info
        return self._write(out) if out is not None else self.results()

    def results(self) -> dict[str, Any]:
        res: dict[str, Any] = {"name": self.name, "status": self.status,
                               "message": self.message, "steps": self.state.step,
                               "t": self.state.t, "wall_time_s": self.wall_time,
                               "grid": {"nx": self.grid.x.n, "ny": self.grid.y.n,
                                        "n_cells": self.grid.n_cells},
                               "mu": self.mu, "rho_f": self.rho_f}
        if self.fluid.timings is not None:
            res["timings"] = self.fluid.timings.as_dict()
            if self.ibm is not None:
                res["timings"]["ibm_box_solves"] = self.ibm.box_solve_time
            if self.setup_time is not None:  # wall seconds, like wall_time_s
                res["timings"]["setup_wall_s"] = self.setup_time
        if self.body is not None:
            b = self.body
            res["events"] = [asdict(e) for e in b.events]
            res["F_h"] = [float(f) for f in self.F_h]
            if b.film is not None:  # the correction's parameters, where it acts
                res["film"] = {"spacing": b.film.spacing,
                               "activation_gap": b.film.activation_gap,
                               "activation_cells": b.film.activation_cells,
                               "damping_at_cutoff": b.film.coefficient(0.0)}
            if b.motion == "free":
                res.update(derived_results(self.series_arrays(), b.events, radius=b.radius,
                                           rho_p=b.density, rho_f=self.rho_f, mu=self.mu,
                                           status=self.status, message=self.message,
                                           has_contact=b.contact is not None))
        if hasattr(self, "steady_info"):
            res["steady"] = self.steady_info
        return _plain(res)

    def _write(self, out: Path) -> dict[str, Any]:
        """``results.json`` and ``series.csv`` under ``out``, each atomically."""
        from core.io import write_series_csv

        res = self.results()
        atomic.write_json(out / "results.json", res)
        write_series_csv(out / "series.csv", self.series_arrays(), SERIES_KEYS)
        return res

    # --- checkpoint / restart --------------------------------------------------------------
    def save_checkpoint(self, path: str | Path) -> None:
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        d = {f"fluid_{k}": v for k, v in self.state.arrays().items()}
        d["F_h"], d["S_int"] = self.F_h, self.S_int
        d["dt_prev"] = np.array(np.nan if self.dt_prev is None else self.dt_prev)
        d["peak_speed"], d["wall_time"] = np.array(self.peak_speed), np.array(self.wall_time)
        d["slow_since"] = np.array(np.nan if self.slow_since is None else self.slow_since)
        for k, v in self.series.items():
            d[f"series_{k}"] = np.asarray(v, dtype=float)
        if self.body_state is not None:
            d["body_state"] = np.array(json.dumps(_plain(asdict(self.body_state))))
            d["events"] = np.array(json.dumps(_plain([asdict(e) for e in self.body.events])))
        if self.ibm is not None:  # the implicit forcing's persistent boxes: restart bitwise
            for comp, extent in self.ibm.box_extents().items():
                d[f"ibm_box_{comp}"] = np.array(extent)
        with atomic.atomic_path(path, suffix=".npz") as tmp:
            np.savez(tmp, **d)

    def load_checkpoint(self, path: str | Path) -> None:
        """Resume from a checkpoint file (:class:`CheckpointError` if it cannot be)."""
        self.restore(read_checkpoint(path), path)

    def restore(self, z: dict[str, np.ndarray], path: str | Path = "checkpoint") -> None:
        """Resume from the arrays of :func:`read_checkpoint`. Everything is checked and
        decoded first, so a refused checkpoint leaves the simulation as it was."""
        check_checkpoint(z, self.grid, self.body is not None, path)
        try:
            state = FluidState.from_arrays({k[6:]: z[k] for k in z if k.startswith("fluid_")})
            dtp = float(z["dt_prev"])
            series = {k: [float(x) for x in z[f"series_{k}"]] for k in SERIES_KEYS}
            body_state = events = None
            if self.body is not None:
                body_state = BodyState(**json.loads(str(z["body_state"])))
                events = [ContactEvent(**e) for e in json.loads(str(z["events"]))]
            boxes = {c: tuple(int(q) for q in z[f"ibm_box_{c}"])
                     for c in ("u", "v") if f"ibm_box_{c}" in z}
            scalars = float(z["peak_speed"]), float(z["wall_time"])
            slow = float(z["slow_since"]) if "slow_since" in z else math.nan  # older files
        except (TypeError, ValueError, KeyError) as e:  # JSON or fields of another version
            raise CheckpointError(f"{path}: not a checkpoint of this solver version "
                                  f"({type(e).__name__}: {e}); start afresh without "
                                  "--restart") from None
        self.state = state
        self.F_h, self.S_int = np.array(z["F_h"]), np.array(z["S_int"])
        self.dt_prev = None if math.isnan(dtp) else dtp
        self.peak_speed, self.wall_time = scalars
        self.slow_since = None if math.isnan(slow) else slow
        self.series = series
        if body_state is not None:
            self.body_state = body_state
            self.body.events[:] = events
        if self.ibm is not None:
            self.ibm.restore_boxes(boxes)


def _oscillation_of(b) -> dict[str, float]:
    """The RigidDisc keywords of an oscillating scene body (none for other motions)."""
    if b.motion != "oscillating":
        return {}
    return {"amplitude": b.amplitude, "frequency": b.frequency, "y0": b.y}


def _film_of(scene, mu: float) -> FilmCorrection | None:
    """The scene's sub-grid film correction (None without a [lubrication] table)."""
    lub = scene.lubrication
    if lub is None:
        return None
    from core.scene import film_spacing

    b, c = scene.body, scene.contact
    return FilmCorrection(mu=mu, radius=b.radius, eta=c.eta,
                          spacing=film_spacing(scene.grid, scene.domain, b, c),
                          activation_cells=lub.activation_cells,
                          unforced_wall_rows=lub.unforced_wall_rows,
                          rho_f=scene.fluid.density if lub.film_inertia else 0.0,
                          neck_cells_per_radius=float(lub.neck_cells_per_radius),
                          contact_damping=lub.contact_damping)


def _plain(x: Any) -> Any:
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (list, tuple)):
        return [_plain(v) for v in x]
    if isinstance(x, (np.floating, np.integer)):
        return x.item()
    if isinstance(x, np.bool_):
        return bool(x)
    if isinstance(x, float) and not math.isfinite(x):
        return None if math.isnan(x) else x
    return x


def read_checkpoint(path: str | Path) -> dict[str, np.ndarray]:
    """The arrays of a checkpoint file, read in full. Raises :class:`CheckpointError` for
    a file that cannot be read, is damaged or truncated, is not an ``.npz`` archive, or
    lacks arrays every checkpoint has."""
    fix = "delete it, or run without --restart to start afresh"
    try:
        with np.load(path, allow_pickle=False) as z:
            if not isinstance(z, np.lib.npyio.NpzFile):
                raise CheckpointError(f"{path}: not a checkpoint .npz (a single .npy array); "
                                      f"{fix}")
            data = {k: np.asarray(z[k]) for k in z.files}
    except CheckpointError:
        raise
    except OSError as e:
        if isinstance(e, IsADirectoryError) or Path(path).is_dir():
            raise CheckpointError(f"{path}: a folder, not a checkpoint file") from None
        raise CheckpointError(f"{path}: cannot read it ({e.strerror or e})") from None
    except (zipfile.BadZipFile, zlib.error, EOFError) as e:
        raise CheckpointError(f"{path}: damaged or truncated ({type(e).__name__}: {e}); "
                              f"{fix}") from None
    except ValueError:  # numpy took the bytes for a pickle, or an array header is broken
        raise CheckpointError(f"{path}: not a checkpoint .npz (not a zip archive of numpy "
                              f"arrays); {fix}") from None
    missing = [k for k in (*CHECKPOINT_KEYS, *(f"series_{k}" for k in SERIES_KEYS))
               if k not in data]
    if missing:
        raise CheckpointError(f"{path}: not a checkpoint of this solver: it lacks "
                              f"{', '.join(missing)}; {fix}")
    return data


def check_checkpoint(z: dict[str, np.ndarray], grid: Grid, has_body: bool,
                     path: str | Path = "checkpoint") -> None:
    """Refuse (:class:`CheckpointError`) the arrays of :func:`read_checkpoint` when they do
    not fit ``grid`` or the presence of a body: they are another scene's."""
    want = {"fluid_u": grid.shape_u, "fluid_v": grid.shape_v, "fluid_p": grid.shape_p}
    for k, shape in want.items():
        if tuple(z[k].shape) != tuple(shape):
            raise CheckpointError(
                f"{path}: another scene's checkpoint: its {k[6:]} field has the shape "
                f"{tuple(z[k].shape)}, this scene's grid needs {tuple(shape)} "
                f"({grid.x.n} x {grid.y.n} cells); use another --out or drop --restart")
    n = {z[f"series_{k}"].shape for k in SERIES_KEYS}
    if len(n) != 1 or len(next(iter(n))) != 1:
        raise CheckpointError(f"{path}: damaged: its series columns differ in length")
    if has_body != ("body_state" in z and "events" in z):
        what = "has no body state" if has_body else "has a body state"
        raise CheckpointError(f"{path}: another scene's checkpoint: it {what} and this "
                              f"scene {'has' if has_body else 'has no'} body; use another "
                              "--out or drop --restart")


def run_scene(scene, out_dir: str | Path | None = None, progress: bool = False,
              checkpoint: str | Path | None = None) -> dict[str, Any]:
    """Build and run a scene; return its results (and write them if ``out_dir``).

    A run that stops for a stated reason (``SimulationError``: blow-up, wall reached,
    unstable forced step) returns a record with that status instead of raising, so sweeps
    record it; so does a run that a limit stopped before its stop condition (status
    "incomplete", ``e`` None). ``checkpoint`` resumes from a checkpoint file of the same
    scene.
    """
    t0 = time.perf_counter()
    sim = Simulation.from_scene(scene)
    if checkpoint is not None and Path(checkpoint).exists():
        sim.load_checkpoint(checkpoint)
    sim.setup_time = time.perf_counter() - t0
    try:
        res = sim.run(out_dir=out_dir, progress=progress)
    except SimulationError:
        res = sim.results()
    res["scene_hash"] = scene.hash()
    return res
