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
