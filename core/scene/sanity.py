"""Checks across keys and tables of a scene, each key on its own being valid already
(``core.scene.parse``): the domain's sides, the body inside the domain and off its walls,
the contact, the grid (bands inside the domain, cells across the contact cut-off ``eta R``,
the cell count against ``max_cells``), the viscosity of a ``target_stokes`` scene, the run's
stop and time step. Each appends its errors (and warnings: accepted, but the user should
know) as one line naming the keys, the values, the cause and the fix.
"""

from __future__ import annotations

import math
from typing import Any

from core.film import check_neck_band
from core.scene.gridding import axis_counts, coarsen_hint, film_spacing, format_bytes, wall_spacing
from core.scene.model import symmetry_sides, viscosity_from_stokes
from core.scene.schema import (
    BYTES_PER_CELL,
    DOF_NAMES,
    GAP_CELLS_ADVISED,
    MIN_GAP_CELLS,
    ON_LINE_RTOL,
    SIDES,
    Body,
    Contact,
    Domain,
    Fluid,
    GridSpec,
    Lubrication,
    Run,
    show_value,
)


def check_scene(objs: dict[str, Any], contact_given: bool, err: list[str],
                warn: list[str]) -> None:
    """The checks across tables on the tables that parsed (``objs[name]`` is None for a table
    with errors or absent); a domain or body with errors of its own is not used by the
    checks that follow, so that one mistake gives one message."""
    n0 = len(err)
    dom = objs["domain"]
    if dom is not None:
        _check_domain(dom, err)
        if len(err) > n0:
            dom = None
    body, contact, grid = objs["body"], objs["contact"], objs["grid"]
    if body is not None and dom is not None:
        n1 = len(err)
        _check_body(body, dom, err)
        if len(err) > n1:
            body = None
    lub = objs.get("lubrication")
    if contact is not None:
        _check_contact(contact, body, dom, err, warn)
    if grid is not None and dom is not None and not (contact_given and contact is None):
        _check_grid(grid, dom, body, contact, lub is not None, err, warn)
    if grid is not None and grid.kind == "rebound" and contact_given and lub is None:
        _check_gap_cells(grid, err, warn)
    if lub is not None:
        _check_lubrication(lub, grid, dom, body, contact, err, warn)
    if objs["fluid"] is not None:
        _check_fluid(objs["fluid"], body, dom, err)
    if objs["run"] is not None:
        _check_run(objs["run"], body, contact_given, err, warn)
        out = objs["output"]
        if out is not None and any(t > objs["run"].t_end for t in out.snapshot_times):
            warn.append(f"[output] snapshot_times: times after [run] t_end = "
                        f"{objs['run'].t_end!r} are never reached")


def _check_domain(dom: Domain, err: list[str]) -> None:
    for lo, hi in (("x_min", "x_max"), ("y_min", "y_max")):
        a, b = getattr(dom, lo), getattr(dom, hi)
        if not b > a:
            err.append(f"[domain] {hi} = {b!r}: must be > {lo} = {a!r}")
    for a, b in (("left", "right"), ("bottom", "top")):
        if (dom.side(a) == "periodic") != (dom.side(b) == "periodic"):
            err.append(f"[domain] {a} / {b} = {show_value(dom.side(a))} / "
                       f"{show_value(dom.side(b))}: periodic must be on both sides of an axis")
    for s in SIDES:
        v = getattr(dom, f"{s}_velocity")
        if v != 0.0 and dom.side(s) != "wall":
            err.append(f"[domain] {s}_velocity = {v!r}: a tangential velocity needs {s} = "
                       f'"wall" (it is {show_value(dom.side(s))})')


def _check_body(body: Body, dom: Domain, err: list[str]) -> None:
    r = body.radius
    if not (dom.x_min <= body.x <= dom.x_max and dom.y_min <= body.y <= dom.y_max):
        err.append(f"[body] x, y = ({body.x!r}, {body.y!r}): body outside the domain "
                   f"[{dom.x_min!r}, {dom.x_max!r}] x [{dom.y_min!r}, {dom.y_max!r}]")
        return
    on_line = symmetry_sides(dom, body)
    lines = {"left": ("x", dom.x_min, body.x - dom.x_min), "right": ("x", dom.x_max,
             dom.x_max - body.x), "bottom": ("y", dom.y_min, body.y - dom.y_min),
             "top": ("y", dom.y_max, dom.y_max - body.y)}
    for s, (ax, at, dist) in lines.items():
        kind = dom.side(s)
        if s in on_line or dist >= r:
            continue
        where = f"{ax}={at!r} ({s} side; centre at distance {dist:.6g} < R = {r!r})"
        if kind == "wall":
            err.append(f"[body] {ax} = {getattr(body, ax)!r}: body overlaps the wall at {where}")
        elif kind == "symmetry":
            err.append(f"[body] {ax} = {getattr(body, ax)!r}: body crosses the symmetry line "
                       f"at {where}; put the centre on the line (a half-disc) or at least R "
                       "away")
        else:
            err.append(f"[body] {ax} = {getattr(body, ax)!r}: body crosses the periodic side "
                       f"at {where}; bodies across periodic sides are not supported")
    if body.motion == "oscillating":
        _check_oscillation(body, dom, on_line, err)
        return
    locked: dict[str, str] = {}  # velocity component -> why it must be 0
    for s in on_line:
        normal, tangential = ("x", "y") if s in ("left", "right") else ("y", "x")
        why = f"the centre lies on the {s} symmetry line"
        locked.setdefault(normal, why)
        locked.setdefault("rotation", why)
        if body.motion == "free":
            bad = [d for d in body.dofs if d != tangential]
            if bad:
                err.append(f"[body] dofs = {list(body.dofs)!r}: {why}, so only "
                           f"[\"{tangential}\"] may be a dof (not {', '.join(bad)})")
    for dof in DOF_NAMES:
        if body.motion == "fixed":
            locked.setdefault(dof, 'a body with motion = "fixed" is at rest')
        elif body.motion == "free" and dof not in body.dofs:
            locked.setdefault(dof, f'"{dof}" is not in dofs')
    for dof, why in locked.items():
        if dof == "rotation" and body.angular_velocity != 0.0:
            err.append(f"[body] angular_velocity = {body.angular_velocity!r}: must be 0 ({why})")
        elif dof != "rotation" and body.velocity["xy".index(dof)] != 0.0:
            err.append(f"[body] velocity = {list(body.velocity)!r}: the {dof} velocity must "
                       f"be 0 ({why})")


def _check_oscillation(body: Body, dom: Domain, on_line: tuple[str, ...],
                       err: list[str]) -> None:
    """motion = "oscillating": a translation along y that sets the velocity itself, does not
    cross a symmetry line normal to it, and keeps R from the bottom and top sides over its
    whole excursion ``y +- amplitude``."""
    if list(body.velocity) != [0.0, 0.0] or body.angular_velocity != 0.0:
        err.append(f"[body] velocity = {list(body.velocity)!r}, angular_velocity = "
                   f"{body.angular_velocity!r}: must be [0.0, 0.0] and 0.0 with motion = "
                   '"oscillating" (the oscillation sets the velocity, v(0) = -2 pi f A); '
                   "remove them")
    normal = [s for s in on_line if s in ("bottom", "top")]
    if normal:
        err.append(f'[body] motion = "oscillating": the centre lies on the {normal[0]} '
                   "symmetry line, normal to the motion along y; put the symmetry line "
                   'along y ([domain] left or right = "symmetry") or move the body off it')
        return
    r, a = body.radius, body.amplitude
    for side, room in (("bottom", body.y - a - dom.y_min), ("top", dom.y_max - body.y - a)):
        if room < r:
            err.append(f"[body] amplitude = {a!r}: the oscillation y = {body.y!r} +- {a!r} "
                       f"brings the body within R = {r!r} of the {side} side "
                       f"({dom.side(side)}; closest centre distance {room:.6g}); lower "
                       "amplitude or move the body or the side at least R + amplitude away")


def _check_contact(c: Contact, body: Body | None, dom: Domain | None,
                   err: list[str], warn: list[str]) -> None:
    if dom is not None and dom.bottom != "wall":
        err.append(f'[contact] wall = "bottom": the bottom side is {show_value(dom.bottom)}, a '
                   'contact needs [domain] bottom = "wall"')
    if body is None:
        return
    if body.motion == "oscillating":
        err.append('[contact]: not with [body] motion = "oscillating" (the prescribed '
                   "oscillation cannot respond to a contact force); remove the [contact] "
                   "table")
        return
    if body.motion != "free" or "y" not in body.dofs:
        why = f'motion = "{body.motion}"' if body.motion != "free" else "y is not a dof"
        warn.append(f"[contact]: the body cannot move freely in y ({why}); the contact force "
                    "has no effect")
    if dom is not None:
        gap = body.y - dom.y_min - body.radius
        if 0.0 <= gap < c.eta * body.radius:
            warn.append(f"[body] y = {body.y!r}: released in contact (gap {gap:.6g} m < "
                        f"eta R = {c.eta * body.radius:.6g} m)")


def _check_lubrication(lub: Lubrication, grid: GridSpec | None, dom: Domain | None,
                       body: Body | None, contact: Contact | None, err: list[str],
                       warn: list[str]) -> None:
    """The film correction needs the contact (its cut-off saturates it), a body moving
    normal to the wall only, and an activation gap between eta R and R."""
    if contact is None:
        err.append("[lubrication]: needs a [contact] table (the correction saturates at the "
                   "contact cut-off eta R, where the contact model takes over)")
        return
    if body is None or grid is None or dom is None:
        return
    if body.motion != "free" or tuple(body.dofs) != ("y",):
        err.append(f"[lubrication]: corrects the normal force only; the body must move "
                   f"freely along y alone (body motion = {show_value(body.motion)}, dofs = "
                   f"{show_value(list(body.dofs))}): set [body] dofs = [\"y\"] or drop "
                   "[lubrication]")
        return
    delta = film_spacing(grid, dom, body, contact)
    if lub.neck_cells_per_radius > 0.0:
        if grid.kind != "rebound" or grid.has_wall_band:
            err.append(f"[lubrication] neck_cells_per_radius = {lub.neck_cells_per_radius:g}: "
                       'refines x over the neck of a rebound grid without the wall band '
                       '([grid] kind = "rebound", wall_band = false); this grid has '
                       + ("the wall band" if grid.kind == "rebound" else
                          f'kind = "{grid.kind}"')
                       + ": set neck_cells_per_radius = 0 or [grid] wall_band = false")
        else:
            try:
                check_neck_band(lub.neck_cells_per_radius, 2.0 * body.radius / delta,
                                contact.eta, lub.unforced_wall_rows)
            except ValueError as e:
                err.append(f"[lubrication] {e}")
    gap_a = lub.activation_cells * delta
    eta_r = contact.eta * body.radius
    where = (f"the activation gap activation_cells x Delta = {lub.activation_cells:g} x "
             f"{delta:.4g} m = {gap_a:.4g} m")
    if gap_a <= eta_r:
        err.append(f"[lubrication] activation_cells: {where} is not above the cut-off eta R = "
                   f"{eta_r:.4g} m: the grid resolves the film there and the correction would "
                   "never act; drop [lubrication], or coarsen the near-wall cells (e.g. [grid] "
                   "wall_band = false)")
    elif lub.unforced_wall_rows > lub.activation_cells:
        err.append(f"[lubrication] unforced_wall_rows = {lub.unforced_wall_rows}: above "
                   f"activation_cells = {lub.activation_cells:g}; the rows the immersed "
                   "boundary leaves unforced must lie below the activation gap, where the "
                   "correction carries the film: lower unforced_wall_rows or raise "
                   "activation_cells")
    elif gap_a > body.radius:
        err.append(f"[lubrication] activation_cells: {where} is above the radius R = "
                   f"{body.radius:.4g} m: the grid is too coarse for a film correction; refine "
                   f"the cells at the gap to at most R/activation_cells = "
                   f"{body.radius / lub.activation_cells:.4g} m, or lower activation_cells")
    else:
        hint = ""
        if not grid.has_wall_band and (lub.neck_cells_per_radius == 0.0
                                       or lub.contact_damping != "gap"):
            hint = ("; without them the contact's neck flow dissipates on the body's cells "
                    "(coarse-rebound, T-CRB-4) and the saturated damping under-damps a soft "
                    "contact: set neck_cells_per_radius = 50 and contact_damping = \"gap\"")
        warn.append("[lubrication]: experimental: its calibration (the grid's resolved "
                    "share of the film force, measured on the frozen-gap problem) holds for "
                    "a body at rest; with the neck band (neck_cells_per_radius = 50) and the "
                    "film's damping at the actual gap in contact (contact_damping = \"gap\") "
                    "a corrected rebound's e is within 0.0090 of the resolved DNS on 15 "
                    "cells per diameter, 0.0130 on 21 and 0.0138 on 30; with neither within "
                    "0.0225, 0.0137 and 0.0107 (max |e_corr - e_resolved| over "
                    "coarse-rebound's quick points, reports v0.14.0 and v0.12.1; "
                    "scenes/README.md, issue 17)" + hint)


def _check_grid(grid: GridSpec, dom: Domain, body: Body | None, contact: Contact | None,
                corrected: bool, err: list[str], warn: list[str]) -> None:
    """``corrected``: a [lubrication] table corrects the film, so the cells across eta R
    are not required."""
    if grid.kind == "banded":
        for ax, lo, hi in (("x", dom.x_min, dom.x_max), ("y", dom.y_min, dom.y_max)):
            bands = getattr(grid, f"{ax}_bands")
            tol = 1e-12 * (hi - lo)
            if abs(bands[0][0] - lo) > tol:
                err.append(f"[grid] {ax}_bands: the first band starts at {bands[0][0]!r}, it "
                           f"must start at {ax}_min = {lo!r}")
            if bands[-1][1] > hi + tol:
                err.append(f"[grid] {ax}_bands: the last band ends at {bands[-1][1]!r}, beyond "
                           f"{ax}_max = {hi!r}")
    if grid.kind == "rebound":
        if contact is None:
            err.append('[grid] kind = "rebound": needs a [contact] table (eta sets the '
                       'near-wall spacing); use kind = "banded" or "uniform" without contact')
            return
        if body is None:
            return
        if not (dom.left == "symmetry" and abs(body.x - dom.x_min) <= ON_LINE_RTOL * body.radius):
            err.append('[grid] kind = "rebound": the seed\'s grid refines around x = x_min, it '
                       'needs the body centre on the left symmetry line ([domain] left = '
                       '"symmetry", [body] x = x_min); use kind = "banded" otherwise')
            return
        if body.y + 1.5 * body.radius >= dom.y_max or 1.5 * body.radius >= dom.width:
            err.append(f'[grid] kind = "rebound": needs 1.5 R of room above the body and '
                       f"beside it ([body] y + 1.5 R = {body.y + 1.5 * body.radius:.6g} must be "
                       f"< y_max = {dom.y_max!r}, x_min + 1.5 R < x_max)")
            return
    if grid.kind == "rebound" and (body is None or contact is None):
        return
    try:
        (nx, px), (ny, py) = axis_counts(grid, dom, body, contact)
    except ValueError as exc:
        err.append(f"[grid] {'x_bands / y_bands' if grid.kind == 'banded' else 'kind'}: {exc}")
        return
    if grid.kind == "banded":
        h_last = {"x": grid.x_bands[-1][2], "y": grid.y_bands[-1][2]}
    elif grid.kind == "rebound":  # both axes end with the body band's cells
        h_last = dict.fromkeys("xy", 2.0 * body.radius / grid.cells_per_diameter)
    else:
        h_last = dict.fromkeys("xy", math.inf)
    for ax, pos, hi in (("x", px, dom.x_max), ("y", py, dom.y_max)):
        # core/grid.py shrinks the last cell to end on the boundary: allow down to half a cell
        if pos > hi + 0.5 * h_last[ax]:
            keys = f"{ax}_bands" if grid.kind == "banded" else "kind"
            err.append(f"[grid] {keys}: the bands, with the geometric transitions between them "
                       f"(ratio {grid.ratio!r}), end at {ax} = {pos:.6g}, beyond {ax}_max = "
                       f"{hi!r} by more than half a cell; shorten a band or leave more room "
                       "for the stretching")
    for ax, count in (("x", nx), ("y", ny)):
        if count < 2:
            keys = f"{ax}_bands" if grid.kind == "banded" else "kind"
            err.append(f"[grid] {keys}: the {ax} axis would have {count} cell; at least 2 are "
                       "needed (use finer bands)")
    n = nx * ny
    if n > grid.max_cells:
        err.append(f"[grid] max_cells = {grid.max_cells:_}: the grid has {nx:_} x {ny:_} = "
                   f"{n:_} cells (about {format_bytes(n * BYTES_PER_CELL)} at ~{BYTES_PER_CELL} "
                   f"bytes per cell); coarsen it ({coarsen_hint(grid.kind)}) or raise "
                   "max_cells if the machine has the memory")
    if contact is None or body is None or corrected:
        return  # a film correction replaces the cells across eta R
    if grid.kind == "rebound":
        return  # gap_cells: see _check_gap_cells
    eta_r = contact.eta * body.radius
    h = wall_spacing(grid, dom, body, contact)
    cells = eta_r / h
    key = "ny" if grid.kind == "uniform" else "y_bands"
    if cells < MIN_GAP_CELLS:
        need = f"dy <= {eta_r / MIN_GAP_CELLS:.6g} m"
        if grid.kind == "uniform":
            need += f", ny >= {math.ceil(MIN_GAP_CELLS * dom.height / eta_r - 1e-9):_}"
        err.append(f"[grid] {key} / [contact] eta: the contact cut-off eta R = {eta_r:.6g} m is "
                   f"resolved by {cells:.3g} cells at the bottom wall (dy = {h:.6g} m); at "
                   f"least {MIN_GAP_CELLS} are needed ({need}); use [grid] kind = \"rebound\" "
                   f"with gap_cells >= {GAP_CELLS_ADVISED}, or refine the wall band")
    elif cells < GAP_CELLS_ADVISED:
        warn.append(f"[grid] {key}: only {cells:.3g} cells across eta R = {eta_r:.6g} m at the "
                    f"bottom wall ({GAP_CELLS_ADVISED} advised)")


def _check_gap_cells(grid: GridSpec, err: list[str], warn: list[str]) -> None:
    """kind = "rebound": gap_cells cells across eta R (needs nothing but the grid)."""
    if grid.gap_cells < MIN_GAP_CELLS:
        err.append(f"[grid] gap_cells = {grid.gap_cells}: the contact cut-off eta R needs at "
                   f"least {MIN_GAP_CELLS} cells across it ({GAP_CELLS_ADVISED} advised, the "
                   "seed's resolution)")
    elif grid.gap_cells < GAP_CELLS_ADVISED:
        warn.append(f"[grid] gap_cells = {grid.gap_cells}: fewer than {GAP_CELLS_ADVISED} "
                    "cells across eta R (the seed's resolution); the lubrication film is "
                    "under-resolved")


def _check_fluid(fluid: Fluid, body: Body | None, dom: Domain | None, err: list[str]) -> None:
    if fluid.target_stokes is None or body is None or dom is None:
        return
    st = fluid.target_stokes
    if body.density <= fluid.density or fluid.gravity <= 0:
        err.append(f"[fluid] target_stokes = {st!r}: needs a settling body ([body] density "
                   f"= {body.density!r} must exceed [fluid] density = {fluid.density!r}, and "
                   f"gravity = {fluid.gravity!r} must be > 0); give [fluid] viscosity instead")
        return
    try:
        viscosity_from_stokes(fluid, body, dom)
    except (ValueError, ArithmeticError) as e:
        err.append(f"[fluid] target_stokes = {st!r}: cannot solve for the viscosity ({e}); "
                   "give [fluid] viscosity instead")


def _check_run(run: Run, body: Body | None, has_contact: bool, err: list[str],
               warn: list[str]) -> None:
    if run.stop == "rebound":
        if not has_contact:
            err.append('[run] stop = "rebound": needs a [contact] table')
        if body is not None and (body.motion != "free" or "y" not in body.dofs):
            err.append('[run] stop = "rebound": needs a free body with "y" in [body] dofs')
    if run.dt is not None and run.dt_max is not None and run.dt > run.dt_max:
        err.append(f"[run] dt = {run.dt!r}: larger than dt_max = {run.dt_max!r}")
    if run.dt is not None and run.dt > run.t_end:
        err.append(f"[run] dt = {run.dt!r}: larger than t_end = {run.t_end!r}")
    elif run.dt is not None and run.stop != "steady":
        _warn_forced_dt_steps(run, warn)
    if run.pressure_coupling == "converged":
        if body is None:
            err.append('[run] pressure_coupling = "converged": needs a [body] (it converges '
                       "the pressure that holds an immersed body's surface); remove the key")
        if run.stop == "steady":
            err.append('[run] pressure_coupling = "converged": not with stop = "steady" (the '
                       "steady solve converges the whole state already); remove the key")
    if run.viscous_solve == "factorized" and run.stop == "steady":
        err.append('[run] viscous_solve = "factorized": not with stop = "steady" (a steady run '
                   "marches with backward Euler to a fixed point at time steps where the "
                   "splitting error (theta nu dt)^2 Lx Ly du is not small, and the fixed point "
                   "of an immersed body depends on it); remove the key or set it to \"exact\"")


def _warn_forced_dt_steps(run: Run, warn: list[str]) -> None:
    """A forced dt whose steps to t_end exceed max_steps: the run stops at max_steps (an
    incomplete run), say where."""
    steps = math.ceil(run.t_end / run.dt * (1.0 - 1e-12))
    if steps <= run.max_steps:
        return
    warn.append(f"[run] dt = {run.dt!r}: t_end / dt = {steps:_} steps, more than max_steps = "
                f"{run.max_steps:_}: the run will stop at max_steps, at t = "
                f"{run.max_steps * run.dt:.6g} s instead of t_end = {run.t_end!r} s "
                f"(status \"incomplete\"); raise max_steps to at least {steps:_}, raise dt "
                "or lower t_end")
