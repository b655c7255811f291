"""Argument checks shared by the closed forms (``theory``) and the contact's Hertz rule
(``core.contact``): every formula takes numbers or numpy arrays, refuses a value outside
its range with a ``ValueError`` that names the argument and the allowed interval, and
returns a numpy float for 0-d input, an array otherwise.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

__all__ = ["checked_array", "scalar_or_array", "check_choice"]


def checked_array(name: str, x, *, low: float | None = None, low_open: bool = True,
                  high: float | None = None, high_open: bool = False) -> np.ndarray:
    """``x`` as a float array, or ``ValueError`` naming ``name`` and the allowed range."""
    try:
        a = np.asarray(x, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ValueError(f"{name} must be a real number or array of real numbers") from exc
    lo = "-inf" if low is None else f"{low:g}"
    hi = "inf" if high is None else f"{high:g}"
    left = "(" if low is None or low_open else "["
    right = ")" if high is None or high_open else "]"
    interval = f"{left}{lo}, {hi}{right}"
    bad = ~np.isfinite(a)
    if low is not None:
        bad |= (a <= low) if low_open else (a < low)
    if high is not None:
        bad |= (a >= high) if high_open else (a > high)
    if bad.any():
        first = a[bad].flat[0] if a.ndim else float(a)
        raise ValueError(f"{name} must be finite and in {interval}; got {first!r}")
    return a


def scalar_or_array(a: np.ndarray):
    """A 0-d result as a numpy float, anything else unchanged."""
    return a[()] if a.ndim == 0 else a


def check_choice(name: str, value: str, allowed: Sequence[str]) -> None:
    """``ValueError`` unless ``value`` is one of ``allowed``."""
    if value not in allowed:
        raise ValueError(f"{name} must be one of {', '.join(map(repr, allowed))}; got {value!r}")
