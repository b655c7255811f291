"""Scene files: TOML, data only, validated against a declarative key table.

A scene declares what the solver must model and nothing else: ``[domain] [grid] [fluid]
[body] [contact] [run] [output]`` (``scenes/README.md`` is the user reference; its key
tables are generated from :data:`TABLES` by :func:`reference_markdown`, and a test checks
that they match, so the docs cannot drift from the code).

Entry points: :func:`load_scene` (a ``.toml`` path) and :func:`parse_scene` (a mapping) return
a frozen :class:`Scene`, or raise ONE :class:`SceneError` listing every problem of the file,
each naming the key with its table, the offending value and what is allowed. Nothing is
written, nothing is allocated (the grid size is computed in closed form before the solver
builds anything, see :func:`grid_shape`).

The package, each module importing only those above it (split like CaNS's
param / sanity / initgrid):

- ``schema``: the key schema (:data:`TABLES`, :class:`Key`, the dataclasses the solver
  reads, :class:`SceneError`) and the message helpers every validator of scene keys uses;
- ``text``: the TOML writer and the generated key reference;
- ``gridding``: the grid a scene declares, its size in closed form (:func:`grid_shape`,
  with ``core.grid``'s band rule) and its construction (:func:`build_grid`);
- ``model``: the validated :class:`Scene` and its derived quantities;
- ``sanity``: the checks across keys and tables;
- ``parse``: value checking per key, then the checks, :func:`parse_scene`,
  :func:`load_scene` (``Scene.with_overrides`` imports it when called).

This module re-exports the public API. SI units everywhere. ``python -m core.scene
FILE...`` checks files; ``python -m core.scene --reference`` prints the generated key
reference.
"""

from core.scene.gridding import (
                                 build_grid,
                                 coarsen_hint,
                                 film_spacing,
                                 format_bytes,
                                 grid_shape,
                                 wall_spacing,
)
from core.scene.model import Scene, resolved_viscosity
from core.scene.parse import load_scene, parse_scene
from core.scene.schema import (
                                 BYTES_PER_CELL,
                                 DOF_NAMES,
                                 GAP_CELLS_ADVISED,
                                 MIN_GAP_CELLS,
                                 NAME_PATTERN,
                                 REQUIRED,
                                 SIDE_KINDS,
                                 SIDES,
                                 TABLES,
                                 TOP_KEYS,
                                 Body,
                                 Contact,
                                 Domain,
                                 Fluid,
                                 GridSpec,
                                 Key,
                                 Lubrication,
                                 Output,
                                 Run,
                                 SceneError,
                                 Table,
)
from core.scene.text import README_BEGIN, README_END, dump_toml, reference_markdown

__all__ = [
    "BYTES_PER_CELL", "DOF_NAMES", "GAP_CELLS_ADVISED", "MIN_GAP_CELLS", "NAME_PATTERN",
    "REQUIRED", "SIDE_KINDS", "SIDES", "TABLES", "TOP_KEYS", "Body", "Contact", "Domain",
    "Fluid", "GridSpec", "Key", "Lubrication", "Output", "Run", "SceneError", "Table",
    "README_BEGIN", "README_END", "dump_toml", "reference_markdown", "build_grid",
    "coarsen_hint", "format_bytes", "grid_shape", "wall_spacing", "film_spacing", "Scene",
    "resolved_viscosity",
    "load_scene", "parse_scene",
]
