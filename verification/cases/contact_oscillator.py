"""Case ``contact-oscillator``: the body and contact model alone (no fluid), a linear damper
standing in for lubrication, against the closed-form damped oscillator.

Problem. A disc of the seed's scene (``m = rho_p pi R^2``, rho_p = 8000 kg/m^3, R = 1 mm;
PVC wall, E = 3 GPa, alpha = 1, cut-off eta R) approaches the wall at the collision speed
``V_c = 0.2 m/s`` without gravity, under a damper ``F_h = -c_d V`` that acts all the time,
as the lubrication force does. At contact onset (gap ``delta_n = y - (1 + eta) R = 0``) the
spring ``k_n = m pi^2 / (alpha T_H)^2``, ``T_H = [(m/E)^2 R/(2 V_c)]^(1/5)`` (seed, eqs. kn
and Tc; ``core.contact.SpringContact``) switches on. The damper is the seed's lubrication
coefficient frozen at the cut-off, ``c_d = lambda = (6/sqrt 2) pi mu eta^(-3/2)`` (eq.
damp_oscill), for mu and eta of the seed's range (the experiments' apparent roughness
``eta ~ 1e-3``, mu = 2-10 mPa s), so that ``-V_r/V_c`` spans about 0.4-0.8 (quick tier;
the full tier widens the range).

The body is driven exactly as the DNS driver (``core.simulation.Simulation.step``) drives
it, with the damper in place of the fluid: per step of size dt, (1) a prediction
``RigidDisc.advance(state, dt, F_prev, record=False)`` with last step's force, (2) the
"hydrodynamic" force over the step, ``F = -c_d (V^n + V_pred)/2`` (the analogue of the
fluid force computed while the fluid advances with the predicted body), (3) the correction
``advance(state, dt, F)`` from the old state, which records the contact events. The step
is ``dt = alpha T_H / N_c`` (the driver's contact limit, ``pi sqrt(m/k_n)/N_c``) for
``N_c`` in {10, 20, 40, 80, 160}; the start is a fixed fraction of a contact time above
the cut-off (so that the onset falls inside a step), with the initial speed chosen so that
the exact collision speed is exactly V_c.

Reference (closed form of the linear damped oscillator, e.g. Landau & Lifshitz,
*Mechanics*, section 25; ``verification/CASES.md``). Approach: ``m V' = -c V``, so
``V_c = V_0 + c x_0/m`` at the onset time ``t_on = (m/c) ln(V_0/V_c)``. Contact:
``m x'' + c x' + k x = 0``, ``x(0) = 0``, ``x'(0) = -V_c``, ``gamma = c/2m``,
``omega_d = sqrt(k/m - gamma^2)``: ``x(t) = -(V_c/omega_d) e^(-gamma t) sin(omega_d t)``,
contact time ``tau = pi/omega_d``, ``V_r/V_c = -exp(-gamma tau) = -exp(-c tau/2m)`` (the
seed's eq. Vr_Vc0 with ``m* -> m``).

Check. At the default N_c = 40: ``rel_error_vr_vc <= 1e-3`` and
``rel_error_contact_time <= 1e-3``; the order of both errors in dt (fitted over the finest
three N_c, ``verification.convergence.ConvergenceTable``) ``>= 1.9``. The body integrator
is exact for a force constant over a step (closed-form free flight and oscillator, events
located inside the step), so the only error is that of holding the damper force constant
over a step: this is shown by the dry contact (``c_d = 0``: ``V_r = -V_c`` and
``t_c = alpha T_H`` to round-off, metric ``dry_max_rel_error <= 1e-12``) and by a contact
under a constant force (``const_force_max_rel_error <= 1e-12``), over random (V_c, alpha,
E, N_c), measured with the contact threshold at the origin; with the wall at y = 0 (the
DNS's coordinates) the positions' own round-off ``eps (1 + eta) R/(V_c tau)`` adds to the
errors, reported. An explicit coupling (``F = -c_d V^n``, no predictor) is run alongside
to show what the predictor-corrector buys (first order).
"""

from __future__ import annotations

import math

import numpy as np

from core.body import BodyState, RigidDisc
from core.contact import SpringContact
from theory.seed import lubrication_coefficient, vr_over_vc
from verification.case import register
from verification.convergence import ConvergenceTable, fitted_order

SCENE = dict(radius=1e-3, rho_p=8000.0, rho_f=1000.0, youngs_modulus=3e9, alpha=1.0,
             v_c=0.2, eta=0.01)

PARAMS = {
    "quick": {"n_c": [10, 20, 40, 80, 160], "n_c_default": 40,
              # (mu [Pa s], eta): c_d = (6/sqrt 2) pi mu eta^-3/2
              "dampers": [[0.002, 1e-3], [0.005, 1e-3], [0.01, 1e-3]], "main": 1,
              "start_fraction": 0.123, "hypothesis_like_samples": 20},
    "full": {"n_c": [10, 20, 40, 80, 160, 320, 640], "n_c_default": 40,
             "dampers": [[0.001, 1e-3], [0.002, 1e-3], [0.005, 1e-3], [0.01, 1e-3],
                         [0.02, 1e-3]], "main": 2,
             "start_fraction": 0.123, "hypothesis_like_samples": 200},
}


def make_body(eta: float = SCENE["eta"], alpha: float = SCENE["alpha"],
              youngs_modulus: float = SCENE["youngs_modulus"],
              radius: float = SCENE["radius"], rho_p: float = SCENE["rho_p"],
              wall_y: float = 0.0) -> RigidDisc:
    contact = SpringContact(eta=eta, alpha=alpha, youngs_modulus=youngs_modulus,
                            wall_y=wall_y)
    return RigidDisc(radius=radius, density=rho_p, rho_f=SCENE["rho_f"], gravity=0.0,
                     motion="free", dofs=("y",), contact=contact)


def exact(body: RigidDisc, c_d: float, v_c: float, x0: float) -> dict[str, float]:
    """Closed-form approach and contact (module docstring); speeds are magnitudes."""
    m = body.mass
    v0 = v_c + c_d * x0 / m
    t_on = (m / c_d) * math.log(v0 / v_c) if c_d > 0 else x0 / v_c
    k, _, t_h = body.contact.stiffness_and_damping(m, body.radius, v_c)
    g = c_d / (2.0 * m)
    wd = math.sqrt(k / m - g * g)
    tau = math.pi / wd
    return {"v0": v0, "t_on": t_on, "k": k, "T_H": t_h, "tau": tau,
            "vr_vc": float(vr_over_vc(c_d, tau, m)),  # [Vr_Vc0]: exact for this linear ODE
            "dry_time": body.contact.duration(m, body.radius, v_c)}


def drive(body: RigidDisc, c_d: float, v0: float, x0: float, dt: float,
          coupling: str = "predictor-corrector", max_steps: int = 1_000_000):
    """March the disc from gap ``x0`` above the cut-off at speed ``-v0`` until the contact
    ends; the damper force over each step as the DNS driver evaluates the fluid force."""
    body.events.clear()
    y0 = body.contact.threshold(body.radius) + x0
    s = BodyState(t=0.0, x=0.0, y=y0, theta=0.0, u=0.0, v=-v0, omega=0.0)
    F_prev = np.array([0.0, -c_d * s.v, 0.0])
    steps = 0
    while steps < max_steps:
        steps += 1
        if coupling == "explicit":
            F = np.array([0.0, -c_d * s.v, 0.0])
        else:
            pred = body.advance(s, dt, F_prev, record=False)
            F = np.array([0.0, -c_d * 0.5 * (s.v + pred.v), 0.0])
        s = body.advance(s, dt, F)
        F_prev = F
        if any(e.kind == "end" for e in body.events):
            break
    else:
        raise RuntimeError(f"no contact end after {max_steps} steps")
    onset = next(e for e in body.events if e.kind == "onset")
    end = next(e for e in body.events if e.kind == "end")
    return {"t_on": onset.t, "v_c": -onset.v, "t_c": end.t - onset.t, "v_r": end.v,
            "vr_vc": end.v / onset.v,  # signed: V_c < 0 (down), V_r > 0 (up)
            "k": onset.k_n, "steps": steps}


def run_one(body: RigidDisc, c_d: float, n_c: int, start_fraction: float,
            coupling: str = "predictor-corrector") -> dict[str, float]:
    v_c = SCENE["v_c"]
    m = body.mass
    tau_dry = body.contact.duration(m, body.radius, v_c)
    x0 = start_fraction * v_c * tau_dry
    ex = exact(body, c_d, v_c, x0)
    dt = tau_dry / n_c  # the driver's contact limit alpha T_H / N_c (at the nominal V_c)
    num = drive(body, c_d, ex["v0"], x0, dt, coupling)
    return {
        "dt": dt, "steps": num["steps"],
        "err_vr_vc": abs(num["vr_vc"] / ex["vr_vc"] - 1.0),
        "err_tc": abs(num["t_c"] / ex["tau"] - 1.0),
        "err_vc": abs(num["v_c"] / v_c - 1.0),
        "err_t_on": abs(num["t_on"] - ex["t_on"]) / ex["tau"],
        "vr_vc": num["vr_vc"], "vr_vc_exact": ex["vr_vc"], "t_c": num["t_c"],
        "tau": ex["tau"], "T_H": ex["T_H"], "k": ex["k"],
    }


def _exactness_sample(v_c, alpha, E, n_c, wall_y):
    """One dry and one constant-force contact; relative errors vs their closed forms."""
    b = make_body(alpha=alpha, youngs_modulus=E, wall_y=wall_y)
    m = b.mass
    tau = b.contact.duration(m, b.radius, v_c)
    x0 = 0.37 * v_c * tau / n_c  # onset inside the first step
    num = drive(b, 0.0, v_c, x0, tau / n_c)
    dry = {"t_c": num["t_c"], "tau": tau, "vr_vc": num["vr_vc"],
           "e_t": abs(num["t_c"] / tau - 1.0), "e_v": abs(num["vr_vc"] + 1.0),
           "e_on": abs(num["t_on"] - x0 / v_c) / tau,
           "e_energy": abs((num["v_r"] / v_c) ** 2 - 1.0)}
    # constant external force f (pushing toward the wall, a fraction of k x_max):
    # m x'' + k x = f with x(0) = 0, x'(0) = -V_c: exact end time and speed
    k = b.contact.stiffness_and_damping(m, b.radius, v_c)[0]
    w = math.sqrt(k / m)
    f = -0.3 * k * v_c / w
    d_eq = f / k
    # x = d_eq (1 - cos wt) - (V_c/w) sin wt; next zero at t = (2 pi - 2 phi)/w,
    # tan(phi) = -V_c/(w d_eq) (the contact lasts longer than pi/w under a push)
    phi = math.atan2(v_c, -w * d_eq)
    t_end = (2.0 * math.pi - 2.0 * phi) / w
    s = BodyState(t=0.0, x=0.0, y=b.contact.threshold(b.radius), theta=0.0, u=0.0,
                  v=-v_c, omega=0.0)
    b.events.clear()
    dtc = t_end / n_c
    for _ in range(10 * n_c):
        s = b.advance(s, dtc, np.array([0.0, f, 0.0]))
        if any(e.kind == "end" for e in b.events):
            break
    on = next(e for e in b.events if e.kind == "onset")
    en = next(e for e in b.events if e.kind == "end")
    const = {"t_c": en.t - on.t, "tau": t_end, "vr_vc": en.v / on.v,
             "e_t": abs((en.t - on.t) / t_end - 1.0),
             "e_v": abs(en.v / v_c - 1.0)}  # the spring returns the speed at x = 0
    # round-off scale of positions stored as coordinates: eps |y_threshold| / (V_c tau)
    coord = np.finfo(float).eps * abs(b.contact.threshold(b.radius)) / (v_c * tau)
    return dry, const, coord


def dry_and_constant_force(ctx, p) -> None:
    """The integrator alone: dry contact and constant-force contact, exact to round-off.

    Run twice: with the contact threshold at the origin (``wall_y = -(1 + eta) R``), which
    measures the integrator's own round-off, and with the wall at y = 0 as in the DNS,
    where positions near ``(1 + eta) R`` carry an absolute round-off ``eps R``, i.e. a
    relative error ``eps R/(V_c tau)`` in the event times and, through the overlap, in
    ``V_r`` (up to ~1e-11 for slow, stiff contacts).
    """
    n = int(p["hypothesis_like_samples"])
    R, eta = SCENE["radius"], SCENE["eta"]
    eps = np.finfo(float).eps
    out = {}
    rows = []
    for label, wall_y in (("threshold at y = 0", -(1.0 + eta) * R), ("wall at y = 0", 0.0)):
        rng = np.random.default_rng(20240611)
        w_dry = w_const = w_energy = w_norm = 0.0
        for i in range(n):
            v_c = float(rng.uniform(0.01, 2.0)) if i else SCENE["v_c"]
            alpha = float(rng.uniform(0.5, 10.0)) if i else SCENE["alpha"]
            E = float(10 ** rng.uniform(8, 11)) if i else SCENE["youngs_modulus"]
            n_c = int(rng.integers(2, 200)) if i else p["n_c_default"]
            dry, const, coord = _exactness_sample(v_c, alpha, E, n_c, wall_y)
            e_dry = max(dry["e_t"], dry["e_v"], dry["e_on"])
            e_const = max(const["e_t"], const["e_v"])
            w_dry, w_const = max(w_dry, e_dry), max(w_const, e_const)
            w_energy = max(w_energy, dry["e_energy"])
            w_norm = max(w_norm, max(e_dry, e_const) / (eps * n_c + coord))
            if i < 3:
                for kind, d in (("dry", dry), ("const force", const)):
                    rows.append([label, kind, v_c, alpha, E, n_c, d["t_c"], d["tau"],
                                 d["e_t"], d["vr_vc"], d["e_v"]])
        out[label] = (w_dry, w_const, w_energy, w_norm)
    w_dry, w_const, w_energy, _ = out["threshold at y = 0"]
    ctx.metric("dry_max_rel_error", w_dry)
    ctx.metric("dry_max_rel_energy_error", w_energy)
    ctx.metric("const_force_max_rel_error", w_const)
    # a step adds a few eps of round-off; at most 200 steps: 1e-12 = 200 x 20 eps
    ctx.check("dry_max_rel_error", w_dry, "<=", 1e-12)
    ctx.check("const_force_max_rel_error", w_const, "<=", 1e-12)
    c_dry, c_const, _, c_norm = out["wall at y = 0"]
    ctx.metric("dry_max_rel_error_wall_coordinates", c_dry)
    ctx.metric("const_force_max_rel_error_wall_coordinates", c_const)
    ctx.metric("max_error_over_roundoff_scale_wall_coordinates", c_norm)
    ctx.table("T-CONT-2", f"The contact integrator alone ({n} random (V_c, alpha, E, N_c) in "
              "[0.01, 2] m/s x [0.5, 10] x [1e8, 1e11] Pa x [2, 200], first rows shown), "
              "with the contact threshold at the origin and with the wall at y = 0 (the "
              "DNS's coordinates): dry contact (duration alpha T_H, V_r = -V_c, onset time "
              "x0/V_c) and contact under a constant force f = -0.3 k V_c/omega (exact end "
              "time (2 pi - 2 phi)/omega)",
              ["coordinates", "kind", "V_c [m/s]", "alpha", "E [Pa]", "N_c", "t_c [s]",
               "exact [s]", "rel error t_c", "V_r/V_c", "rel error V_r/V_c"], rows)
    ctx.note(
        f"Exactness of the contact integrator over {n} random contacts: dry "
        f"{w_dry:.2g}, constant force {w_const:.2g} (kinetic energy returned to "
        f"{w_energy:.2g}) with the threshold at the origin; {c_dry:.2g} and {c_const:.2g} "
        "with the wall at y = 0, where a position near (1 + eta) R is only known to "
        "eps R: the errors there are at most "
        f"{c_norm:.3g} times eps (N_c + (1 + eta) R/(V_c tau)), i.e. round-off of the "
        "coordinates, not of the integrator.")


@register(
    "contact-oscillator",
    title="Spring contact with a linear damper: body integrator and force coupling vs the "
          "closed-form damped oscillator",
    reference="damped oscillator m x'' + c x' + k x = 0 (closed form; verification/CASES.md); the "
              "seed's contact model (eqs. kn, Tc: k_n = m pi^2/(alpha T_H)^2, T_H = "
              "[(m/E)^2 R/(2 V_c)]^(1/5)) and V_r/V_c = -exp(-lambda tau/2m*) (eq. Vr_Vc0), "
              "lambda = (6/sqrt 2) pi mu eta^-3/2 (eq. damp_oscill)",
    params=PARAMS,
    headline="rel_error_vr_vc",
    tolerances={"rel_error_vr_vc": (0.01, 1e-12), "rel_error_contact_time": (0.01, 1e-12),
                "observed_order": (0.01, 0.0), "dry_max_rel_error": (1.0, 1e-12),
                "dry_max_rel_energy_error": (1.0, 1e-12),
                "const_force_max_rel_error": (1.0, 1e-12),
                "dry_max_rel_error_wall_coordinates": (1.0, 1e-11),
                "const_force_max_rel_error_wall_coordinates": (1.0, 1e-11),
                "max_error_over_roundoff_scale_wall_coordinates": (1.0, 100.0)},
)
def run(ctx):
    p = ctx.params
    body = make_body()
    m = body.mass
    v_c = SCENE["v_c"]
    # the seed's eq. damp_oscill: lubrication frozen at the cut-off, lambda = mu f(eta)
    dampers = [(mu, eta, float(lubrication_coefficient(mu, eta))) for mu, eta in p["dampers"]]
    mu_main, eta_main, c_main = dampers[p["main"]]
    n_cs = list(p["n_c"])

    # --- convergence in N_c, main damper, both couplings ------------------------------
    res = {cp: [run_one(body, c_main, n, p["start_fraction"], cp) for n in n_cs]
           for cp in ("predictor-corrector", "explicit")}
    pc = res["predictor-corrector"]
    tab = ConvergenceTable(h_name="dt/(alpha T_H) = 1/N_c", info=("N_c",))
    for n, r in zip(n_cs, pc, strict=True):
        tab.add_level(1.0 / n, N_c=n, vr_vc=r["err_vr_vc"], t_c=r["err_tc"],
                      v_c=r["err_vc"], t_on=r["err_t_on"])
    explicit = ConvergenceTable(h_name="dt/(alpha T_H) = 1/N_c", info=("N_c",))
    for n, r in zip(n_cs, res["explicit"], strict=True):
        explicit.add_level(1.0 / n, N_c=n, vr_vc=r["err_vr_vc"])
    fit_vr, fit_tc, fit_ex = tab.fitted("vr_vc"), tab.fitted("t_c"), explicit.fitted("vr_vc")
    order = min(fit_vr.slope, fit_tc.slope)
    ctx.metric("observed_order", order)
    ctx.metric("observed_order_vr_vc", fit_vr.slope)
    ctx.metric("observed_order_contact_time", fit_tc.slope)
    ctx.metric("observed_order_explicit_coupling_vr_vc", fit_ex.slope)
    k_def = n_cs.index(p["n_c_default"])
    r0 = pc[k_def]
    ctx.metric("rel_error_vr_vc", r0["err_vr_vc"])
    ctx.metric("rel_error_contact_time", r0["err_tc"])
    ctx.metric("rel_error_vc", r0["err_vc"])
    ctx.metric("onset_time_error_over_tau", r0["err_t_on"])
    ctx.metric("rel_error_vr_vc_explicit_coupling", res["explicit"][k_def]["err_vr_vc"])
    ctx.metric("vr_vc_exact", r0["vr_vc_exact"])
    ctx.metric("c_d", c_main)
    ctx.check("rel_error_vr_vc", r0["err_vr_vc"], "<=", 1e-3)
    ctx.check("rel_error_contact_time", r0["err_tc"], "<=", 1e-3)
    ctx.check("observed_order", order, ">=", 1.9)
    tab.to_ctx(ctx, "T-CONT-1", "Damped contact, predictor-corrector coupling (as the DNS "
               f"driver): relative errors vs N_c = alpha T_H/dt; mu = {mu_main:g} Pa s, eta = "
               f"{eta_main:g}, c_d = {c_main:.6g} N s/m^2, V_c = {v_c:g} m/s, alpha = "
               f"{SCENE['alpha']:g}, E = {SCENE['youngs_modulus']:.3g} Pa, m = {m:.6g} kg/m "
               f"(exact V_r/V_c = {r0['vr_vc_exact']:.6f}, tau = {r0['tau']:.6g} s, "
               f"T_H = {r0['T_H']:.6g} s)", float_format="{:.4e}")
    cols, rows = tab.fit_rows()
    rows.append(["vr_vc (explicit coupling)", fit_ex.slope, fit_ex.r_squared, fit_ex.stderr,
                 fit_ex.levels])
    ctx.table("T-CONT-4", "Fitted orders (finest three N_c) of the damped-contact errors",
              cols, rows)

    # --- the damper range at the default N_c --------------------------------------------
    drows = []
    for mu, eta, c in dampers:
        r = run_one(body, c, p["n_c_default"], p["start_fraction"])
        drows.append([mu, eta, c, c * r["tau"] / (2 * m), r["vr_vc_exact"], r["vr_vc"],
                      r["err_vr_vc"], r["tau"], r["t_c"], r["err_tc"]])
    worst = max(max(r[6], r[9]) for r in drows)
    ctx.metric("max_rel_error_over_dampers", worst)
    ctx.table("T-CONT-3", f"Damper range at N_c = {p['n_c_default']}: c_d = (6/sqrt 2) pi mu "
              "eta^-3/2", ["mu [Pa s]", "eta", "c_d [N s/m^2]", "c tau/2m", "V_r/V_c exact",
                           "V_r/V_c", "rel error", "tau exact [s]", "t_c [s]",
                           "rel error t_c"], drows, float_format="{:.6g}")

    dry_and_constant_force(ctx, p)

    # --- figure -----------------------------------------------------------------------
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(5.6, 4.2))
    x = np.array(n_cs, float)
    for lab, key, data, mk in (("V_r/V_c, predictor-corrector", "err_vr_vc", pc, "o"),
                               ("t_c, predictor-corrector", "err_tc", pc, "s"),
                               ("V_r/V_c, explicit", "err_vr_vc", res["explicit"], "^")):
        e = np.array([r[key] for r in data])
        f = fitted_order(1.0 / x, e)
        ax.loglog(x, e, mk + "-", label=f"{lab} (slope {f.slope:.2f})")
        xs = np.array([x[-3], x[-1]])
        ax.loglog(xs, f.predict(1.0 / xs), "k:", lw=0.8)
    ax.axvline(p["n_c_default"], color="0.6", lw=0.8, ls="--")
    ax.axhline(1e-3, color="r", lw=0.8, ls="--", label="acceptance 1e-3")
    ax.set(xlabel="N_c = alpha T_H / dt", ylabel="relative error",
           title=f"damped contact, c_d = {c_main:.4g} N s/m^2, -V_r/V_c = "
                 f"{-r0['vr_vc_exact']:.3f}")
    ax.legend(fontsize=7)
    ax.grid(True, which="both", alpha=0.3)
    ctx.figure("contact_oscillator_convergence", fig)

    ctx.note(
        f"Main damper mu = {mu_main:g} Pa s, eta = {eta_main:g}: c_d = {c_main:.5g} N s/m^2, "
        f"damping exponent c tau/2m = {c_main * r0['tau'] / (2 * m):.4f}, exact V_r/V_c = "
        f"{r0['vr_vc_exact']:.6f}. At N_c = {p['n_c_default']} the predictor-corrector "
        f"coupling gives V_r/V_c to {r0['err_vr_vc']:.3g} and the contact time to "
        f"{r0['err_tc']:.3g} (orders {fit_vr.slope:.3f} and {fit_tc.slope:.3f}); the explicit "
        f"coupling (force of the previous step) gives {res['explicit'][k_def]['err_vr_vc']:.3g}"
        f" (order {fit_ex.slope:.3f}). The contact part itself is exact: dry contacts and "
        f"constant-force contacts are reproduced to {ctx.metrics['dry_max_rel_error']:.2g} "
        f"and {ctx.metrics['const_force_max_rel_error']:.2g}, so every error above is that of "
        "holding the damper force constant over a step (the fluid coupling's analogue). "
        "That error grows with the damping: at N_c = "
        f"{p['n_c_default']} it is " + ", ".join(f"{max(r[6], r[9]):.2g} at c tau/2m = "
                                                  f"{r[3]:.3g}" for r in drows)
        + " (T-CONT-3): a strongly damped contact (small -V_r/V_c) needs more steps per "
        "contact than N_c = 40 for 1e-3.")
