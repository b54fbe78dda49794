"""identify, iterate, tune and bench return what their JSON and CSV files hold."""

import importlib.util
import json
import os
import signal
from pathlib import Path

import numpy as np
import pytest

import shakearray as sa

SOURCE = Path(os.environ.get("SHAKEARRAY_SOURCE_DIR", Path(__file__).resolve().parents[2]))

IDENTIFY = """[identify]
data = "{data}"
outputs = ["acc", "dp"]
[identify.channels.drive]
column = "Drive"
role = "drive"
unit = "1"
[identify.channels.acc]
column = "Acc"
role = "acceleration"
unit = "m/s2"
[identify.channels.dp]
column = "DP"
role = "delta_p"
unit = "Pa"
"""


def lab_record(path):
    """A bare table driven by seeded noise over 0.5-300 Hz, simulated here: the lab data of
    a fit whose truth is the default table (6000 kg)."""
    fs, n = 1000.0, 12000
    rng = np.random.default_rng(7)
    spectrum = np.fft.rfft(rng.standard_normal(n))
    f = np.fft.rfftfreq(n, 1 / fs)
    spectrum[(f < 0.5) | (f > 300.0)] = 0
    acc = np.fft.irfft(spectrum, n)
    acc /= np.std(acc)
    bare = sa.Config.default().set("specimen.model", "none").set("simulate.record_unit", "m/s2")
    run = sa.simulate(bare.set("simulate.amplitude_scale", 1.0), record=(1 / fs, acc))
    assert run.status == "ok"
    k = slice(0, 10 * 4096)
    cols = (run.t[k], run["table1.drive"][k], run["table1.measured_acceleration_m_s2"][k], run["table1.delta_p_pa"][k])
    with open(path, "w") as out:
        out.write("Time,Drive,Acc,DP\n")
        for row in zip(*cols):
            out.write(",".join(repr(float(v)) for v in row) + "\n")


def test_identify_returns_fit_json_and_finds_the_truth(cli, tmp_path):
    lab_record(tmp_path / "lab.csv")
    cfg_file = tmp_path / "identify.toml"
    cfg_file.write_text(IDENTIFY.format(data=tmp_path / "lab.csv"))
    cli("identify", "--no-plots", "--config", str(cfg_file), "--set", "table.mass_kg=7200",
        "--out", str(tmp_path / "fit"))
    theirs = json.loads((tmp_path / "fit" / "fit.json").read_text())
    mine = sa.identify(sa.Config.from_toml(cfg_file).set("table.mass_kg", 7200))
    assert mine == theirs
    assert mine["converged"]
    mass = {p["name"]: p["value"] for p in mine["parameters"]}["mass_kg"]
    assert mass == pytest.approx(6000.0, rel=0.02)  # started 20 % off
    with pytest.raises(ValueError, match="does not excite"):
        sa.identify(sa.Config.from_toml(cfg_file).set("identify.band_hz", [0.5, 1000.0]))


def test_tune_returns_tune_json(cli_and_config, tmp_path):
    sets = ['tune.parameters=["tvc.kd_fb_per_m"]', "tune.lower=[1.0]", "tune.upper=[30.0]",
            "tune.max_evaluations=20", "tune.validation_records=[]", "tune.validation_specimens=[]"]
    cfg = cli_and_config("tune", tmp_path / "tune", sets)
    theirs = json.loads((tmp_path / "tune" / "tune.json").read_text())
    mine = sa.tune(cfg)
    # everything but the wall-clock time
    assert mine.pop("seconds") >= 0 and theirs.pop("seconds") >= 0
    assert mine == theirs
    assert mine["feasible"] and mine["evaluations"] <= 20


def test_iterate_returns_iterate_json(cli_and_config, tmp_path):
    sets = ["simulate.time_scale=0.25", "iterate.identification_s=40", "iterate.max_iterations=2"]
    cfg = cli_and_config("iterate", tmp_path / "it", sets)
    theirs = json.loads((tmp_path / "it" / "iterate.json").read_text())
    mine = sa.iterate(cfg)
    assert mine == theirs
    assert mine["best_iteration"] >= 1 and len(mine["runs"]) >= 2


def assert_results_equal_to_rounding(actual, expected):
    """The rule of bench/compare_results.py (and tests/results_csv.hpp): text fields equal,
    numbers within a unit of their 6th digit or 1e-6 of their column's largest magnitude."""
    spec = importlib.util.spec_from_file_location("compare_results", SOURCE / "bench" / "compare_results.py")
    compare_results = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(compare_results)
    failures, _, _ = compare_results.compare(expected, actual)
    assert failures == []


def test_bench_writes_the_clis_results_and_returns_them(tmp_path):
    suite = SOURCE / "tests" / "data" / "suite_tiny.toml"
    out = tmp_path / "bench"
    r = sa.bench(str(suite), out, jobs=2)
    stored = (SOURCE / "tests" / "data" / "suite_tiny_results.csv").read_text()
    # the CLI's file: equal to the stored one to rounding (tests/results_csv.hpp: results
    # differ between CPUs in the last digits, the tick's SIMD products)
    assert_results_equal_to_rounding((out / "results.csv").read_text(), stored)
    assert r["manifest"]["complete"] is True and r["manifest"]["runs"] == 24
    assert r["folder"] == str(out) and (out / "summary.md").exists()
    header = stored.splitlines()[0].split(",")
    assert list(r["results"]) == header
    rows = [line.split(",") for line in stored.splitlines()[1:]]
    assert list(r["results"]["status"]) == [row[header.index("status")] for row in rows]
    j2 = r["results"]["j2_nrms_pct"]
    assert j2.dtype == np.float64 and len(j2) == 24
    np.testing.assert_array_equal(j2, [float(row[header.index("j2_nrms_pct")] or "nan") for row in rows])
    # a second call resumes: nothing runs again, the same rows come back
    again = sa.bench(str(suite), out)
    np.testing.assert_array_equal(again["results"]["j2_nrms_pct"], j2)
    with pytest.raises(ValueError, match="nonexistent.toml"):
        sa.bench(str(tmp_path / "nonexistent.toml"), tmp_path / "b2")
    assert not (tmp_path / "b2").exists()


class Interrupter:
    """A compensator that presses Ctrl-C (SIGINT to this process) at its first tick, once
    (until `sent` is cleared); `gain` is there to be tuned and does nothing."""

    sent = False

    def __init__(self, gain=0.0):
        self.gain = gain

    def step(self, signals):
        if not Interrupter.sent:
            Interrupter.sent = True
            os.kill(os.getpid(), signal.SIGINT)
        return np.zeros(signals.n_tables)


def test_ctrl_c_stops_a_suite_with_its_rows_kept_and_the_same_call_resumes(tmp_path):
    Interrupter.sent = False
    sa.register_compensator(Interrupter, name="interrupter")
    suite = tmp_path / "suite.toml"
    suite.write_text('[suite]\nname = "ctrl_c"\nset = ["simulate.time_scale=0.25"]\n[axes]\n'
                     'compensators = [{ label = "i", name = "interrupter" }]\ngamma_pct = [0, 5, 10, 15]\n')
    out = tmp_path / "out"
    with pytest.raises(KeyboardInterrupt, match=r"bench interrupted after 1 of 4 runs"):
        sa.bench(str(suite), out, jobs=1)
    assert len((out / "results.csv").read_text().splitlines()) == 2  # the header and the first run
    assert not (out / "summary.md").exists()
    r = sa.bench(str(suite), out, jobs=1)
    assert r["manifest"]["complete"] is True and list(r["results"]["status"]) == ["ok"] * 4


def test_ctrl_c_stops_a_tuning(tmp_path):
    Interrupter.sent = False
    sa.register_compensator(Interrupter, name="tune_interrupter", params={"gain": 0.0})
    cfg = sa.Config.default().set("simulate.time_scale", 0.25).set("compensator.name", "tune_interrupter")
    for s in ['tune.parameters=["compensator.gain"]', "tune.lower=[-1.0]", "tune.upper=[1.0]",
              'tune.objectives=["tracking"]', "tune.weights=[1.0]", "tune.max_evaluations=50",
              "tune.validation_records=[]", "tune.validation_specimens=[]"]:
        cfg.set(s)
    with pytest.raises(KeyboardInterrupt, match="tune interrupted"):
        sa.tune(cfg)
    assert Interrupter.sent
    # and the next call tunes to its end (nothing presses Ctrl-C now)
    r = sa.tune(cfg.set("tune.max_evaluations", 3))
    assert r["evaluations"] == 3


def test_a_huge_sample_is_refused_without_killing_the_interpreter(tmp_path):
    """A finite 1e308 in a record made identify segfault (in Ceres' covariance), killing
    Python with it; it is a ValueError naming the sample now."""
    lines = ["Time,Drive,Acc,DP"] + [f"{k / 1000.0},{np.sin(0.3 * k)},{np.cos(0.2 * k)},{np.sin(0.1 * k)}"
                                    for k in range(4000)]
    lines[101] = "0.1,1e308,0.5,0.5"
    (tmp_path / "huge.csv").write_text("\n".join(lines) + "\n")
    cfg_file = tmp_path / "identify.toml"
    cfg_file.write_text(IDENTIFY.format(data=tmp_path / "huge.csv"))
    with pytest.raises(ValueError, match=r"channel 'drive' is 1e\+308 1 \(1e\+308 1\) at sample 101 \(line 102\), "
                                         r"beyond the 1e\+100 1 a fit takes"):
        sa.identify(sa.Config.from_toml(cfg_file))


def test_bench_refuses_a_negative_number_of_jobs(tmp_path):
    with pytest.raises(ValueError, match=r"jobs = -1 must be 0 \(every core\) or a whole number in \[1, 1024\]"):
        sa.bench(str(SOURCE / "tests" / "data" / "suite_tiny.toml"), tmp_path / "b", jobs=-1)
    assert not (tmp_path / "b").exists()


def test_a_line_break_in_a_set_value_is_refused():
    with pytest.raises(ValueError, match="holds a line break: give one key=value per --set"):
        sa.Config.default().set("simulate.amplitude_scale=0.1\nsimulate.time_scale=0.5")
