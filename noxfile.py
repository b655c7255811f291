"""Sessions: ``nox -s tests`` (test suite), ``nox -s verify`` (the main job: verification
report, quick tier by default), ``nox -s bench`` (benchmarks and performance tracking),
``nox -s lint``. Each session installs what it needs into its own virtualenv."""

import nox

nox.options.sessions = ["tests"]
nox.options.reuse_existing_virtualenvs = True


@nox.session
def tests(session):
    session.install("-e", ".[test,viz,dist]")
    session.run("pytest", "-q", "-p", "no:cacheprovider", *session.posargs)


@nox.session
def verify(session):
    """Run the verification cases (quick tier unless ``-- --tier full``) and build the report."""
    session.install("-e", ".[verify,dist]")
    session.run("python", "-m", "verification", "report", *session.posargs)


@nox.session
def bench(session):
    """Benchmarks, normalized by a calibration workload, checked against the baseline."""
    session.install("-e", ".[bench,dist]")
    session.run("python", "-m", "benchmarks", *session.posargs)


@nox.session
def lint(session):
    session.install("ruff")
    session.run("ruff", "check", "core", "verification", "benchmarks", "tests")
