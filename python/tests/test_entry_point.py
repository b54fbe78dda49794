"""`python3 -m shakearray`: the shakearray tool inside the interpreter, with Python
compensators loaded by --plugin FILE.py, equal to the `shakearray` command."""

import json
import os
import subprocess
import sys

QUICK = "simulate.time_scale=0.25"

PLUGIN = '''
import numpy as np
import shakearray as sa


class Gain:
    """the drive of TVC times (1 + g): a gain on its drive"""
    required_signals = ["tvc_drive"]

    def __init__(self, g=0.1):
        self.g = g

    def step(self, s):
        return self.g * s["tvc_drive"]


sa.register_compensator(Gain, name="py_gain", summary="TVC's drive times 1 + g", params={"g": 0.1})
'''


def python_m(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "shakearray", *args], capture_output=True, text=True, timeout=600,
                          cwd=cwd, env=os.environ.copy())


def test_the_entry_point_is_the_tool_and_takes_a_python_plugin(cli, tmp_path):
    # The same run, byte for byte, from the command and from the entry point.
    cli("simulate", "--no-plots", "--set", QUICK, "--out", str(tmp_path / "cmd"))
    p = python_m("simulate", "--no-plots", "--set", QUICK, "--out", str(tmp_path / "py"))
    assert p.returncode == 0, p.stderr
    assert (tmp_path / "cmd" / "time_history.csv").read_bytes() == (tmp_path / "py" / "time_history.csv").read_bytes()
    assert p.stdout.replace(str(tmp_path / "py"), "X") == \
        cli("simulate", "--no-plots", "--set", QUICK, "--out", str(tmp_path / "cmd2")).stdout.replace(
            str(tmp_path / "cmd2"), "X")
    # A Python file's compensator in simulate, compensators and bench.
    (tmp_path / "mine.py").write_text(PLUGIN)
    plugin = ["--plugin", str(tmp_path / "mine.py")]
    r = python_m("simulate", "--no-plots", *plugin, "--set", QUICK, "--set", "compensator.name=py_gain",
                 "--out", str(tmp_path / "gain"))
    assert r.returncode == 0, r.stderr
    cfg = json.loads((tmp_path / "gain" / "config.json").read_text())
    assert cfg["compensator"]["name"] == "py_gain" and cfg["compensator"]["g"] == 0.1
    metrics = json.loads((tmp_path / "gain" / "metrics.json").read_text())
    base = json.loads((tmp_path / "py" / "metrics.json").read_text())
    assert metrics["tables"][0]["acceleration"] != base["tables"][0]["acceleration"]
    assert "py_gain" in python_m("compensators", *plugin).stdout
    (tmp_path / "suite.toml").write_text('[suite]\nname = "py"\nset = ["simulate.time_scale=0.1"]\n'
                                         '[axes]\ncompensators = [{ name = "none" }, { name = "py_gain" }, '
                                         '{ label = "g2", name = "py_gain", g = 0.2 }]\n')
    b = python_m("bench", "--no-plots", *plugin, "--suite", str(tmp_path / "suite.toml"), "--jobs", "2",
                 "--out", str(tmp_path / "bench"))
    assert b.returncode == 0, b.stderr
    rows = (tmp_path / "bench" / "results.csv").read_text().splitlines()
    assert len(rows) == 4 and ",g2," in rows[3] and ",ok," in rows[3]


def test_a_python_plugin_that_fails_is_refused_in_one_line(tmp_path):
    (tmp_path / "bad.py").write_text("raise RuntimeError('no licence\\nfor this lab')\n")
    r = python_m("compensators", "--plugin", str(tmp_path / "bad.py"))
    assert r.returncode == 1
    assert r.stderr.count("\n") == 1, r.stderr
    assert "plugin '" + str(tmp_path / "bad.py") + "' failed while it loaded: RuntimeError: no licence for this lab" \
        in r.stderr
    r = python_m("compensators", "--plugin", str(tmp_path / "missing.py"))
    assert r.returncode == 1 and "does not exist" in r.stderr
    r = python_m("simulate", "--bogus")
    assert r.returncode == 2 and "unknown option '--bogus'" in r.stderr
