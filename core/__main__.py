"""Command line of the core.

``python -m core run SCENE.toml --out DIR [--restart] [--no-progress] [--fields-every N]
[--checkpoint-every N] [--vtk]`` validates the scene, prints what will run, runs it with a
progress bar and prints the derived results; ``DIR`` gets ``results.json``, ``series.csv``,
``scene.toml`` (the canonical scene that ran), ``checkpoint.npz`` (with ``[output]
checkpoint_every`` or ``--checkpoint-every``) and the fields (``fields/``, ``fields.pvd``,
``snapshots/``) when the scene or the options ask for them (``--vtk``: the final state
always, as ``.vtr`` in ``fields.pvd``).

``python -m core check SCENE.toml...`` validates only and prints the warnings
(``--render`` also reports whether off-screen rendering works here).

Exit codes: 0 done; 2 invalid scene or command line (one message, nothing written, no
traceback); 3 the run stopped for a stated reason (``SimulationError``: blow-up, wall
reached, unstable forced dt): its message (step, time, where) is printed, ``results.json``
holds the status and the last good checkpoint is kept; 130 interrupted (Ctrl-C), with the
results so far written.
"""

from __future__ import annotations

import argparse
import math
import sys
import textwrap
import time
from pathlib import Path
from typing import Any

EXIT_OK, EXIT_SCENE, EXIT_RUN, EXIT_INTERRUPTED = 0, 2, 3, 130
# [output] keys that change what is written, not what is computed: a checkpoint of the same
# scene with other values of these may be resumed
OUTPUT_ONLY = ("fields_every", "snapshot_times", "vtk", "checkpoint_every")


class _Parser(argparse.ArgumentParser):
    def error(self, message: str):  # usage errors exit with the scene-error code
        self.print_usage(sys.stderr)
        print(f"error: {message}", file=sys.stderr)
        raise SystemExit(EXIT_SCENE)


def _parser() -> argparse.ArgumentParser:
    p = _Parser(prog="python -m core", description="Run or check a scene of the IBM + "
                "contact solver.")
    sub = p.add_subparsers(dest="command", required=True, parser_class=_Parser)
    r = sub.add_parser("run", help="run a scene")
    r.add_argument("scene", help="scene file (.toml)")
    r.add_argument("--out", required=True, help="output directory")
    r.add_argument("--restart", action="store_true",
                   help="resume from OUT/checkpoint.npz if present")
    r.add_argument("--no-progress", action="store_true", help="no progress bar")
    r.add_argument("--fields-every", type=int, metavar="N", default=None,
                   help="write the fields every N steps (overrides [output] fields_every)")
    r.add_argument("--checkpoint-every", type=int, metavar="N", default=None,
                   help="write OUT/checkpoint.npz every N steps (overrides [output] "
                        "checkpoint_every)")
    r.add_argument("--vtk", action="store_true",
                   help="write the fields as VTK too (.vtr + fields.pvd)")
    c = sub.add_parser("check", help="validate scenes (print the warnings)")
    c.add_argument("scenes", nargs="+", help="scene files (.toml)")
    c.add_argument("--render", action="store_true",
                   help="also check off-screen rendering (pyvista, else matplotlib)")
    return p


# --- text ---------------------------------------------------------------------------------

def _g(x: Any, fmt: str = ".4g", unit: str = "") -> str:
    if x is None or (isinstance(x, float) and not math.isfinite(x)):
        return "n/a"
    return f"{x:{fmt}}{(' ' + unit) if unit else ''}"


def summary(scene) -> str:
    """One paragraph: what will run."""
    from core.scene import grid_shape

    nx, ny = grid_shape(scene)
    dom, fl, b, c, r = scene.domain, scene.fluid, scene.body, scene.contact, scene.run
    mu = scene.fluid_viscosity
    kind = "Stokes" if fl.model == "stokes" else "with advection"
    parts = [f"Scene {scene.name!r}: {fl.model} ({kind}), {nx} x {ny} = {nx * ny:_} cells "
             f"({scene.grid.kind} grid) on "
             f"[{dom.x_min:g}, {dom.x_max:g}] x [{dom.y_min:g}, {dom.y_max:g}] m (left "
             f"{dom.left}, right {dom.right}, bottom {dom.bottom}, top {dom.top}); fluid "
             f"rho_f = {fl.density:g} kg/m^3, mu = {mu:.4g} Pa s, g = {fl.gravity:g} m/s^2."]
    if b is not None:
        half = " (a half-disc on the symmetry line)" if scene.body_symmetry_sides else ""
        parts.append(f"Body: disc R = {b.radius:g} m, rho_p = {b.density:g} kg/m^3, "
                     f"{b.motion} ({', '.join(b.dofs) or 'no dofs'}), released at "
                     f"({b.x:g}, {b.y:g}) m = {b.y / b.radius:.3g} R above y = 0{half}.")
        vt = scene.estimated_terminal_velocity
        if vt is not None:
            D = 2.0 * b.radius
            st = (b.density + fl.density) * D * vt / (9.0 * mu)
            re = fl.density * D * vt / mu
            tgt = f" (target {fl.target_stokes:g})" if fl.target_stokes is not None else ""
            parts.append(f"Estimated V_t = {vt:.4g} m/s, St = {st:.4g}{tgt}, Re = {re:.4g}.")
    if c is not None:
        parts.append(f"Contact: {c.model}, eta = {c.eta:g} (cut-off eta R = "
                     f"{c.eta * (b.radius if b else 0):.3g} m), alpha = {c.alpha:g}, "
                     f"E = {c.youngs_modulus:.3g} Pa, {c.steps_per_contact} steps per contact, "
                     f"dry restitution {c.dry_restitution:g}.")
    else:
        parts.append("No contact model.")
    dt = f"forced dt = {r.dt:g} s" if r.dt is not None else f"adaptive dt (CFL {r.cfl:g}, " \
        f"body CFL {r.body_cfl:g})"
    parts.append(f"Run to t_end = {r.t_end:g} s (stop: {r.stop}), {dt}.")
    o = scene.output
    outs = [f"checkpoint every {o.checkpoint_every} steps" if o.checkpoint_every
            else "no checkpoints"]
    if o.fields_every:
        outs.append(f"fields every {o.fields_every} steps")
    if o.snapshot_times:
        outs.append(f"snapshots at t = {', '.join(f'{t:g}' for t in o.snapshot_times)} s")
    if o.vtk:
        outs.append("fields as VTK (.vtr + fields.pvd), the final state included")
    parts.append("Output: " + ", ".join(outs) + ".")
    return textwrap.fill(" ".join(parts), width=100)


def results_text(res: dict[str, Any], eta: float | None = None) -> str:
    """The derived results, one per line (``eta``: compare V_c/V_t with the closed form)."""
    from core import models

    rows = []
    if "V_t" in res:
        rows += [("V_t", _g(res.get("V_t"), ".5g", "m/s")),
                 ("V_c", _g(res.get("V_c"), ".5g", "m/s")),
                 ("V_r", _g(res.get("V_r"), ".5g", "m/s")),
                 ("e = -V_r/V_t", _g(res.get("e"), ".4f")),
                 ("t_c", _g(res.get("t_c"), ".4g", "s")),
                 ("Re", _g(res.get("Re"), ".4g")), ("St", _g(res.get("St"), ".4g"))]
        St, vcvt = res.get("St"), res.get("Vc_over_Vt")
        if St is not None and vcvt is not None and eta is not None and St > 0:
            cf = float(models.vc_over_vt(St, models.critical_stokes(eta)))
            rows.append(("V_c/V_t", f"{vcvt:.4f} (closed form 1 - St_c/St = {cf:.4f})"))
        mg = res.get("min_gap")
        rows.append(("min gap", f"{_g(mg, '.4g', 'm')} ({_g(res.get('min_gap_over_R'), '.4g')}"
                                f" R)"))
    rows.append(("status", f"{res.get('status')} ({res.get('message')})"))
    steps, wall = res.get("steps") or 0, res.get("wall_time_s") or 0.0
    rows.append(("steps", f"{steps}, t = {_g(res.get('t'), '.6g', 's')}"))
    per = f", {1e3 * wall / steps:.3g} ms per step" if steps else ""
    rows.append(("wall time", f"{wall:.3g} s{per}"))
    w = max(len(k) for k, _ in rows)
    return "\n".join(f"  {k:<{w}}  {v}" for k, v in rows)


# --- commands -----------------------------------------------------------------------------------

def _comparable(scene) -> dict:
    d = scene.to_dict()
    for k in OUTPUT_ONLY:
        d.get("output", {}).pop(k, None)
    return d


def _run(args) -> int:
    from core import io
    from core.scene import SceneError, load_scene

    try:
        scene = load_scene(args.scene)
        over = {}
        if args.fields_every is not None:
            over["output.fields_every"] = args.fields_every
        if args.checkpoint_every is not None:
            over["output.checkpoint_every"] = args.checkpoint_every
        if args.vtk:
            over["output.vtk"] = True
        if over:
            scene = scene.with_overrides(**over)
    except SceneError as e:
        print(e, file=sys.stderr)
        return EXIT_SCENE
    out = Path(args.out)
    ckpt = out / "checkpoint.npz"
    if args.restart and ckpt.exists() and (out / "scene.toml").exists():
        try:
            old = load_scene(out / "scene.toml")
        except SceneError as e:
            print(f"cannot resume: {e}", file=sys.stderr)
            return EXIT_SCENE
        if _comparable(old) != _comparable(scene):
            print(f"cannot resume: {ckpt} belongs to another scene ({out / 'scene.toml'} "
                  f"differs from {args.scene} beyond the output keys); use another --out or "
                  f"drop --restart", file=sys.stderr)
            return EXIT_SCENE
    print(summary(scene))
    for w in scene.warnings:
        print(f"warning: {w}")

    from core.simulation import Simulation, SimulationError

    sim = Simulation.from_scene(scene)
    if args.restart:
        if ckpt.exists():
            try:
                sim.load_checkpoint(ckpt)
            except (OSError, ValueError, KeyError, TypeError) as e:
                print(f"cannot resume from {ckpt}: {type(e).__name__}: {e}", file=sys.stderr)
                return EXIT_SCENE
            print(f"Resuming from {ckpt}: step {sim.state.step}, t = {sim.state.t:.6g} s.")
        else:
            print(f"No checkpoint in {out}: starting from t = 0.")
    out.mkdir(parents=True, exist_ok=True)
    io._atomic_text(out / "scene.toml", scene.to_toml())
    _attach_field_writer(sim, out)
    stale = ckpt.stat().st_mtime_ns if (ckpt.exists() and not args.restart) else None
    t0 = time.perf_counter()
    code = EXIT_OK
    try:
        res = sim.run(out_dir=out, progress=not args.no_progress)
    except SimulationError as exc:
        res = sim.results()
        code = EXIT_RUN
        print(f"error: the run stopped ({exc.kind}): {exc}", file=sys.stderr)
        if ckpt.exists() and ckpt.stat().st_mtime_ns != stale:  # not a previous run's
            import numpy as np

            with np.load(ckpt, allow_pickle=False) as z:
                k, t = int(z["fluid_step"]), float(z["fluid_t"])
            print(f"the last good checkpoint is kept: {ckpt} (step {k}, t = {t:.6g} s); "
                  f"resume with --restart", file=sys.stderr)
        else:
            print("no checkpoint was written by this run (set [output] checkpoint_every "
                  "or --checkpoint-every)", file=sys.stderr)
    except KeyboardInterrupt:
        sim.status, sim.message = "interrupted", "interrupted by the user"
        res = sim._write(out)
        code = EXIT_INTERRUPTED
        print("\ninterrupted: results so far written", file=sys.stderr)
    if code == EXIT_OK and scene.output.vtk:
        _write_final_fields(sim, out)
    res["scene_hash"] = scene.hash()
    res["cli_wall_time_s"] = time.perf_counter() - t0
    io.write_json(out / "results.json", res)
    print(f"Results ({out / 'results.json'}):")
    print(results_text(res, scene.contact.eta if scene.contact is not None else None))
    return code


def _attach_field_writer(sim, out: Path) -> None:
    """Write the fields through core.io's FieldWriter after each step.

    Until ``Simulation.run`` calls the writer itself (see core/io.py, ``field_writer``),
    the step method of this instance is wrapped; the writer is one per simulation and
    idempotent per step, so the wrapper stays harmless once the driver does it."""
    from core import io

    fw = io.field_writer(sim, out)
    if fw is None:
        return
    step = sim.step

    def stepped() -> float:
        dt = step()
        fw.after_step(sim)
        return dt

    sim.step = stepped
    fw.start(sim)


def _write_final_fields(sim, out: Path) -> None:
    """With VTK output, the final state is always written (``.npz`` + ``.vtr`` in
    ``fields.pvd``), also when no ``fields_every`` / ``snapshot_times`` is set."""
    from core import io

    fw = io.field_writer(sim, out) or io.FieldWriter(out, vtk=True)
    fw.start(sim)
    if fw.last_step != sim.state.step:
        fw.write(sim, ["final"])


def _check(args) -> int:
    from core.scene import SceneError, grid_shape, load_scene

    code = EXIT_OK
    for path in args.scenes:
        try:
            s = load_scene(path)
        except SceneError as e:
            print(e, file=sys.stderr)
            code = EXIT_SCENE
            continue
        nx, ny = grid_shape(s)
        print(f"{path}: ok, {s.name}, {nx} x {ny} cells, mu = {s.fluid_viscosity:.6g} Pa s, "
              f"hash {s.hash()[:12]}")
        for w in s.warnings:
            print(f"{path}: warning: {w}")
    if args.render:
        from core.io import rendering_check

        info = rendering_check()
        how = (f"pyvista off-screen ({info.get('render_window')})" if info["pyvista"]
               else f"matplotlib (pyvista cannot render: {info.get('error', 'blank image')})")
        print(f"rendering: {how}")
    return code


def main(argv: list[str] | None = None) -> int:
    args = _parser().parse_args(sys.argv[1:] if argv is None else argv)
    return _run(args) if args.command == "run" else _check(args)


if __name__ == "__main__":
    raise SystemExit(main())
