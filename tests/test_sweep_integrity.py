"""Result integrity of sweeps (issue 14): a dask sweep whose workers are gone stops with a
message instead of waiting forever; an output or cache path that cannot be written is a
message and exit 2 before any run; records that are no physical result (status
"incomplete", "interrupted", "running") are cached only when deterministic, keep ``e: null``
with its ``e_reason`` in sweep.json and sweep.csv, and are named in the command's summary.

The runners here are fakes returning the run-status vocabulary of /work/notes/common.md
(``vocab_runner``), so these tests do not depend on the solver; the dask tests use an
in-process ``LocalCluster`` (threads, no worker processes) and finish in seconds.
"""

from __future__ import annotations

import _thread
import csv
import io
import json
import logging
import math
import threading
import time
from pathlib import Path

import pytest

from verification import sweep
from verification.__main__ import main as cli
from verification.sweep import SerialExecutor, ode_runner, run_sweep

ROOT = Path(__file__).resolve().parent.parent
QUICK = ROOT / "scenes" / "seed-rebound-quick.toml"


# --- runners (module level: workers import them by name) -------------------------------------

def slow_square(task):
    time.sleep(task.get("sleep", 0.0))
    return {"status": "finished", "message": "done", "y": task["x"] ** 2}


# one record per kind, in the vocabulary of a free body with contact
VOCAB = {
    "rebound": {"status": "finished", "message": "rebound", "St": 40.1, "e": 0.41,
                "Vc_over_Vt": 0.52, "e_reason": "measured: e = -V_r/V_t"},
    "settled": {"status": "finished", "message": "settled", "St": 8.2, "e": 0.0,
                "Vc_over_Vt": 0.0, "e_reason": "settled without contact: no rebound (e = 0)"},
    "incomplete": {"status": "incomplete", "message": "t_end", "St": None, "e": None,
                   "Vc_over_Vt": None, "V_t_reason": "still accelerating at the stop",
                   "e_reason": "no contact before the run stopped (incomplete: t_end at "
                               "t = 0.03 s)"},
    "wall-time": {"status": "incomplete", "message": "wall_time_limit", "St": 20.0,
                  "e": None, "Vc_over_Vt": None,
                  "e_reason": "no contact before the run stopped (incomplete: "
                              "wall_time_limit)"},
    "interrupted": {"status": "interrupted", "message": "SIGTERM", "St": 20.0, "e": None,
                    "Vc_over_Vt": None, "e_reason": "interrupted before contact"},
    "running": {"status": "running", "pid": 1234, "started": "2026-01-01T00:00:00+00:00"},
}
# the kind of each target Stokes number in the spec tests below
KIND_OF_ST = {10: "rebound", 20: "settled", 30: "incomplete", 40: "interrupted"}


def vocab_runner(task):
    """A dict task names its kind; a scene picks it by its target Stokes number."""
    if isinstance(task, dict):
        return dict(VOCAB[task["kind"]], kind=task["kind"])
    return dict(VOCAB[KIND_OF_ST[int(task.fluid.target_stokes)]], scene_hash=task.hash())


# --- 1. a dask sweep without workers ---------------------------------------------------------

def _in_thread(fn, timeout):
    """``fn()`` in a daemon thread: (returned, raised) within ``timeout`` s; a sweep that
    hangs fails the test instead of hanging the suite."""
    out: dict = {}

    def go():
        try:
            out["value"] = fn()
        except BaseException as exc:  # noqa: BLE001  handed to the test
            out["error"] = exc

    t = threading.Thread(target=go, daemon=True)
    t.start()
    t.join(timeout)
    assert not t.is_alive(), f"the sweep still waits after {timeout} s"
    return out.get("value"), out.get("error")


@pytest.fixture
def local_cluster():
    """An in-process cluster (threads, no processes: starts in ~0.1 s) with one worker."""
    distributed = pytest.importorskip("distributed")
    cluster = distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                                       dashboard_address=None, silence_logs=logging.ERROR)
    client = distributed.Client(cluster)
    yield cluster, client
    client.close()
    cluster.close()


def test_dask_sweep_whose_workers_vanish_stops_and_resumes(tmp_path, local_cluster, capsys):
    cluster, client = local_cluster
    cache = tmp_path / "cache"
    tasks = [{"x": x, "sleep": 0.2} for x in range(10)]

    def retire_after_the_first_run():
        until = time.monotonic() + 30
        while not list(cache.glob("*/*.json")) and time.monotonic() < until:
            time.sleep(0.01)
        cluster.scale(0)

    killer = threading.Thread(target=retire_after_the_first_run, daemon=True)
    killer.start()
    t0 = time.monotonic()
    _, error = _in_thread(lambda: run_sweep(tasks, slow_square, executor=client,
                                            cache_dir=cache, progress=False,
                                            no_workers_timeout=1.0), timeout=30)
    elapsed = time.monotonic() - t0
    killer.join(5)
    assert isinstance(error, sweep.NoWorkersError), repr(error)
    n_cached = len(list(cache.glob("*/*.json")))
    assert 1 <= n_cached < len(tasks) and elapsed < 20
    err = capsys.readouterr().err
    assert "no dask worker is connected" in err  # the warning, when the workers went away
    msg = str(error)
    assert "no dask worker connected for 1 s" in msg
    assert f"{len(tasks) - n_cached} run(s) still pending" in msg
    assert "every finished run is cached" in msg and "run the same command again" in msg

    cluster.scale(1)  # a worker again: the rerun does only what was missing
    client.wait_for_workers(1, timeout=10)
    res, error = _in_thread(lambda: run_sweep(tasks, slow_square, executor=client,
                                              cache_dir=cache, progress=False,
                                              no_workers_timeout=5.0), timeout=30)
    assert error is None, repr(error)
    assert (res.n_cached, res.n_ran) == (n_cached, len(tasks) - n_cached)
    assert [r["y"] for r in res] == [x * x for x in range(10)]


def _spec(tmp_path, text, name="s.toml"):
    path = tmp_path / name
    path.write_text(f'base = "{QUICK}"\n' + text)
    return path


def test_cli_sweep_without_any_worker_says_so_and_exits_3(tmp_path, capsys):
    distributed = pytest.importorskip("distributed")
    spec = _spec(tmp_path, 'runner = "ode"\n[vary]\n"fluid.target_stokes" = [20, 40]\n')
    with distributed.LocalCluster(n_workers=0, processes=False, dashboard_address=None,
                                  silence_logs=logging.ERROR) as cluster:
        args = ["sweep", str(spec), "--scheduler", cluster.scheduler_address,
                "--no-workers-timeout", "0.5", "--cache-dir", str(tmp_path / "c"),
                "--out", str(tmp_path / "o"), "--no-progress"]
        # the command sets a signal handler: it runs in this thread, and a hang becomes a
        # Ctrl-C after 30 s (exit 130) instead of hanging the suite
        alarm = threading.Timer(30, _thread.interrupt_main)
        alarm.start()
        try:
            rc = cli(args)
        finally:
            alarm.cancel()
    assert rc == 3
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert f"no dask worker is connected to {cluster.scheduler_address}: 2 run(s) wait" in err
    assert "no dask worker connected for 0.5 s; 2 run(s) still pending" in err
    assert "start workers" in err
    assert not (tmp_path / "o").exists()


def test_cli_no_workers_timeout_must_be_a_number_of_seconds(tmp_path, capsys):
    spec = _spec(tmp_path, 'runner = "ode"\n[vary]\n"fluid.target_stokes" = [20]\n')
    assert cli(["sweep", str(spec), "--no-workers-timeout", "-1"]) == 2
    assert "--no-workers-timeout" in capsys.readouterr().err


# --- 2. output and cache paths ---------------------------------------------------------------

def _bad_path_cases(tmp_path):
    afile = tmp_path / "a-file"
    afile.write_text("user data\n")
    return afile, {
        "out is a file": (["--out", str(afile)], "--out", str(afile)),
        "out under a file": (["--out", str(afile / "sub")], "--out", str(afile / "sub")),
        "cache is a file": (["--cache-dir", str(afile)], "--cache-dir", str(afile)),
        "cache under a file": (["--cache-dir", str(afile / "x" / "y")], "--cache-dir",
                               str(afile / "x" / "y")),
    }


@pytest.mark.parametrize("case", ["out is a file", "out under a file", "cache is a file",
                                  "cache under a file"])
def test_cli_unusable_out_or_cache_dir_is_a_message_before_any_run(tmp_path, capsys,
                                                                    monkeypatch, case):
    afile, cases = _bad_path_cases(tmp_path)
    extra, option, path = cases[case]
    spec = _spec(tmp_path, 'runner = "ode"\n[vary]\n"fluid.target_stokes" = [20]\n')

    def no_run(*a, **k):
        raise AssertionError("a run started")

    monkeypatch.setattr(sweep, "run_spec", no_run)
    defaults = ["--out", str(tmp_path / "o"), "--cache-dir", str(tmp_path / "c")]
    assert cli(["sweep", str(spec), *defaults, *extra, "--no-progress"]) == 2
    err = capsys.readouterr().err
    assert "Traceback" not in err
    assert err.startswith(f"error: {option} {path}: ")
    assert str(afile) in err and ("is a file" in err)
    assert afile.read_text() == "user data\n"  # nothing lost
    assert not (tmp_path / "o").exists() and not (tmp_path / "c").exists()


def test_spec_output_dir_naming_a_file_is_a_message(tmp_path, capsys, monkeypatch):
    afile = tmp_path / "a-file"
    afile.write_text("user data\n")
    spec = _spec(tmp_path, f'runner = "ode"\n[vary]\n"fluid.target_stokes" = [20]\n'
                           f'[output]\ndir = "{afile}"\n')
    monkeypatch.setattr(sweep, "run_spec", lambda *a, **k: pytest.fail("a run started"))
    assert cli(["sweep", str(spec), "--cache-dir", str(tmp_path / "c")]) == 2
    err = capsys.readouterr().err
    assert err.startswith(f"error: [output] dir {afile} (of {spec}): {afile} is a file")
    assert "--out" in err  # the fix: another folder
    assert afile.read_text() == "user data\n"


def test_writable_folder_check():
    assert sweep.unwritable_folder(ROOT / "no-such-folder" / "deeper") is None
    assert "is a file" in sweep.unwritable_folder(QUICK)
    assert sweep.unwritable_folder(QUICK / "x").startswith(f"{QUICK} is a file")


# --- 3. the status vocabulary ----------------------------------------------------------------

def test_only_deterministic_records_are_cached(tmp_path):
    """"incomplete" (t_end, max_steps) is deterministic: cached like any result. A wall-time
    limit depends on the machine, an interrupted run on a signal, and "running" is no
    result at all: retried on the next sweep."""
    tasks = [{"kind": k} for k in VOCAB]
    res = run_sweep(tasks, vocab_runner, executor=SerialExecutor(), cache_dir=tmp_path,
                    progress=False)
    again = run_sweep(tasks, vocab_runner, executor=SerialExecutor(), cache_dir=tmp_path,
                      progress=False)
    origin = {t["kind"]: i["origin"] for t, i in zip(tasks, again.info, strict=True)}
    assert origin == {"rebound": "cached", "settled": "cached", "incomplete": "cached",
                      "wall-time": "ran", "interrupted": "ran", "running": "ran"}
    assert json.dumps(list(res), sort_keys=True) == json.dumps(list(again), sort_keys=True)
    assert res[2]["e"] is None and res[2]["e_reason"].startswith("no contact before")


def test_sweep_outputs_and_summary_name_what_is_no_result(tmp_path, capsys, monkeypatch):
    monkeypatch.setattr(sweep, "local_executor", lambda *a, **k: SerialExecutor())
    spec = _spec(tmp_path, 'name = "v"\nrunner = "test_sweep_integrity:vocab_runner"\n'
                           '[vary]\n"fluid.target_stokes" = [10, 20, 30, 40]\n')
    out = tmp_path / "o"
    args = ["sweep", str(spec), "--cache-dir", str(tmp_path / "c"), "--out", str(out),
            "--no-progress"]
    assert cli(args) == 4  # some points are no physical result: not a clean sweep
    text = capsys.readouterr().out
    assert "4 points (4 ran, 0 cached, 0 failed; 1 incomplete, 1 interrupted: not " \
           "physical results)" in text
    assert "  point #3 (fluid.target_stokes = 30) incomplete (t_end): no contact before the " \
           "run stopped (incomplete: t_end at t = 0.03 s)" in text
    assert "  point #4 (fluid.target_stokes = 40) interrupted (SIGTERM): interrupted before " \
           "contact" in text
    assert "point #1" not in text and "point #2" not in text

    rec = json.loads((out / "sweep.json").read_text())
    pts = rec["points"]
    assert pts[2]["results"]["e"] is None and pts[3]["results"]["e"] is None
    assert pts[1]["results"]["e"] == 0.0  # settled: the physical "no rebound"
    assert pts[2]["results"]["e_reason"] == VOCAB["incomplete"]["e_reason"]
    assert rec["statuses"] == {"finished": 2, "incomplete": 1, "interrupted": 1}

    rows = list(csv.DictReader(io.StringIO((out / "sweep.csv").read_text())))
    header = list(rows[0])
    assert header.index("e_reason") == header.index("e") + 1
    assert [r["e"] for r in rows] == ["0.41", "0.0", "", ""]
    assert rows[2]["e_reason"] == VOCAB["incomplete"]["e_reason"]
    assert rows[2]["St"] == "" and rows[2]["status"] == "incomplete"

    assert cli(args) == 4  # again: incomplete is cached, interrupted is rerun
    assert "4 points (1 ran, 3 cached, 0 failed; 1 incomplete, 1 interrupted" in \
        capsys.readouterr().out


def test_csv_columns_of_the_spec_get_e_reason_when_a_record_has_one(tmp_path, monkeypatch):
    monkeypatch.setattr(sweep, "local_executor", lambda *a, **k: SerialExecutor())
    spec = sweep.load_spec(_spec(tmp_path, 'runner = "test_sweep_integrity:vocab_runner"\n'
                                           '[vary]\n"fluid.target_stokes" = [10, 30]\n'
                                           '[output]\ncolumns = ["status", "e"]\n'))
    res, folder = sweep.run_spec(spec, out_dir=tmp_path / "o", cache_dir=None,
                                 progress=False)
    lines = (folder / "sweep.csv").read_text().splitlines()
    assert lines[0].endswith(",origin,status,e,e_reason")
    assert lines[2].endswith(",ran,incomplete,,no contact before the run stopped "
                             "(incomplete: t_end at t = 0.03 s)")


def test_ode_runner_follows_the_vocabulary(quick_scene):
    """The ODE's "no rebound" is physical: e = 0 and a reason; no NaN in the record."""
    def ode(st, **kw):
        return ode_runner(quick_scene.with_overrides(**{"fluid.target_stokes": st, **kw}))

    below, above = ode(10), ode(40)
    stuck = ode(25, **{"contact.dry_restitution": 0.001})  # overdamped contact
    assert (below["status"], below["message"], below["e"], below["Vc_over_Vt"]) == \
        ("finished", "settled", 0.0, 0.0)
    assert below["e_reason"] == "stopped before contact: no rebound (e = 0)"
    assert (above["message"], above["e_reason"]) == ("rebound", "measured: e = -V_r/V_t")
    assert 0 < above["e"] < 1
    assert (stuck["message"], stuck["e"], stuck["rebounded"]) == ("settled", 0.0, False)
    assert stuck["Vc_over_Vt"] > 0 and stuck["t_c"] is None
    assert stuck["e_reason"] == "overdamped contact, the body never leaves the wall: no " \
                                "rebound (e = 0)"
    for r in (below, above, stuck):
        json.dumps(r, allow_nan=False)  # strict JSON: no NaN, no Infinity
        assert all(not isinstance(v, float) or math.isfinite(v) for v in r.values())
