"""Temporary: the scene module still imports ``core.drag``; the formulas live in
:mod:`theory.drag`. Removed once the scene module imports ``theory.drag`` (issue 15)."""

from theory.drag import terminal_velocity_estimate, viscosity_for_stokes  # noqa: F401
