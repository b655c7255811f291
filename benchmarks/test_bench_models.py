"""Speed of the reduced-order models: the closed forms and one ODE point.

Targets (recorded in ``extra_info``, not asserted: timings depend on the machine):
one million closed-form evaluations of ``e_general`` in under 0.1 s; one ODE ``e(St)``
point in under 20 ms.
"""

import math

import numpy as np
import pytest

from theory import ode as O
from theory import seed as M

N = 1_000_000
SCENE = dict(radius=1e-3, rho_p=8000.0, rho_f=1000.0, v_t=0.3, eta=0.01)


def test_bench_e_general_million(benchmark):
    rng = np.random.default_rng(0)
    St = rng.uniform(1.0, 1000.0, N)
    St_c = np.full(N, 18.856)
    lam = rng.uniform(0.1, 10.0, N)
    tau = rng.uniform(1e-5, 1e-3, N)
    m = np.full(N, 0.028)
    e = benchmark(M.e_general, St, St_c, lam, tau, m)
    # error against a scalar math-module evaluation of eq. e_general on a sample
    idx = rng.integers(0, N, 2000)
    ref = np.array([max(1 - St_c[i] / St[i], 0.0) * math.exp(-lam[i] * tau[i] / (2 * m[i]))
                    for i in idx])
    err = float(np.max(np.abs(e[idx] - ref)))
    benchmark.extra_info.update(n_evaluations=N, target_s=0.1, max_abs_error_vs_scalar=err)
    assert err < 1e-15


@pytest.mark.parametrize("variant", ["default", "analytic-contact", "time-approach",
                                     "along-motion"])
def test_bench_ode_point(benchmark, variant):
    """One e(St) point of the Fig.-9 scene (alpha = 4, E = 3 GPa, St = 3 St_c)."""
    St = 3 * float(M.critical_stokes(SCENE["eta"]))
    kw = {"alpha": 4.0, "youngs_modulus": 3e9}
    solve_kw = {}
    if variant == "analytic-contact":
        solve_kw["contact"] = "analytic"
    elif variant == "time-approach":
        solve_kw["approach"] = "time"
    elif variant == "along-motion":
        kw["contact_lubrication"] = "along"
    scene = O.Scene(mu=1.0, **SCENE, **kw).with_stokes(St)
    r = benchmark(O.solve, scene, **solve_kw)
    err_vc = abs(r.Vc_over_Vt - float(M.vc_over_vt_leading_order(scene.St, SCENE["eta"])))
    info = dict(n_evaluations=1, nfev=r.nfev, target_s=0.02, e=r.e,
                abs_error_vc_over_vt=err_vc)
    if variant != "along-motion":  # frozen contact: the damped-oscillator law is exact
        lam = M.lubrication_coefficient(scene.mu, SCENE["eta"])
        info["abs_error_e_vs_damped_oscillator"] = abs(
            r.e - r.Vc_over_Vt * -float(M.vr_over_vc(lam, r.tau, scene.m_star)))
        assert info["abs_error_e_vs_damped_oscillator"] < 1e-8
    benchmark.extra_info.update(info)
    assert err_vc < 1e-8 and r.rebounded


def test_bench_e_of_st_sweep(benchmark):
    """A 50-point ODE sweep (what the verification case does per alpha)."""
    scene = O.Scene(mu=1.0, alpha=4.0, youngs_modulus=3e9, **SCENE)
    St = np.geomspace(19.0, 500.0, 50)
    e = benchmark(O.e_of_st, St, scene)
    benchmark.extra_info.update(n_evaluations=St.size, target_s=50 * 0.02)
    assert np.all(np.diff(e) > 0)
