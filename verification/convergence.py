"""Convergence tools: observed orders, Richardson extrapolation, the Grid Convergence Index,
a convergence table with rates, and a log-log convergence figure.

Conventions (``verification/CASES.md``, "Definitions"):

- ``h`` is a representative grid size (cell size, time step); errors ``e`` are positive norms
  of the difference to a reference.  Refinement ratios need not be constant.
- Pairwise observed order between levels ``i`` and ``i+1``:
  ``p_i = log(e_i / e_{i+1}) / log(h_i / h_{i+1})``.
- The headline observed order is the least-squares slope of ``log e`` against ``log h`` over
  the finest three levels (:func:`fitted_order`).
- The GCI follows Celik et al. 2008, "Procedure for estimation and reporting of uncertainty
  due to discretization in CFD applications", J. Fluids Eng. 130, 078001: three grids, grid 1
  the finest, safety factor 1.25, non-constant ratios solved by the fixed-point iteration of
  the paper's Eq. (4).

Non-positive errors give NaN orders rather than an exception, so that a case records the
failure through ``ctx.check`` (NaN always fails) instead of dying half-way.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import asdict, dataclass, field
from typing import Any

import numpy as np

__all__ = [
    "ConvergenceTable",
    "GCIResult",
    "OrderFit",
    "convergence_figure",
    "fitted_order",
    "gci",
    "pairwise_orders",
    "richardson",
]

# ---------------------------------------------------------------------------------------
# observed orders


def _as_pairs(h: Sequence[float], e: Sequence[float]) -> tuple[np.ndarray, np.ndarray]:
    h = np.asarray(h, dtype=float)
    e = np.asarray(e, dtype=float)
    if h.ndim != 1 or h.shape != e.shape:
        raise ValueError(f"h and e must be 1D of the same length, got {h.shape} and {e.shape}")
    if np.any(~(h > 0)):
        raise ValueError("grid sizes h must be positive")
    return h, e


def _safe_log(x: np.ndarray) -> np.ndarray:
    with np.errstate(divide="ignore", invalid="ignore"):
        out = np.log(np.where(x > 0, x, np.nan))
    return out


def pairwise_orders(h: Sequence[float], e: Sequence[float]) -> np.ndarray:
    """Observed order between consecutive levels, in the order given (``len(h) - 1`` values).

    ``p_i = log(e_i/e_{i+1}) / log(h_i/h_{i+1})``; any refinement ratio, either direction.
    Levels with equal ``h`` or a non-positive error give NaN.
    """
    h, e = _as_pairs(h, e)
    le, lh = _safe_log(e), np.log(h)
    with np.errstate(divide="ignore", invalid="ignore"):
        p = (le[:-1] - le[1:]) / (lh[:-1] - lh[1:])
    p[~np.isfinite(p)] = np.nan
    return p


@dataclass(frozen=True)
class OrderFit:
    """Least-squares fit ``log e = slope log h + intercept`` over ``levels`` levels.

    ``r_squared`` is the coefficient of determination of the fit in log-log space (1 for
    data exactly on a power law); ``stderr`` the standard error of the slope (0 for two
    levels, where the fit is exact by construction). ``h`` and ``e`` are the levels used,
    finest first.
    """

    slope: float
    intercept: float
    r_squared: float
    stderr: float
    levels: int
    h: tuple[float, ...]
    e: tuple[float, ...]

    @property
    def constant(self) -> float:
        """``C`` of ``e = C h^p``."""
        return math.exp(self.intercept)

    def predict(self, h: float | np.ndarray) -> float | np.ndarray:
        return self.constant * np.asarray(h, dtype=float) ** self.slope


def fitted_order(h: Sequence[float], e: Sequence[float], levels: int | None = 3) -> OrderFit:
    """Slope of ``log e`` against ``log h`` over the finest ``levels`` levels (all if None).

    The finest levels are those with the smallest ``h``, whatever the order of the input.
    """
    h, e = _as_pairs(h, e)
    order = np.argsort(h)
    if levels is not None:
        if levels < 2:
            raise ValueError("a fit needs at least two levels")
        order = order[:levels]
    hs, es = h[order], e[order]
    n = len(hs)
    nan = float("nan")
    if n < 2 or not np.all(es > 0) or not np.all(np.isfinite(es)):
        return OrderFit(nan, nan, nan, nan, n, tuple(hs), tuple(es))
    x, y = np.log(hs), np.log(es)
    xm, ym = x.mean(), y.mean()
    sxx = float(np.sum((x - xm) ** 2))
    if sxx == 0.0:
        return OrderFit(nan, nan, nan, nan, n, tuple(hs), tuple(es))
    slope = float(np.sum((x - xm) * (y - ym)) / sxx)
    intercept = float(ym - slope * xm)
    resid = y - (slope * x + intercept)
    ss_res = float(np.sum(resid**2))
    ss_tot = float(np.sum((y - ym) ** 2))
    r2 = 1.0 - ss_res / ss_tot if ss_tot > 0 else 1.0
    stderr = math.sqrt(ss_res / (n - 2) / sxx) if n > 2 else 0.0
    return OrderFit(slope, intercept, r2, stderr, n, tuple(hs), tuple(es))


# ---------------------------------------------------------------------------------------
# Richardson extrapolation and GCI


def richardson(phi_fine: float, phi_coarse: float, r: float, p: float) -> float:
    """Richardson extrapolate ``(r^p phi_fine - phi_coarse) / (r^p - 1)``.

    ``r = h_coarse / h_fine > 1`` and ``p`` the (observed or formal) order.
    """
    if not r > 1:
        raise ValueError(f"refinement ratio must be > 1, got {r}")
    rp = r**p
    return (rp * phi_fine - phi_coarse) / (rp - 1.0)


@dataclass(frozen=True)
class GCIResult:
    """Celik et al. (2008) three-grid study; index 1 is the finest grid.

    Relative quantities (``e_a*``, ``e_ext*``, ``gci_*``) are fractions, not percent.
    ``gci_fine`` is GCI_12 = ``Fs e_a21 / (r21^p - 1)`` with ``e_a21 = |(phi1-phi2)/phi1|``;
    ``gci_coarse`` is GCI_23 = ``Fs e_a32 / (r32^p - 1)``, ``e_a32 = |(phi2-phi3)/phi2|``.
    ``gci_fine_abs`` is the same band in the units of ``phi`` (use it when ``phi1`` is near
    zero). ``asymptotic_ratio = GCI_23 / (r21^p GCI_12)`` is close to 1 in the asymptotic
    range.

    ``convergence`` is ``"monotonic"``, ``"oscillatory"`` (the differences change sign:
    Celik's ``s = -1`` branch), ``"divergent"``, ``"oscillatory-divergent"`` or
    ``"degenerate"`` (two equal solutions: no order can be measured). Only the first two
    give a meaningful ``p``; for oscillatory convergence the extrapolated value and the GCI
    are rough estimates (Celik: "oscillatory convergence ... should be reported").
    """

    phi: tuple[float, float, float]
    r21: float
    r32: float
    p: float
    phi_ext21: float
    phi_ext32: float
    e_a21: float
    e_a32: float
    e_ext21: float
    e_ext32: float
    gci_fine: float
    gci_coarse: float
    gci_fine_abs: float
    asymptotic_ratio: float
    convergence: str
    iterations: int
    solver: str
    safety_factor: float
    h: tuple[float, float, float] | None = None
    notes: tuple[str, ...] = field(default_factory=tuple)

    @property
    def oscillatory(self) -> bool:
        return self.convergence.startswith("oscillatory")

    @property
    def converged(self) -> bool:
        return self.convergence in ("monotonic", "oscillatory")

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _q(p: float, r21: float, r32: float, s: float) -> float:
    return math.log((r21**p - s) / (r32**p - s))


def _solve_order(ratio: float, r21: float, r32: float, s: float, tol: float,
                 max_iter: int) -> tuple[float, int, str]:
    """Celik's Eq. (4): ``p = |ln|eps32/eps21| + q(p)| / ln r21``, by fixed-point iteration.

    With a constant ratio ``q = 0`` and the first iterate is exact. The fixed point converges
    when ``ln r32 / ln r21`` lies in (0, 2); otherwise we fall back to a bracketed root of
    the same equation (same answer, different solver) and say so.
    """
    lnr21 = math.log(r21)
    la = math.log(abs(ratio))
    p = abs(la) / lnr21
    if math.isclose(r21, r32, rel_tol=1e-14):
        return p, 1, "closed form (constant ratio)"
    for it in range(1, max_iter + 1):
        if p <= 0:
            break
        try:
            p_new = abs(la + _q(p, r21, r32, s)) / lnr21
        except (ValueError, ZeroDivisionError, OverflowError):
            break
        if abs(p_new - p) <= tol * max(1.0, abs(p)):
            return p_new, it, "fixed-point iteration"
        p = p_new
    # Fallback: the signed form of the same equation, F(p) = p ln r21 - ln|E| - q(p), is
    # increasing in p (it is the log of the predicted over the measured ratio), so a bracket
    # from p -> 0+ upwards finds the root whenever the data converge.
    from scipy.optimize import brentq

    def f(x: float) -> float:
        return x * lnr21 - la - _q(x, r21, r32, s)

    lo, hi = 1e-8, 1.0
    try:
        while f(hi) < 0 and hi < 1e3:
            hi *= 2.0
        if f(lo) * f(hi) > 0:
            return float("nan"), max_iter, "no root found"
        root = brentq(f, lo, hi, xtol=1e-15, rtol=4 * np.finfo(float).eps)
        return float(root), max_iter, "brentq (fixed point did not converge)"
    except (ValueError, OverflowError):
        return float("nan"), max_iter, "no root found"


def gci(
    phi: Sequence[float],
    h: Sequence[float] | None = None,
    *,
    r: float | None = None,
    safety_factor: float = 1.25,
    tol: float = 1e-13,
    max_iter: int = 1000,
) -> GCIResult:
    """Grid Convergence Index of three solutions (Celik et al. 2008).

    Give either the grid sizes ``h`` (any order: they are sorted, finest first) or a constant
    refinement ratio ``r`` with ``phi`` ordered finest first (``phi[0]`` on the finest grid,
    the paper's ``phi_1``).
    """
    phi = [float(x) for x in phi]
    if len(phi) != 3:
        raise ValueError(f"GCI needs exactly three solutions, got {len(phi)}")
    hs: tuple[float, float, float] | None = None
    if h is not None:
        if r is not None:
            raise ValueError("give either h or r, not both")
        hh = [float(x) for x in h]
        if len(hh) != 3 or min(hh) <= 0:
            raise ValueError("h must be three positive grid sizes")
        order = sorted(range(3), key=lambda i: hh[i])
        phi = [phi[i] for i in order]
        hh = [hh[i] for i in order]
        hs = (hh[0], hh[1], hh[2])
        r21, r32 = hh[1] / hh[0], hh[2] / hh[1]
    elif r is not None:
        r21 = r32 = float(r)
    else:
        raise ValueError("give the grid sizes h or a constant refinement ratio r")
    if not (r21 > 1 and r32 > 1):
        raise ValueError(f"refinement ratios must be > 1 (distinct grids), got {r21}, {r32}")
    f1, f2, f3 = phi
    eps21, eps32 = f2 - f1, f3 - f2
    nan = float("nan")
    notes: list[str] = []
    if eps21 == 0.0 or eps32 == 0.0:
        return GCIResult((f1, f2, f3), r21, r32, nan, nan, nan, nan, nan, nan, nan, nan, nan,
                         nan, nan, "degenerate", 0, "none", safety_factor, hs,
                         ("two solutions are equal: no observed order",))
    ratio = eps32 / eps21
    s = 1.0 if ratio > 0 else -1.0
    p, its, solver = _solve_order(ratio, r21, r32, s, tol, max_iter)
    # Converging data satisfy |eps32/eps21| > lim_{p->0+} of the predicted ratio, which is
    # ln r32 / ln r21 for monotone and 1 for oscillatory differences; with r21 == r32 this is
    # the usual test 0 < |eps21/eps32| < 1.
    threshold = math.log(r32) / math.log(r21) if s > 0 else 1.0
    converging = abs(ratio) > threshold
    if s > 0:
        convergence = "monotonic" if converging else "divergent"
    else:
        convergence = "oscillatory" if converging else "oscillatory-divergent"
    if not converging:
        notes.append("solutions do not converge: p, extrapolation and GCI are not meaningful")
    elif s < 0:
        notes.append("oscillatory convergence: extrapolation and GCI are rough estimates")
    r21p, r32p = r21**p, r32**p
    phi_ext21 = (r21p * f1 - f2) / (r21p - 1.0)
    phi_ext32 = (r32p * f2 - f3) / (r32p - 1.0)

    def rel(a: float, b: float) -> float:
        return abs((a - b) / a) if a != 0 else nan

    e_a21, e_a32 = rel(f1, f2), rel(f2, f3)
    e_ext21, e_ext32 = rel(phi_ext21, f1), rel(phi_ext32, f2)
    gci_fine = safety_factor * e_a21 / (r21p - 1.0)
    gci_coarse = safety_factor * e_a32 / (r32p - 1.0)
    gci_fine_abs = safety_factor * abs(eps21) / (r21p - 1.0)
    asym = gci_coarse / (r21p * gci_fine) if gci_fine else nan
    return GCIResult((f1, f2, f3), r21, r32, p, phi_ext21, phi_ext32, e_a21, e_a32, e_ext21,
                     e_ext32, gci_fine, gci_coarse, gci_fine_abs, asym, convergence, its,
                     solver, safety_factor, hs, tuple(notes))


# ---------------------------------------------------------------------------------------
# convergence table


class ConvergenceTable:
    """Levels, grid sizes, errors per quantity and observed rates (after deal.II's).

        t = ConvergenceTable(h_name="h")
        for n in (16, 32, 64):
            t.add_level(1 / n, u=err_u, p=err_p, n=n)   # n: an info column, not an error
        ctx.table("T-TGV-1", "Taylor-Green errors", t.columns(), t.rows())
        t.fitted("u").slope                           # fit over the finest three levels

    Errors are the keyword arguments listed in ``quantities`` (default: every keyword that
    is not an info column). Rates are pairwise with the actual ratio between consecutive
    levels, so non-uniform refinement is fine; the first level has no rate ("-").
    """

    def __init__(self, h_name: str = "h", info: Sequence[str] = ("n",),
                 quantities: Sequence[str] | None = None) -> None:
        self.h_name = h_name
        self.info_names = list(info)
        self._quantities = list(quantities) if quantities is not None else None
        self.h: list[float] = []
        self.errors: dict[str, list[float]] = {}
        self.info: dict[str, list[Any]] = {k: [] for k in self.info_names}

    @property
    def quantities(self) -> list[str]:
        return list(self.errors)

    def add_level(self, h: float, /, **values: Any) -> None:
        """Add one level: its grid size and an error per quantity (plus info columns)."""
        errs = {k: v for k, v in values.items() if k not in self.info_names}
        if self._quantities is not None:
            unknown = set(errs) - set(self._quantities)
            if unknown:
                raise ValueError(f"unknown quantities {sorted(unknown)}")
        if self.h and set(errs) != set(self.errors):
            raise ValueError(f"level quantities {sorted(errs)} differ from {sorted(self.errors)}")
        self.h.append(float(h))
        for k, v in errs.items():
            self.errors.setdefault(k, []).append(float(v))
        for k in self.info_names:
            self.info[k].append(values.get(k, ""))

    def rates(self, quantity: str) -> list[float]:
        """Pairwise observed order, aligned with levels (NaN for the first level)."""
        p = pairwise_orders(self.h, self.errors[quantity])
        return [float("nan"), *map(float, p)]

    def fitted(self, quantity: str, levels: int | None = 3) -> OrderFit:
        return fitted_order(self.h, self.errors[quantity], levels)

    def columns(self, rate_label: str = "rate") -> list[str]:
        info = [k for k in self.info_names if any(v != "" for v in self.info[k])]
        cols = ["level", self.h_name, *info]
        for q in self.errors:
            cols += [f"error {q}", f"{rate_label} {q}"]
        return cols

    def rows(self, rate_format: str = "{:.2f}") -> list[list[Any]]:
        """Rows for ``ctx.table``: errors as floats, rates as formatted strings."""
        info = [k for k in self.info_names if any(v != "" for v in self.info[k])]
        rates = {q: self.rates(q) for q in self.errors}
        out = []
        for i, hv in enumerate(self.h):
            row: list[Any] = [i, hv, *(self.info[k][i] for k in info)]
            for q in self.errors:
                r = rates[q][i]
                row += [self.errors[q][i], "-" if math.isnan(r) else rate_format.format(r)]
            out.append(row)
        return out

    def fit_rows(self, levels: int | None = 3) -> tuple[list[str], list[list[Any]]]:
        """A small table of fitted orders: quantity, order, R^2, stderr, levels used."""
        rows = []
        for q in self.errors:
            f = self.fitted(q, levels)
            rows.append([q, f.slope, f.r_squared, f.stderr, f.levels])
        return ["quantity", "fitted order", "R^2", "slope stderr", "levels"], rows

    def to_ctx(self, ctx: Any, table_id: str, title: str, **kw: Any) -> str:
        """Write the table through a :class:`~verification.case.CaseContext`."""
        return ctx.table(table_id, title, self.columns(), self.rows(), **kw)

    def figure(self, **kw: Any) -> Any:
        return convergence_figure(self.h, self.errors, **kw)


# ---------------------------------------------------------------------------------------
# figure


def convergence_figure(
    h: Sequence[float],
    errors_by_label: Mapping[str, Sequence[float]],
    *,
    title: str | None = None,
    xlabel: str = "grid size h",
    ylabel: str = "error",
    fit_levels: int | None = 3,
    ref_slope: float | None = 2.0,
    h_by_label: Mapping[str, Sequence[float]] | None = None,
) -> Any:
    """Log-log plot of error against grid size, one series per label.

    Each legend entry carries the slope fitted over the finest ``fit_levels`` levels; a
    dashed reference line of slope ``ref_slope`` sits just below the finest point of the
    first series. ``h_by_label`` gives a series its own grid sizes. Uses the Agg canvas
    directly (no pyplot state, no display needed); returns the ``Figure``.
    """
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(5.0, 4.0))
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 1, 1)
    markers = "osD^vx+*"
    anchor = None
    for k, (label, e) in enumerate(errors_by_label.items()):
        hh = np.asarray(h_by_label[label] if h_by_label and label in h_by_label else h, float)
        ee = np.asarray(e, float)
        fit = fitted_order(hh, ee, fit_levels)
        lab = f"{label} (slope {fit.slope:.2f})" if math.isfinite(fit.slope) else label
        ok = ee > 0
        ax.loglog(hh[ok], ee[ok], marker=markers[k % len(markers)], label=lab)
        if anchor is None and ok.any():
            i = int(np.argmin(np.where(ok, hh, np.inf)))
            anchor = (hh[i], ee[i], hh[ok].max())
    if ref_slope is not None and anchor is not None:
        h0, e0, h1 = anchor
        xs = np.array([h0, h1])
        # Below the data by a factor 2 so it reads as a guide, not as a series.
        ax.loglog(xs, 0.5 * e0 * (xs / h0) ** ref_slope, "k--", lw=1,
                  label=f"slope {ref_slope:g}")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    if title:
        ax.set_title(title)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(fontsize=8)
    fig.tight_layout()
    return fig
