"""pytest plugin (``-p benchmarks.inject``): inject an artificial delay into benchmarks.

``BENCH_INJECT_DELAY="<pattern>:<seconds>[,<pattern>:<seconds>...]"`` makes every call of
the function timed by the ``benchmark`` fixture of the matching tests take ``seconds``
longer: a busy wait of that much CPU time inside the timed region, so that the CPU-time
and the wall-time clocks both see the slowdown exactly as they would see a slower
implementation. ``<pattern>`` is the test's exact name
(``test_bench_kernel[divergence-numba-small]``) or node id
(``benchmarks/test_bench_kernels.py::test_bench_kernel[divergence-numba-small]``), or an
``fnmatch`` pattern matched against either (there ``[...]`` is a character class:
``*divergence-numba-small*`` selects that one test); the seconds are the part after the
last colon.

It exists to test the regression check end to end (``tests/test_bench_tracking.py``); without
the variable the plugin does nothing. ``python -m benchmarks`` always loads it and sets the
variable from ``--inject-delay``. The delay is recorded in ``extra_info["injected_delay_s"]``.
"""

from __future__ import annotations

import fnmatch
import os
import time

import pytest

ENV = "BENCH_INJECT_DELAY"


def parse(spec: str | None) -> list[tuple[str, float]]:
    """``"a*:0.01,b:2e-3"`` -> ``[("a*", 0.01), ("b", 0.002)]``."""
    out = []
    for part in (spec or "").split(","):
        part = part.strip()
        if not part:
            continue
        pat, sep, sec = part.rpartition(":")
        if not sep or not pat:
            raise ValueError(f"{ENV}: {part!r} is not <pattern>:<seconds>")
        s = float(sec)
        if not (s >= 0 and s < 3600):
            raise ValueError(f"{ENV}: delay {s!r} s out of range [0, 3600)")
        out.append((pat, s))
    return out


def delay_for(name: str, nodeid: str, spec: str | None) -> float:
    return sum(s for pat, s in parse(spec)
               if pat in (name, nodeid) or fnmatch.fnmatchcase(name, pat)
               or fnmatch.fnmatchcase(nodeid, pat))


def busy_wait(seconds: float) -> None:
    """Burn ``seconds`` of CPU time (so both the CPU-time and the wall-time clocks see it)."""
    end = time.process_time() + seconds
    while time.process_time() < end:
        pass


def _delayed(fn, seconds: float):
    def wrapper(*args, **kwargs):
        busy_wait(seconds)
        return fn(*args, **kwargs)

    wrapper.__name__ = getattr(fn, "__name__", "delayed")
    return wrapper


@pytest.fixture(autouse=True)
def _bench_inject_delay(request):
    spec = os.environ.get(ENV)
    if not spec or "benchmark" not in request.fixturenames:
        yield
        return
    seconds = delay_for(request.node.name, request.node.nodeid, spec)
    if seconds <= 0:
        yield
        return
    bench = request.getfixturevalue("benchmark")
    base = type(bench)

    class Delayed(base):
        def __call__(self, function_to_benchmark, *args, **kwargs):
            return base.__call__(self, _delayed(function_to_benchmark, seconds), *args,
                                 **kwargs)

        def pedantic(self, target, *args, **kwargs):
            return base.pedantic(self, _delayed(target, seconds), *args, **kwargs)

    bench.__class__ = Delayed
    bench.extra_info["injected_delay_s"] = seconds
    yield
