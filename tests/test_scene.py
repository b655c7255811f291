"""Scene format (core/scene/) and the Stokes-number targeting (theory/drag.py).

Presets load and mean what they say; the canonical dict round-trips (dict and TOML) with the
same hash; the hash follows values, not key order; bad scenes of every kind raise exactly one
SceneError naming the offending key(s) (never another exception); the drag estimate
reproduces Faxen's lambda(k) at Re -> 0 and White's correlation at Re >> 1 (the presets; the
estimate's own tests are in tests/test_theory_drag.py); the St targeting round-trips to 1e-8.
"""

from __future__ import annotations

import copy
import functools
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest
from hypothesis import assume, given, settings
from hypothesis import strategies as st
from strategies import FAST

from core.scene import (
    GAP_CELLS_ADVISED,
    MIN_GAP_CELLS,
    README_BEGIN,
    README_END,
    TABLES,
    Scene,
    SceneError,
    build_grid,
    dump_toml,
    grid_shape,
    load_scene,
    parse_scene,
    reference_markdown,
)
from theory import dimensionless, drag

ROOT = Path(__file__).resolve().parents[1]
SCENES = ROOT / "scenes"
# the scenes the key tests vary: three presets and FREE_BOX
PRESET_BASES = ("seed-rebound-quick", "settling-channel", "stokes-cylinder-wall",
                "oscillating-cylinder")
BASE_NAMES = tuple(sorted((*PRESET_BASES, "free-box")))
# a permissive scene (no symmetry line, all dofs, walls everywhere) so that every value can move
FREE_BOX = {
    "name": "free-box",
    "domain": {"x_min": 0.0, "x_max": 0.04, "y_min": 0.0, "y_max": 0.04},
    "grid": {"kind": "uniform", "nx": 40, "ny": 40},
    "fluid": {"density": 1000.0, "viscosity": 0.01},
    "body": {"radius": 0.002, "density": 2000.0, "x": 0.02, "y": 0.02,
             "dofs": ["x", "y", "rotation"], "velocity": [0.01, 0.0]},
    "run": {"t_end": 1.0, "dt": 1e-3, "dt_max": 1e-2, "wall_time_limit": 60.0},
    "output": {"snapshot_times": [0.5]},
}


def _load(name: str) -> Scene:
    return load_scene(SCENES / f"{name}.toml")


def _presets() -> list[Path]:
    return sorted(SCENES.glob("*.toml"))


@functools.cache
def _bases() -> dict[str, dict]:
    """The canonical dicts of the base scenes, read on first use (tests reach them through
    the ``bases`` fixture; the parametrization and one strategy call this)."""
    out = {n: _load(n).to_dict() for n in PRESET_BASES}
    out["free-box"] = parse_scene(FREE_BOX).to_dict()
    # the film correction's keys (absent from every preset): the quick scene with them
    out["lubricated"] = _load("seed-rebound-quick").with_overrides(**{
        "grid.wall_band": False, "lubrication": {"activation_cells": 4.0,  # nudged:
                                                 "unforced_wall_rows": 0,  # to 1
                                                 "film_inertia": False},  # to true
        "run.pressure_coupling": "converged"}).to_dict()  # and the coupling's tolerance
    return out


@pytest.fixture(scope="module")
def bases() -> dict[str, dict]:
    """The base scenes by name (shared: a test that changes one copies it first)."""
    return _bases()


def pytest_generate_tests(metafunc):
    """The presets and the valid nudges of the bases parametrize their tests when the module
    is collected (both need the scene files, which are not read at import)."""
    if "preset" in metafunc.fixturenames:
        metafunc.parametrize("preset", _presets(), ids=lambda p: p.stem)
    if "changed" in metafunc.fixturenames:
        nudges = _valid_nudges()
        metafunc.parametrize("name,path,changed", nudges,
                             ids=[f"{n}-{'.'.join(p)}" for n, p, _ in nudges])


def _raises(d) -> SceneError:
    """parse_scene(d) must raise SceneError (any other exception fails the test)."""
    with pytest.raises(SceneError) as info:
        parse_scene(d, source="bad.toml")
    return info.value


# --- presets ----------------------------------------------------------------------------------

def test_all_four_presets_exist():
    assert {p.stem for p in _presets()} >= {"seed-rebound", "seed-rebound-quick",
                                            "stokes-cylinder-wall", "settling-channel"}


def test_preset_loads_and_its_grid_size_is_exact(preset):
    s = load_scene(preset)
    assert s.name == preset.stem and s.source == str(preset)
    g = build_grid(s)  # the closed-form count used by max_cells is the built grid's
    assert g.shape == grid_shape(s) and g.n_cells <= s.grid.max_cells
    assert g.x.faces[0] == s.domain.x_min and g.x.faces[-1] == s.domain.x_max
    assert g.y.faces[0] == s.domain.y_min and g.y.faces[-1] == s.domain.y_max


def test_seed_preset_is_the_seed_scene():
    s = _load("seed-rebound")
    R = s.body.radius
    assert R == 1e-3
    d = s.domain
    assert (d.x_min, d.x_max, d.y_min, d.y_max) == (0.0, 20 * R, 0.0, 100 * R)
    assert (d.left, d.right, d.bottom, d.top) == ("symmetry", "wall", "wall", "wall")
    assert s.body.y == pytest.approx(90 * R) and s.body.x == 0.0
    assert s.body.dofs == ("y",) and s.body.velocity == (0.0, 0.0)
    assert s.body_symmetry_sides == ("left",)
    assert s.body.density / s.fluid.density == 8.0
    assert s.contact.eta == 0.01 and s.contact.alpha == 1.0 and s.contact.youngs_modulus == 3e9
    assert s.run.stop == "rebound" and s.warnings == ()
    # density ratio 8: rho* = 9 rho_f, so St = Re exactly (C_M = 1), and St hits the target
    mu, v = s.fluid_viscosity, s.estimated_terminal_velocity
    st_ = dimensionless.stokes_number(s.body.density, s.fluid.density, 2 * R, v, mu)
    assert st_ == pytest.approx(40.0, rel=1e-8)
    assert dimensionless.reynolds_number(s.fluid.density, 2 * R, v, mu) == pytest.approx(
        st_, rel=1e-12)
    assert s.confinement_half_width == 20 * R
    # the seed's resolution: 20 cells across eta R at the wall, 30 per diameter on the path
    g = build_grid(s)
    dy = g.y.widths
    assert dy[0] == pytest.approx(0.01 * R / 20, rel=1e-9)
    assert int((g.y.faces[1:] <= 0.01 * R * (1 + 1e-9)).sum()) == 20
    k = int(g.y.faces.searchsorted(45 * R))
    assert dy[k] == pytest.approx(2 * R / 30, rel=1e-9)
    assert g.y.max_ratio <= 1.1 + 1e-9 and g.x.max_ratio <= 1.1 + 1e-9


def test_quick_preset_is_coarse_and_warns():
    s, full = _load("seed-rebound-quick"), _load("seed-rebound")
    assert s.grid.cells_per_diameter == 15 and s.grid.gap_cells == 10
    assert s.body.y == pytest.approx(30 * s.body.radius)
    assert s.domain.y_max == pytest.approx(40 * s.body.radius)
    assert any("gap_cells = 10" in w for w in s.warnings)
    assert s.n_cells < full.n_cells / 5
    assert s.fluid == full.fluid and s.contact == full.contact


def test_settling_channel_preset_is_low_re_and_faxen_limited():
    s = _load("settling-channel")
    assert s.contact is None and s.run.stop == "t_end" and s.body.dofs == ("y",)
    assert (s.domain.left, s.domain.right) == ("symmetry", "wall")
    R, v, mu = s.body.radius, s.estimated_terminal_velocity, s.fluid_viscosity
    assert dimensionless.reynolds_number(s.fluid.density, 2 * R, v, mu) <= 0.1
    lam = drag.faxen_lambda(R / s.confinement_half_width)
    weight = (s.body.density - s.fluid.density) * s.fluid.gravity * math.pi * R**2
    assert v == pytest.approx(weight / (mu * lam), rel=1e-12)


def test_stokes_preset():
    s = _load("stokes-cylinder-wall")
    assert s.fluid.model == "stokes" and s.body.motion == "prescribed"
    assert s.body.frozen_position is True and s.run.stop == "steady"
    assert s.body.velocity[1] < 0 and s.body_symmetry_sides == ("left",)
    gap = s.body.y - s.body.radius
    assert gap / s.grid.y_bands[0][2] >= 20 - 1e-9  # the gap is resolved by >= 20 cells


def test_readme_key_reference_is_generated_from_the_table():
    text = (SCENES / "README.md").read_text()
    start, end = text.index(README_BEGIN) + len(README_BEGIN), text.index(README_END)
    assert text[start:end].strip() == reference_markdown().strip()


def test_python_m_core_scene_prints_the_reference_and_checks_files(bases, tmp_path):
    """``python -m core.scene --reference`` regenerates the README's key tables;
    ``python -m core.scene FILE...`` reports each file (exit 1 if one is invalid)."""
    def run(*args):
        return subprocess.run([sys.executable, "-m", "core.scene", *args], cwd=ROOT,
                              capture_output=True, text=True, timeout=120)

    ref = run("--reference")
    assert ref.returncode == 0 and ref.stdout == reference_markdown()
    text = (SCENES / "README.md").read_text()
    start, end = text.index(README_BEGIN) + len(README_BEGIN), text.index(README_END)
    assert ref.stdout.strip() == text[start:end].strip()
    bad = tmp_path / "bad.toml"
    bad.write_text(dump_toml({**bases["free-box"], "grid": {"kind": "uniform", "nx": 1}}))
    chk = run(str(SCENES / "seed-rebound-quick.toml"), str(bad))
    assert chk.returncode == 1
    assert "seed-rebound-quick.toml: ok, seed-rebound-quick, 63 x 328 cells" in chk.stdout
    assert f"{bad}: [grid] nx = 1: out of range" in chk.stderr
    assert f"{bad}: [grid] ny: required key missing" in chk.stderr
    assert "Traceback" not in chk.stderr
    usage = run()
    assert usage.returncode == 2 and "usage: python -m core.scene" in usage.stderr


# --- canonical form, round trips, hash --------------------------------------------------------

def test_round_trip_dict_and_toml(preset, tmp_path):
    s = load_scene(preset)
    again = parse_scene(s.to_dict())
    assert again == s and again.hash() == s.hash() and again.to_dict() == s.to_dict()
    f = tmp_path / "scene.toml"
    f.write_text(s.to_toml())
    assert load_scene(f) == s and load_scene(f).hash() == s.hash()


def _leaves(d, prefix=()):
    for k, v in d.items():
        if isinstance(v, dict):
            yield from _leaves(v, (*prefix, k))
        else:
            yield (*prefix, k), v


def _set(d, path, value):
    d = copy.deepcopy(d)
    node = d
    for k in path[:-1]:
        node = node[k]
    node[path[-1]] = value
    return d


def _nudged(v, path=()):
    spec = TABLES[path[0]].key(path[1]) if len(path) == 2 else None
    if spec is not None and spec.choices and isinstance(v, str):
        return next(c for c in spec.choices if c != v) if len(spec.choices) > 1 else None
    if spec is not None and spec.type == "strs":
        return ["y", "x"] if v != ["x", "y"] else ["y"]
    if isinstance(v, bool):
        return not v
    if isinstance(v, float):
        up = v * (1 + 1e-6) if v != 0 else 1e-7
        return up if spec is None or spec.hi is None or up <= spec.hi else v * (1 - 1e-6)
    if isinstance(v, int):
        return v + 1
    if isinstance(v, str):
        return v + "x"
    if isinstance(v, list) and v and isinstance(v[0], list):  # bands: change the first h
        return [[*v[0][:2], _nudged(v[0][2])], *v[1:]]
    if isinstance(v, list):
        return [_nudged(v[0]), *v[1:]] if v else [1.0]
    return None


def _get(d, path):
    for k in path:
        d = d[k]
    return d


@functools.cache
def _valid_nudges() -> tuple[tuple[str, tuple[str, ...], dict], ...]:
    """(base, path, nudged dict) for every leaf whose nudged value is still a valid scene."""
    out = []
    for name, d in _bases().items():
        for path, v in _leaves(d):
            new = _nudged(v, path)
            if new is None:
                continue
            try:
                parse_scene(_set(d, path, new))
            except SceneError:
                continue
            out.append((name, path, _set(d, path, new)))
    return tuple(out)


def test_hash_changes_with_every_value(bases, name, path, changed):
    base = parse_scene(bases[name])
    s = parse_scene(changed)
    assert s.hash() != base.hash() and s != base


def test_every_changeable_key_is_covered_by_the_hash_test():
    covered = {path for _, path, _ in _valid_nudges()}
    every = {(t.name, k.name) for t in TABLES.values() for k in t.keys}
    single_choice = {("body", "shape"), ("contact", "model"), ("contact", "wall"),
                     ("lubrication", "model")}
    # measured values only (a nudged value has no r(s) table): hashed in the test below
    measured_only = {("lubrication", "neck_cells_per_radius")}
    assert every - covered - single_choice - measured_only == {("grid", "kind")}  # kind: see
    assert {("name",), ("description",)} <= covered  # with_overrides


def test_the_neck_band_is_hashed_and_checked(bases):
    """``[lubrication] neck_cells_per_radius`` takes only the values r(s) is measured for
    (core/film.py): 0 and 50 are different scenes; a value, grid or eta without a table is
    refused with the key, the limit and the fix."""
    d = copy.deepcopy(bases["lubricated"])
    d["lubrication"]["unforced_wall_rows"] = 1
    plain = parse_scene(d)
    neck = parse_scene(_set(d, ("lubrication", "neck_cells_per_radius"), 50.0))
    assert neck.hash() != plain.hash() and neck != plain
    assert neck.lubrication.neck_cells_per_radius == 50.0
    bad = {
        ("lubrication", "neck_cells_per_radius", 40.0): "measured for neck_cells_per_radius in",
        ("lubrication", "unforced_wall_rows", 0): "measured with 1 unforced wall row",
        ("grid", "cells_per_diameter", 40.0): "measured on 10 to 30 cells per diameter",
        ("grid", "wall_band", True): "set neck_cells_per_radius = 0 or [grid] wall_band",
        ("contact", "eta", 0.02): "needs eta <= 0.01125",
    }
    for (table, key, value), says in bad.items():
        with pytest.raises(SceneError) as err:
            parse_scene(_set(_set(d, ("lubrication", "neck_cells_per_radius"), 50.0),
                             (table, key), value))
        assert "[lubrication] neck_cells_per_radius = " in str(err.value), (key, err.value)
        assert says in str(err.value), (key, err.value)


def test_hash_ignores_source_and_warnings_and_int_vs_float():
    s = _load("seed-rebound-quick")
    d = s.to_dict()
    d["domain"]["x_min"] = 0  # int where a float is expected: same value, same scene
    t = parse_scene(d)
    assert t.source is None and s.warnings and t == s and t.hash() == s.hash()
    assert isinstance(t.domain.x_min, float)


@FAST
@given(st.sampled_from(BASE_NAMES), st.randoms(use_true_random=False))
def test_hash_does_not_depend_on_key_order(bases, name, rnd):
    d = bases[name]

    def shuffled(x):
        if not isinstance(x, dict):
            return x
        items = list(x.items())
        rnd.shuffle(items)
        return {k: shuffled(v) for k, v in items}

    e = shuffled(d)
    assert parse_scene(e) == parse_scene(d) and parse_scene(e).hash() == parse_scene(d).hash()


@st.composite
def valid_scenes(draw):
    """Random valid scenes (uniform grids, optional contact, both viscosity modes)."""
    R = draw(st.floats(1e-4, 1e-2))
    sym = draw(st.booleans())
    width = R * draw(st.floats(8, 40))
    height = R * draw(st.floats(10, 100))
    x = 0.0 if sym else width / 2
    y = R * draw(st.floats(1.5, height / R - 1.5))
    rho_f = draw(st.floats(500, 2000))
    d = {
        "name": draw(st.from_regex(r"[a-z][a-z0-9_-]{0,20}", fullmatch=True)),
        "description": draw(st.text(max_size=30)),
        "domain": {"x_min": 0.0, "x_max": width, "y_min": 0.0, "y_max": height,
                   "left": "symmetry" if sym else "wall"},
        "grid": {"kind": "uniform", "nx": draw(st.integers(2, 200)),
                 "ny": draw(st.integers(2, 500))},
        "fluid": {"density": rho_f},
        "body": {"radius": R, "density": rho_f * draw(st.floats(1.2, 10)), "x": x, "y": y,
                 "dofs": ["y"] if sym else draw(st.sampled_from([["x", "y"], ["rotation", "y"],
                                                                 ["y", "x", "rotation"]]))},
        "run": {"t_end": draw(st.floats(0.01, 10)), "cfl": draw(st.floats(0.05, 1.5))},
        "output": {"snapshot_times": draw(st.lists(st.floats(0, 10), max_size=4))},
    }
    if draw(st.booleans()):
        d["fluid"]["viscosity"] = draw(st.floats(1e-4, 1.0))
    else:
        d["fluid"]["target_stokes"] = draw(st.floats(0.5, 500))
    if draw(st.booleans()):
        eta = draw(st.floats(0.01, 0.5))
        d["contact"] = {"eta": eta, "youngs_modulus": 1e9}
        d["grid"]["ny"] = max(d["grid"]["ny"], math.ceil(25 * height / (eta * R)))
        d["grid"]["max_cells"] = 10**9
        assume(d["grid"]["ny"] <= 20000)
    return d


@FAST
@given(valid_scenes())
def test_random_valid_scenes_round_trip(d):
    s = parse_scene(d)
    assert parse_scene(s.to_dict()) == s and parse_scene(s.to_dict()).hash() == s.hash()
    assert parse_scene(__import__("tomllib").loads(s.to_toml())) == s
    assert s.fluid_viscosity > 0


# --- bad scenes: one SceneError naming the key ------------------------------------------------

@functools.cache
def _key_sites() -> tuple[tuple[str, str, str], ...]:
    """(base, table, key) of every valued key in the bases."""
    return tuple((name, path[0], path[1]) for name, d in _bases().items()
                 for path, _v in _leaves(d) if len(path) == 2)


def _float_sites() -> list[tuple[str, str, str]]:
    return [s for s in _key_sites() if TABLES[s[1]].key(s[2]).type == "float"]


def _wrong_type(ktype: str):
    text, ints, bools = st.text(max_size=8), st.integers(-10**6, 10**6), st.booleans()
    floats = st.floats(allow_nan=False, allow_infinity=False)
    tables = st.dictionaries(st.text(max_size=3), ints, max_size=2)
    return {
        "float": st.one_of(text, bools, st.lists(floats, max_size=2), tables),
        "int": st.one_of(floats, text, bools, st.lists(ints, max_size=2)),
        "str": st.one_of(ints, floats, bools, st.lists(text, max_size=2), tables),
        "bool": st.one_of(ints, text, floats),
        "vec2": st.one_of(text, ints, st.lists(floats, min_size=3, max_size=4),
                          st.lists(text, min_size=2, max_size=2)),
        "floats": st.one_of(text, ints, st.lists(text, min_size=1, max_size=2)),
        "strs": st.one_of(text, ints, st.lists(ints, min_size=1, max_size=2)),
        "bands": st.one_of(text, ints, st.lists(floats, min_size=1, max_size=3)),
    }[ktype]


@FAST
@given(st.data())
def test_wrong_types_are_refused_naming_the_key(bases, data):
    name, table, key = data.draw(st.sampled_from(_key_sites()))
    spec = TABLES[table].key(key)
    value = data.draw(_wrong_type(spec.type))
    e = _raises(_set(bases[name], (table, key), value))
    assert f"[{table}] {key}" in str(e)


@FAST
@given(st.data())
def test_missing_required_keys_are_refused_naming_the_key(bases, data):
    name, table, key = data.draw(st.sampled_from(
        [s for s in _key_sites()
         if TABLES[s[1]].key(s[2]).required or TABLES[s[1]].key(s[2]).group]))
    d = copy.deepcopy(bases[name])
    del d[table][key]
    e = _raises(d)
    line = next(ln for ln in e.errors if ln.startswith(f"[{table}] "))
    if TABLES[table].key(key).group:  # "[fluid] viscosity / target_stokes: give exactly one"
        assert key in line.split(":")[0] and "exactly one" in line
    else:
        assert line.startswith(f"[{table}] {key}: required key missing")


@pytest.mark.parametrize("what", ["name", "domain", "grid", "fluid", "body", "run"])
def test_missing_required_tables_and_name(bases, what):
    d = copy.deepcopy(bases["settling-channel"])
    del d[what]
    e = _raises(d)
    assert (what if what == "name" else f"[{what}]") in str(e) and "missing" in str(e)


IDENT = st.from_regex(r"[a-z][a-z_]{2,14}", fullmatch=True)


@FAST
@given(st.sampled_from(BASE_NAMES), st.sampled_from([*TABLES, None]), IDENT)
def test_unknown_keys_are_refused_and_list_the_allowed_keys(bases, name, table, word):
    d = copy.deepcopy(bases[name])
    if table is None:
        assume(word not in d and word not in TABLES and word not in ("name", "description"))
        d[word] = 1.0
        e = _raises(d)
        assert f"[{word}]: unknown" in str(e) and "allowed top-level" in str(e)
        return
    tbl = TABLES[table]
    assume(word not in [k.name for k in tbl.keys])
    d.setdefault(table, {"eta": 0.1, "youngs_modulus": 1e9} if table == "contact" else {})
    d[table][word] = 1.0
    e = _raises(d)
    msg = str(e)
    assert f"[{table}] {word}: unknown key" in msg
    line = next(ln for ln in e.errors if ln.startswith(f"[{table}] {word}:"))
    assert "allowed: " + ", ".join(k.name for k in tbl.keys) in line


def _typos(word: str):
    out = {word[:i] + word[i + 1:] for i in range(len(word))}  # deletions
    out |= {word[:i] + word[i] + word[i:] for i in range(len(word))}  # doubled letters
    out |= {word[:i] + word[i + 1] + word[i] + word[i + 2:] for i in range(len(word) - 1)}
    return sorted(out - {word})


@FAST
@given(st.data())
def test_unknown_keys_with_a_close_match_suggest_it(bases, data):
    name, table, key = data.draw(st.sampled_from([s for s in _key_sites() if len(s[2]) >= 4]))
    allowed = [k.name for k in TABLES[table].keys]
    typo = data.draw(st.sampled_from([t for t in _typos(key) if t not in allowed]))
    d = copy.deepcopy(bases[name])
    d[table][typo] = d[table].pop(key)
    e = _raises(d)
    line = next(ln for ln in e.errors if ln.startswith(f"[{table}] {typo}:"))
    m = re.search(r"did you mean '([^']+)'\?", line)
    assert m and m.group(1) in allowed


@pytest.mark.parametrize("table,typo,meant", [
    ("fluid", "viscosty", "viscosity"), ("body", "radus", "radius"),
    ("grid", "cells_per_diametre", "cells_per_diameter"), ("run", "tend", "t_end"),
    ("contact", "youngs_modulous", "youngs_modulus"), (None, "bodi", "body"),
])
def test_typical_typos(bases, table, typo, meant):
    d = copy.deepcopy(bases["seed-rebound-quick"])
    (d if table is None else d[table])[typo] = 1.0
    assert f"did you mean '{meant}'?" in str(_raises(d))


def test_typos_in_values_suggest_the_allowed_value(bases):
    d = _set(bases["settling-channel"], ("body", "motion"), "prescibed")
    assert 'did you mean "prescribed"?' in str(_raises(d))


POSITIVE = [("fluid", "density"), ("fluid", "viscosity"), ("fluid", "target_stokes"),
            ("body", "radius"), ("body", "density"), ("contact", "eta"),
            ("contact", "youngs_modulus"), ("contact", "alpha"), ("run", "t_end"),
            ("run", "cfl"), ("run", "body_cfl"), ("run", "dt"), ("run", "dt_max"),
            ("run", "wall_time_limit"), ("contact", "dry_restitution")]


@FAST
@given(st.sampled_from(POSITIVE),
       st.one_of(st.floats(max_value=0.0, allow_nan=False, allow_infinity=False),
                 st.integers(-10**9, 0)))
def test_zero_or_negative_physical_values_are_refused(bases, site, value):
    table, key = site
    d = copy.deepcopy(bases["seed-rebound-quick"])
    d[table][key] = value
    e = _raises(d)
    assert f"[{table}] {key} = " in str(e) and "out of range" in str(e)


@FAST
@given(st.deferred(lambda: st.sampled_from(_float_sites())),  # the sites: on first draw
       st.sampled_from([math.nan, math.inf, -math.inf]),
       st.sampled_from(["scalar", "vector", "times", "band"]))
def test_nan_and_inf_are_refused_everywhere(bases, site, bad, where):
    name, table, key = site
    if where == "scalar":
        d, named = _set(bases[name], (table, key), bad), f"[{table}] {key}"
    elif where == "vector":
        d, named = _set(bases[name], ("body", "velocity"), [0.0, bad]), "[body] velocity"
    elif where == "times":
        d, named = _set(bases[name], ("output", "snapshot_times"), [0.1, bad]), \
            "[output] snapshot_times"
    else:
        d = _set(bases["stokes-cylinder-wall"], ("grid", "x_bands"), [[0.0, bad, 0.001]])
        named = "[grid] x_bands"
    e = _raises(d)
    assert named in str(e) and ("NaN" in str(e) or "finite" in str(e))


@FAST
@given(st.integers(2, 20000), st.integers(2, 20000))
def test_huge_grids_are_refused_with_count_and_memory(bases, nx, ny):
    assume(nx * ny > 4_000_000)
    d = _set(bases["settling-channel"], ("grid",), {"kind": "uniform", "nx": nx, "ny": ny})
    e = _raises(d)
    assert "[grid] max_cells" in str(e) and f"{nx * ny:_} cells" in str(e)
    assert "bytes per cell" in str(e) and re.search(r"about [\d.]+ [kMGT]B", str(e))


@FAST
@given(st.integers(4, 1000))
def test_banded_and_rebound_grids_are_counted_before_building(bases, max_cells):
    for name in ("seed-rebound-quick", "stokes-cylinder-wall"):
        n = parse_scene(bases[name]).n_cells
        d = _set(bases[name], ("grid", "max_cells"), max_cells)
        if n > max_cells:
            assert f"= {n:_} cells" in str(_raises(d))
        else:
            parse_scene(d)


def test_absurd_band_spacing_is_refused_without_building(bases):
    d = _set(bases["stokes-cylinder-wall"], ("grid", "y_bands"), [[0.0, 0.1, 1e-12]])
    e = _raises(d)  # 1e11 cells: a closed-form count, nothing allocated
    assert "[grid] max_cells" in str(e)


@FAST
@given(st.sampled_from(BASE_NAMES), st.sampled_from(["x", "y"]),
       st.floats(-3, 3), st.booleans())
def test_bodies_outside_the_domain_or_overlapping_a_side_are_refused(bases, name, ax, f, outside):
    d = copy.deepcopy(bases[name])
    dom, R = d["domain"], d["body"]["radius"]
    lo, hi = dom[f"{ax}_min"], dom[f"{ax}_max"]
    if outside:  # beyond an edge
        value = hi + R * (1e-3 + abs(f)) if f >= 0 else lo - R * (1e-3 + abs(f))
    else:  # closer than R to the wall (bottom, top, right) or across the symmetry line
        frac = min(abs(f) / 3, 0.999) * 0.999 + 1e-3
        value = hi - frac * R if (ax == "x" or f >= 0) else lo + frac * R
    d["body"][ax] = value
    e = _raises(d)
    msg = str(e)
    assert f"[body] {ax}" in msg or "[body] x, y" in msg
    assert ("outside the domain" in msg or "overlaps the wall" in msg or "crosses" in msg)


@pytest.mark.parametrize("gap_cells", range(1, MIN_GAP_CELLS))
def test_rebound_grid_with_too_few_gap_cells_is_refused(bases, gap_cells):
    e = _raises(_set(bases["seed-rebound-quick"], ("grid", "gap_cells"), gap_cells))
    assert f"[grid] gap_cells = {gap_cells}" in str(e) and f"at least {MIN_GAP_CELLS}" in str(e)


@pytest.mark.parametrize("gap_cells", [MIN_GAP_CELLS, GAP_CELLS_ADVISED - 1, GAP_CELLS_ADVISED])
def test_rebound_grid_gap_cells_accepted_warned_below_advised(bases, gap_cells):
    s = parse_scene(_set(bases["seed-rebound-quick"], ("grid", "gap_cells"), gap_cells))
    assert any("gap_cells" in w for w in s.warnings) == (gap_cells < GAP_CELLS_ADVISED)


@FAST
@given(st.integers(2, 20000), st.floats(0.001, 0.5))
def test_under_resolved_gap_on_other_grids_is_refused(bases, ny, eta):
    d = copy.deepcopy(bases["settling-channel"])
    d["contact"] = {"eta": eta, "youngs_modulus": 1e9}
    d["grid"] = {"kind": "uniform", "nx": 2, "ny": ny, "max_cells": 10**9}
    cells = eta * d["body"]["radius"] / (d["domain"]["y_max"] / ny)
    if cells >= MIN_GAP_CELLS * (1 + 1e-9):
        s = parse_scene(d)
        assert any("cells across eta R" in w for w in s.warnings) == (cells < GAP_CELLS_ADVISED)
        return
    assume(cells < MIN_GAP_CELLS * (1 - 1e-9))
    msg = str(_raises(d))
    assert "[grid] ny / [contact] eta" in msg and 'kind = "rebound"' in msg
    need = math.ceil(MIN_GAP_CELLS * d["domain"]["y_max"] / (eta * d["body"]["radius"]) - 1e-9)
    assert f"ny >= {need:_}" in msg


def test_under_resolved_gap_on_a_banded_grid_is_refused(bases):
    d = copy.deepcopy(bases["stokes-cylinder-wall"])
    d["body"].update(motion="free", y=0.05)
    del d["body"]["frozen_position"]
    d["contact"] = {"eta": 0.01, "youngs_modulus": 1e9}
    msg = str(_raises(d))
    assert "[grid] y_bands / [contact] eta" in msg and "at least 4" in msg


@pytest.mark.parametrize("name", ["seed-rebound-quick", "settling-channel"])
def test_both_or_neither_viscosity_and_target_stokes_are_refused(bases, name):
    d = copy.deepcopy(bases[name])
    d["fluid"].update(viscosity=0.01, target_stokes=10.0)
    msg = str(_raises(d))
    assert "[fluid] viscosity / target_stokes" in msg and "viscosity and target_stokes given" in msg
    del d["fluid"]["viscosity"], d["fluid"]["target_stokes"]
    assert "none given" in str(_raises(d))


def test_a_scene_with_several_errors_reports_all_of_them(tmp_path):
    f = tmp_path / "broken.toml"
    text = (SCENES / "seed-rebound-quick.toml").read_text()
    text = text.replace("density = 1000.0", "density = -1000.0")  # fluid density
    text = text.replace("radius = 0.001", "radius = 0.001\nradus = 2")  # unknown, close match
    text = text.replace("alpha = 1.0", "alpha = true")  # wrong type
    text = text.replace("t_end = 0.5 ", "t_end = nan ")  # NaN
    text = text.replace('stop = "rebound"', 'stop = "rebond"')  # bad value
    text = text.replace("x_max = 0.02 ", "#")  # missing
    text += "\n[extra]\nfoo = 1\n"  # unknown table
    f.write_text(text)
    with pytest.raises(SceneError) as info:
        load_scene(f)
    e = info.value
    expected = ["[fluid] density", "[body] radus", "[contact] alpha", "[run] t_end",
                "[run] stop", "[domain] x_max", "[extra]"]
    assert len(e.errors) == len(expected)
    for key in expected:
        assert sum(key in ln for ln in e.errors) == 1, key
    lines = str(e).splitlines()
    assert len(lines) == 1 + len(expected) and all(ln.startswith(f"{f}: ") for ln in lines)
    assert f"({len(expected)} errors)" in lines[0]


def test_toml_syntax_errors_and_unreadable_files_become_scene_errors(tmp_path):
    f = tmp_path / "syntax.toml"
    f.write_text('name = "x"\n[domain]\nx_min = 0.0\nx_max = = 1\n')
    with pytest.raises(SceneError, match=r"TOML syntax error.*line 4"):
        load_scene(f)
    with pytest.raises(SceneError, match="cannot read"):
        load_scene(tmp_path / "missing.toml")
    g = tmp_path / "latin1.toml"
    g.write_bytes(b'name = "\xe9"\n')
    with pytest.raises(SceneError, match="UTF-8"):
        load_scene(g)
    with pytest.raises(SceneError, match="expected a table"):
        parse_scene([1, 2])  # type: ignore[arg-type]


JSONISH = st.recursive(
    st.one_of(st.none(), st.booleans(), st.integers(), st.floats(), st.text(max_size=6)),
    lambda ch: st.one_of(st.lists(ch, max_size=3), st.dictionaries(st.text(max_size=4), ch,
                                                                   max_size=3)),
    max_leaves=6)


@settings(max_examples=150, deadline=None)
@given(st.sampled_from(BASE_NAMES), st.data(), JSONISH)
def test_fuzzed_scenes_give_a_scene_or_a_scene_error_never_another_exception(bases, name, data, v):
    base = bases[name]
    paths = [p for p, _ in _leaves(base)] + [(t,) for t in TABLES] + [("name",)]
    path = data.draw(st.sampled_from(paths))
    d = _set(base, path, v) if path[0] in base or len(path) == 1 else base
    try:
        s = parse_scene(d)
    except SceneError as e:
        assert e.errors and all(isinstance(x, str) for x in e.errors)
    else:
        assert parse_scene(s.to_dict()) == s


@FAST
@given(JSONISH)
def test_arbitrary_top_level_data_gives_a_scene_error(v):
    with pytest.raises(SceneError):
        parse_scene(v if isinstance(v, dict) else {"name": "x", "domain": v})


# --- consistency checks between tables --------------------------------------------------------

def test_body_on_a_symmetry_line_may_only_move_along_it(bases):
    d = copy.deepcopy(bases["seed-rebound-quick"])
    d["body"]["dofs"] = ["x", "y", "rotation"]
    d["body"]["velocity"] = [0.1, 0.0]
    d["body"]["angular_velocity"] = 1.0
    e = _raises(d)
    assert len(e.errors) == 3
    assert 'only ["y"] may be a dof (not x, rotation)' in e.errors[0]


def test_initial_velocity_of_locked_components_must_be_zero(bases):
    fb = bases["free-box"]
    e = _raises(_set(_set(fb, ("body", "dofs"), ["y"]), ("body", "angular_velocity"), 2.0))
    assert len(e.errors) == 2  # u = 0.01 along the locked x, and the rotation
    assert '("x" is not in dofs)' in e.errors[0] and '("rotation" is not' in e.errors[1]
    e = _raises(_set(fb, ("body", "motion"), "fixed"))
    assert e.errors == ['[body] velocity = [0.01, 0.0]: the x velocity must be 0 (a body with '
                        'motion = "fixed" is at rest)']
    parse_scene(_set(fb, ("body", "motion"), "prescribed"))  # any constant velocity


def test_other_cross_checks(bases):
    q = bases["seed-rebound-quick"]
    assert "periodic must be on both sides" in str(_raises(_set(q, ("domain", "right"),
                                                                  "periodic")))
    assert 'needs [domain] bottom = "wall"' in str(_raises(_set(q, ("domain", "bottom"),
                                                                  "symmetry")))
    assert "tangential velocity needs" in str(_raises(_set(q, ("domain", "left_velocity"), 1.0)))
    assert "must be > x_min" in str(_raises(_set(q, ("domain", "x_max"), -1.0)))
    assert "needs a [contact] table" in str(_raises({k: v for k, v in q.items()
                                                     if k != "contact"}))
    assert "not used with kind" in str(_raises(_set(q, ("grid", "nx"), 10)))
    assert "larger than dt_max" in str(_raises(_set(_set(q, ("run", "dt"), 1e-3),
                                                    ("run", "dt_max"), 1e-4)))
    assert "needs a settling body" in str(_raises(_set(q, ("body", "density"), 500.0)))
    s = parse_scene(_set(q, ("body", "y"), 0.001 + 5e-6))  # gap 0.5 eta R: hard case
    assert any("released in contact" in w for w in s.warnings)
    s = parse_scene(_set(q, ("output", "snapshot_times"), [0.3, 0.1, 0.1, 9.0]))
    assert s.output.snapshot_times == (0.1, 0.3, 9.0)
    assert any("never reached" in w for w in s.warnings)
    bad_bands = _set(bases["stokes-cylinder-wall"], ("grid", "x_bands"), [[0.01, 0.02, 0.001]])
    assert "must start at x_min" in str(_raises(bad_bands))
    c = _set(bases["stokes-cylinder-wall"], ("body", "motion"), "free")
    assert "not used with motion" in str(_raises(c))


# --- with_overrides -----------------------------------------------------------------------------

def test_with_overrides_for_sweeps():
    s = _load("seed-rebound")
    t = s.with_overrides(**{"fluid.target_stokes": 100, "contact.alpha": 4})
    assert t.fluid.target_stokes == 100.0 and t.contact.alpha == 4.0 and t.hash() != s.hash()
    assert t.fluid_viscosity < s.fluid_viscosity and t.grid == s.grid
    assert s.with_overrides(**{"fluid.target_stokes": 40.0}) == s
    u = s.with_overrides(**{"fluid.viscosity": 0.01})  # replaces target_stokes
    assert u.fluid.viscosity == 0.01 and u.fluid.target_stokes is None
    v = _load("stokes-cylinder-wall").with_overrides(
        **{"grid.kind": "uniform", "grid.nx": 40, "grid.ny": 40, "body.motion": "fixed",
           "body.velocity": [0.0, 0.0]})
    assert v.grid.ratio is None and v.grid.nx == 40 and v.body.frozen_position is None
    with pytest.raises(SceneError, match=r"\[contact\] alpha"):
        s.with_overrides(**{"contact.alpha": -1})
    with pytest.raises(SceneError, match="did you mean 'contact'"):
        s.with_overrides(**{"contakt.alpha": 2})
    x = s.with_overrides(contact=None, **{"run.stop": "t_end", "grid.kind": "uniform",
                                          "grid.nx": 20, "grid.ny": 100})
    assert x.contact is None


# --- St targeting (the drag estimate itself: tests/test_theory_drag.py) ---------------------

def test_scene_viscosity_from_target_stokes_matches_drag_module():
    s = _load("seed-rebound")
    for target in (1.0, 10.0, 100.0, 500.0):
        t = s.with_overrides(**{"fluid.target_stokes": target})
        mu = drag.viscosity_for_stokes(target, 1e-3, 8000.0, 1000.0, 9.81, 0.02)
        assert t.fluid_viscosity == mu
        v = t.estimated_terminal_velocity
        assert dimensionless.stokes_number(8000.0, 1000.0, 2 * 1e-3, v, mu) == pytest.approx(
            target, 1e-8)


def test_dump_toml_escapes_strings():
    d = {"name": "x", "description": 'quote " back \\ tab \t del \x7f nl \n ü 🙂'}
    assert __import__("tomllib").loads(dump_toml(d)) == d


def test_readme_worked_example_loads_and_its_variant_is_refused_as_documented(tmp_path):
    text = (SCENES / "README.md").read_text()
    example = text.split("```toml\n", 1)[1].split("```", 1)[0]
    s = parse_scene(__import__("tomllib").loads(example))
    assert s.warnings == () and s.body.dofs == ("x", "y", "rotation")
    f = tmp_path / "box.toml"
    f.write_text(example.replace(
        "y_bands = [[0.0, 0.0001, 0.0000025], [0.0001, 0.07, 0.0002]]",
        "y_bands = [[0.0, 0.07, 0.0002]]"))
    with pytest.raises(SceneError) as info:
        load_scene(f)
    documented = text.split("box.toml: invalid scene (1 error):\n", 1)[1].split("\n", 1)[0]
    assert str(info.value).splitlines()[1] == documented.replace("box.toml", str(f), 1)


@st.composite
def band_lists(draw):
    """1-3 increasing bands on [0, 1], the first at 0, h >= 1e-3 (small enough to build)."""
    cuts = [0.0, *sorted(draw(st.lists(st.floats(0.01, 0.99), min_size=1, max_size=5,
                                       unique=True)))]
    bands = []
    for i in range(0, len(cuts) - 1, 2):
        s, e = cuts[i], cuts[i + 1]
        h = max(draw(st.floats(0.01, 1.0)) * (e - s), 1e-3)
        if h <= e - s:
            bands.append([s, e, h])
    return bands if bands and bands[0][0] == 0.0 else [[0.0, 0.5, 0.01]]


def _assert_built_shape_is_closed_form(d: dict) -> None:
    """A scene either parses, and then the built grid has the closed-form shape, or is
    refused for a grid reason only."""
    try:
        s = parse_scene(d)
    except SceneError as e:
        ok = ("beyond", "at least 2 are needed", "cannot close")
        assert all(any(w in ln for w in ok) for ln in e.errors), e.errors
        return
    assert build_grid(s).shape == grid_shape(s)


@settings(max_examples=80, deadline=None)
@given(band_lists(), band_lists(), st.floats(1.01, 1.5))
def test_closed_form_cell_count_equals_the_built_banded_grid(bases, xb, yb, ratio):
    d = copy.deepcopy(bases["free-box"])
    d["domain"].update(x_max=1.0, y_max=1.0)
    d["body"].update(radius=0.05, x=0.5, y=0.5)
    d["grid"] = {"kind": "banded", "x_bands": xb, "y_bands": yb, "ratio": ratio}
    _assert_built_shape_is_closed_form(d)


@st.composite
def rebound_scenes(draw):
    """Valid rebound scenes (the quick seed scene with every grid knob, the cut-off, the
    release height, the domain's size and its origin drawn)."""
    d = copy.deepcopy(_bases()["seed-rebound-quick"])
    R = d["body"]["radius"]
    eta = draw(st.floats(0.002, 0.5))
    x0, y0 = draw(st.floats(-0.05, 0.05)), draw(st.floats(-0.05, 0.05))
    y = y0 + R * draw(st.floats(1.0 + eta + 1e-3, 40.0))
    d["domain"].update(x_min=x0, x_max=x0 + R * draw(st.floats(1.6, 30.0)), y_min=y0,
                       y_max=y + R * draw(st.floats(1.6, 40.0)))
    d["body"].update(x=x0, y=y)
    d["contact"]["eta"] = eta
    d["fluid"] = {"density": 1000.0, "viscosity": 0.017}  # the St estimate needs room in x
    d["grid"].update(cells_per_diameter=draw(st.floats(4.0, 60.0)),
                     gap_cells=draw(st.integers(MIN_GAP_CELLS, 40)),
                     x_gap_cells_per_radius=draw(st.floats(1.0, 300.0)),
                     ratio=draw(st.floats(1.01, 1.5)), max_cells=10**8)
    return d


@settings(max_examples=80, deadline=None)
@given(rebound_scenes())
def test_closed_form_cell_count_equals_the_built_rebound_grid(d):
    """grid_shape (core.grid.rebound_cell_counts, nothing built) is the shape build_grid
    builds, for rebound grids anywhere in the domain."""
    _assert_built_shape_is_closed_form(d)


def test_bands_that_overshoot_the_domain_are_refused(bases):
    base = bases["stokes-cylinder-wall"]
    ok = parse_scene(_set(base, ("grid", "y_bands"), [[0, 0.1, 0.00025], [0.15, 0.2, 0.001]]))
    assert build_grid(ok).shape == grid_shape(ok)  # last cell shrunk to ~half: accepted
    e = _raises(_set(base, ("grid", "y_bands"), [[0, 0.1, 0.00025], [0.14, 0.2, 0.01]]))
    assert "[grid] y_bands: the bands, with the geometric transitions" in str(e)


def test_numpy_values_are_accepted_and_scenes_pickle(bases):
    import pickle

    import numpy as np

    s = _load("settling-channel")
    t = s.with_overrides(**{"grid.nx": np.int64(50), "fluid.viscosity": np.float64(0.3),
                            "output.vtk": np.bool_(True)})
    plain = s.with_overrides(**{"grid.nx": 50, "fluid.viscosity": 0.3, "output.vtk": True})
    assert t == plain and t.hash() == plain.hash() and type(t.grid.nx) is int
    assert "[fluid] viscosity" in str(_raises(_set(bases["settling-channel"],
                                                   ("fluid", "viscosity"), np.bool_(True))))
    u = _load("seed-rebound")
    assert u.fluid_viscosity > 0  # a cached property, pickled along
    v = pickle.loads(pickle.dumps(u))  # sweeps ship scenes to worker processes
    assert v == u and v.hash() == u.hash() and v.fluid_viscosity == u.fluid_viscosity


@settings(max_examples=150, deadline=None)
@given(*[st.floats(min_value=5e-324, max_value=1.7e308)] * 4, st.floats(1e-9, 1e-3))
def test_absurd_physical_values_give_a_scene_or_a_scene_error(bases, rho_f, rho_p, g, target, R):
    d = copy.deepcopy(bases["seed-rebound-quick"])
    d["fluid"].update(density=rho_f, gravity=g, target_stokes=target)
    d["body"].update(density=rho_p, radius=R)
    d["grid"]["max_cells"] = 10**12
    try:
        s = parse_scene(d)
    except SceneError as e:
        assert e.errors
    else:
        assert s.fluid_viscosity > 0 and math.isfinite(s.fluid_viscosity)


# --- a forced dt and max_steps ------------------------------------------------------------------

def test_a_forced_dt_implying_more_steps_than_max_steps_is_warned():
    """t_end / dt > max_steps: the run stops at max_steps, long before t_end (an incomplete
    run); the scene is accepted with a warning saying where it will stop."""
    quick = _load("seed-rebound-quick")  # t_end = 0.5 s
    s = quick.with_overrides(**{"run.dt": 1e-4, "run.max_steps": 1000})
    (w,) = [x for x in s.warnings if x.startswith("[run] dt")]
    assert w == ("[run] dt = 0.0001: t_end / dt = 5_000 steps, more than max_steps = 1_000: "
                 "the run will stop at max_steps, at t = 0.1 s instead of t_end = 0.5 s "
                 '(status "incomplete"); raise max_steps to at least 5_000, raise dt or '
                 "lower t_end")
    for fits in ({"run.dt": 1e-4, "run.max_steps": 5000}, {"run.dt": 1e-3},
                 {"run.max_steps": 10}):  # adaptive dt: the steps are not known
        assert not any(x.startswith("[run] dt") for x in
                       quick.with_overrides(**fits).warnings), fits
    stokes = _load("stokes-cylinder-wall")  # stop = "steady": t_end is not a stop
    assert not any(x.startswith("[run] dt") for x in stokes.with_overrides(
        **{"run.dt": stokes.run.t_end / 10, "run.max_steps": 2}).warnings)


# --- message helpers shared with the sweep specs (core/scene/schema.py) ------------------------

def test_key_paths_are_every_key_of_every_table_and_overrides_accept_them():
    from core.scene.schema import TOP_KEYS, key_paths

    paths = key_paths()
    assert paths[:2] == [k.name for k in TOP_KEYS] == ["name", "description"]
    assert set(paths[2:]) == {f"{t}.{k.name}" for t, tbl in TABLES.items() for k in tbl.keys}
    assert len(paths) == len(set(paths))
    s = _load("seed-rebound-quick")
    assert s.with_overrides(**{"contact.alpha": 4.0}).contact.alpha == 4.0


def test_unknown_key_lists_short_lists_and_points_to_the_reference_for_long_ones():
    from core.scene.schema import MAX_LISTED, key_paths, unknown_key

    short = [f"k{i}" for i in range(MAX_LISTED)]
    assert unknown_key("[t] k1x", "k1x", short) == \
        f"[t] k1x: unknown key (did you mean 'k1'?); allowed: {', '.join(short)}"
    assert unknown_key("[vary] fluid.visc", "fluid.visc", key_paths(), "scene key") == \
        ("[vary] fluid.visc: unknown scene key (did you mean 'fluid.viscosity'?); allowed: "
         "see scenes/README.md")
    assert unknown_key("x", "zzzz", ["a"]) == "x: unknown key; allowed: a"


def test_the_sweep_spec_parser_words_its_messages_like_the_scene_parser(bases):
    """verification/sweep.py validates spec keys with core.scene.schema's helpers: the same
    name rule and message, and the value described with its kind (formerly only the Python
    type name: "got list")."""
    from verification.sweep import SweepSpecError, parse_spec

    bad_name = "-bad name"
    scene = _raises({**bases["free-box"], "name": bad_name})
    with pytest.raises(SweepSpecError) as info:
        parse_spec({"name": bad_name, "base": str(SCENES / "seed-rebound-quick.toml"),
                    "vary": {"contact.alpha": [1]}})
    assert [e for e in info.value.errors if e.startswith("name")] == scene.errors == \
        ["name = \"-bad name\": allowed: 1 to 100 letters, digits, '.', '_', '-' (not "
         "starting with '.', '_' or '-')"]
    with pytest.raises(SweepSpecError) as info:
        parse_spec([1, 2])
    assert info.value.errors == ["spec: expected a table, got array [1, 2]"]


# --- [lubrication]: the sub-grid film correction ------------------------------------------------

def _lubricated(quick_scene, **over):
    return quick_scene.with_overrides(**{"grid.wall_band": False,
                                         "lubrication": {"activation_cells": 4.0}, **over})


def test_a_lubrication_table_on_a_coarse_grid_is_accepted_with_its_warning(quick_scene):
    s = _lubricated(quick_scene)
    assert s.lubrication.activation_cells == 4.0 and s.grid.wall_band is False
    assert any("[lubrication]: experimental" in w for w in s.warnings)
    from core.scene import film_spacing, grid_shape

    assert film_spacing(s.grid, s.domain, s.body, s.contact) == pytest.approx(2e-3 / 15)
    assert grid_shape(s)[1] < grid_shape(quick_scene)[1]  # no band across eta R


def test_scenes_without_the_new_keys_keep_their_hash(quick_scene):
    """wall_band and [lubrication] are absent from a scene that does not give them, so
    every existing scene (and every cached run) keeps its identity."""
    d = quick_scene.to_dict()
    assert "wall_band" not in d["grid"] and "lubrication" not in d


@pytest.mark.parametrize("over, words", [
    ({"lubrication": {"activation_cells": 4.0}, "grid.wall_band": None,
      "grid.gap_cells": 40, "grid.x_gap_cells_per_radius": 2000.0},
     ["not above the cut-off", "the correction would never act"]),
    ({"lubrication": {"activation_cells": 10.0}, "grid.wall_band": False},
     ["above the radius", "R/activation_cells"]),
    ({"lubrication": {"activation_cells": 4.0}, "grid.wall_band": False,
      "body.motion": "prescribed", "body.velocity": [0.0, -0.1], "run.stop": "t_end"},
     ["normal force only", 'dofs = ["y"]']),
    ({"lubrication": {"activation_cells": 0.5}, "grid.wall_band": False},
     ["unforced_wall_rows = 1", "above activation_cells = 0.5", "below the activation gap"]),
    ({"lubrication": {"activation_cells": 4.0, "unforced_wall_rows": 2},
      "grid.wall_band": False}, ["unforced_wall_rows", "[0, 1]"]),
])
def test_a_correction_that_cannot_act_or_cannot_apply_is_refused(quick_scene, over, words):
    with pytest.raises(SceneError) as exc:
        quick_scene.with_overrides(**over)
    assert all(w in str(exc.value) for w in words), str(exc.value)


def test_a_lubrication_table_needs_the_contact(quick_scene):
    d = quick_scene.to_dict()
    d.pop("contact")
    d["grid"] = {"kind": "uniform", "nx": 20, "ny": 40}
    d["run"]["stop"] = "t_end"
    d["lubrication"] = {"activation_cells": 4.0}
    with pytest.raises(SceneError, match=r"\[lubrication\]: needs a \[contact\] table"):
        parse_scene(d)
