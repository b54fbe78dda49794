"""Fixtures of the Python module's tests (run by ctest: `ctest -R python`).

SHAKEARRAY_CLI names the command-line tool of the same build, so that the module's
answers are checked against the CLI's files; every test writes only in its own tmp_path.
"""

import os
import subprocess

import pytest


@pytest.fixture(scope="session")
def cli():
    path = os.environ.get("SHAKEARRAY_CLI")
    if not path:
        pytest.fail("SHAKEARRAY_CLI is not set (run these tests through ctest)")

    def run(*args, expect=0):
        p = subprocess.run([path, *args], capture_output=True, text=True, timeout=600)
        if expect is not None:
            assert p.returncode == expect, f"shakearray {' '.join(args)}: exit {p.returncode}\n{p.stderr}"
        return p

    return run


@pytest.fixture
def cli_and_config(cli):
    """Runs `shakearray SUBCOMMAND --no-plots --out OUT --set S...` and returns the
    Config.default() with the same assignments, for the module's answer beside the CLI's."""

    def both(subcommand, out, sets):
        import shakearray as sa

        args = [subcommand, "--no-plots", "--out", str(out)]
        cfg = sa.Config.default()
        for s in sets:
            args += ["--set", s]
            cfg.set(s)
        cli(*args)
        return cfg

    return both
