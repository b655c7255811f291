"""Sessions: ``nox -s tests`` (test suite), ``nox -s verify`` (the main job: verification
report, quick tier by default), ``nox -s bench`` (benchmarks and performance tracking),
``nox -s lint``. Each session installs what it needs into its own virtualenv, at the exact
versions of ``constraints.txt`` (the pinned environment: a fresh machine rebuilds the
committed report with the same libraries; ``provenance.json`` records the file's hash and
any installed version that differs from its pin). ``nox -s pins`` refreshes the pins."""

import nox

nox.options.sessions = ["tests"]
nox.options.reuse_existing_virtualenvs = True

PINNED = ("-c", "constraints.txt")


@nox.session
def tests(session):
    session.install(*PINNED, "-e", ".[test,viz,dist]")
    session.run("pytest", "-q", "-p", "no:cacheprovider", *session.posargs)


@nox.session
def verify(session):
    """Run the verification cases (quick tier unless ``-- --tier full``) and build the report."""
    session.install(*PINNED, "-e", ".[verify,dist]")
    session.run("python", "-m", "verification", "report", *session.posargs)


@nox.session
def bench(session):
    """Benchmarks, normalized by a calibration workload, checked against the baseline."""
    session.install(*PINNED, "-e", ".[bench,dist]")
    session.run("python", "-m", "benchmarks", *session.posargs)


@nox.session
def lint(session):
    session.install(*PINNED, "ruff")
    session.run("ruff", "check", "core", "theory", "verification", "benchmarks", "tests")


@nox.session
def pins(session):
    """Refresh ``constraints.txt``: the newest versions pyproject.toml allows of everything
    the sessions install, in a venv of its own (no pins applied), then written back."""
    session.install("--upgrade", "--upgrade-strategy", "eager",
                    "-e", ".[test,viz,verify,bench,dist,lint]")
    session.run("python", "-m", "verification.provenance", "--write-constraints")
