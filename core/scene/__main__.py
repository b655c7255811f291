"""``python -m core.scene FILE...``: validate scene files (grid size, viscosity, hash,
warnings; exit 1 if one is invalid); ``python -m core.scene --reference``: print the
generated key reference of ``scenes/README.md``."""

from __future__ import annotations

import sys

from core.scene import SceneError, grid_shape, load_scene, reference_markdown


def main(argv: list[str] | None = None) -> int:
    """``python -m core.scene FILE...``: validate files; ``--reference``: print the keys."""
    args = sys.argv[1:] if argv is None else argv
    if args == ["--reference"]:
        print(reference_markdown(), end="")
        return 0
    usage = "usage: python -m core.scene FILE.toml... | --reference"
    if args in (["-h"], ["--help"]):
        print(usage)
        return 0
    if not args or any(a.startswith("-") for a in args):  # an option is not a file name
        print(usage, file=sys.stderr)
        return 2
    status = 0
    for path in args:
        try:
            s = load_scene(path)
        except SceneError as e:
            print(e, file=sys.stderr)
            status = 1
            continue
        print(f"{path}: ok, {s.name}, {grid_shape(s)[0]} x {grid_shape(s)[1]} cells, "
              f"mu = {s.fluid_viscosity:.6g} Pa s, hash {s.hash()[:12]}")
        for w in s.warnings:
            print(f"{path}: warning: {w}")
    return status


if __name__ == "__main__":
    raise SystemExit(main())
