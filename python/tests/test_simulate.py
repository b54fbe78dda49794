"""simulate(): zero-copy time histories, the CLI's metrics, records in memory, threads."""

import json
import sys
import threading
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np
import pytest

import shakearray as sa

# El Centro compressed to a quarter of its length: short runs.
QUICK = "simulate.time_scale=0.25"


def quick():
    return sa.Config.default().set(QUICK)


def test_a_time_history_is_a_view_of_the_simulators_buffer():
    run = sa.simulate(quick())
    assert run.status == "ok"
    n = run.n_tables * 9
    assert run.data.shape == (run.samples, n) and len(run) == run.samples
    assert run.channels[:3] == ["table1.reference_acceleration_m_s2", "table1.reference_displacement_m",
                                "table1.displacement_m"]
    a = run["table2.acceleration_m_s2"]
    col = run.channels.index("table2.acceleration_m_s2")
    # no copy: the channel is a strided view into the one buffer, which stays where it is
    assert np.shares_memory(a, run.data)
    assert a.strides == (8 * n,)
    assert run.data.ctypes.data == run.data.ctypes.data
    assert a.ctypes.data == run.data.ctypes.data + 8 * col
    np.testing.assert_array_equal(a, run.data[:, col])
    assert not run.data.flags.writeable and not a.flags.writeable
    # the views keep the run alive
    del run
    assert np.isfinite(a).all() and np.max(np.abs(a)) > 0.1
    with pytest.raises(KeyError, match="no channel 'table3.acceleration_m_s2'"):
        sa.simulate(quick())["table3.acceleration_m_s2"]


def test_metrics_and_time_history_equal_the_clis(cli, tmp_path):
    out = tmp_path / "sim"
    cli("simulate", "--no-plots", "--out", str(out), "--set", QUICK, "--set", "compensator.name=ffc")
    cli_metrics = json.loads((out / "metrics.json").read_text())
    run = sa.simulate(quick().set("compensator.name", "ffc"))
    py_metrics = run.metrics
    assert py_metrics["status"] == cli_metrics["status"] == "ok"
    for mine, theirs in zip(py_metrics["tables"], cli_metrics["tables"], strict=True):
        for key in ("nrms_error_percent_J2", "normalized_peak_error_percent_J3", "time_delay_ms_J1"):
            assert mine["acceleration"][key] == pytest.approx(theirs["acceleration"][key], rel=1e-9)
    # time_history.csv: every log_decimation-th row, 8 significant digits
    header = (out / "time_history.csv").read_text().split("\n", 1)[0].split(",")
    csv = np.loadtxt(out / "time_history.csv", delimiter=",", skiprows=1)
    step = sa.Config.default().to_dict()["simulate"]["log_decimation"]
    assert csv.shape[0] == -(-run.samples // step)
    np.testing.assert_allclose(csv[:, 0], run.t[::step], rtol=0, atol=5.1e-8)  # t_s has 7 decimals
    for name in run.channels:
        theirs = csv[:, header.index(name)]
        mine = run[name][::step]
        assert np.max(np.abs(mine - theirs)) <= 1e-7 * max(np.max(np.abs(mine)), 1e-300)


def test_a_record_in_memory_runs_as_the_same_record_in_a_file(tmp_path):
    dt = 0.01
    t = np.arange(0, 6.0, dt)
    acc = 0.5 * np.sin(2 * np.pi * 1.5 * t) * np.minimum(1.0, t / 2.0)  # m/s^2
    path = tmp_path / "sine.txt"
    path.write_text("".join(f"{ti!r} {ai!r}\n" for ti, ai in zip(t, acc)))
    cfg = sa.Config.default().set("simulate.record_unit", "m/s2")
    from_file = sa.simulate(cfg, record=path)
    from_array = sa.simulate(cfg, record=(dt, acc))
    assert from_file.samples == from_array.samples > 4096 * 6
    np.testing.assert_array_equal(from_file.data, from_array.data)
    for bad in ((0.0, acc), (dt, acc[:1]), (dt, np.array([0.0, np.inf, 0.0])), 3.0):
        with pytest.raises(ValueError):
            sa.simulate(cfg, record=bad)


def test_a_bad_record_raises_the_clis_message(cli, tmp_path):
    missing = tmp_path / "missing.at2"
    p = cli("simulate", "--no-plots", "--out", str(tmp_path / "out"), "--set", f"simulate.record={missing}", expect=1)
    with pytest.raises(ValueError) as e:
        sa.simulate(sa.Config.default(), record=missing)
    assert p.stderr.strip() == "shakearray: error: " + str(e.value)
    bad = tmp_path / "bad.txt"
    bad.write_text("0.0 0.1\n0.01 zero\n")
    p = cli("simulate", "--no-plots", "--out", str(tmp_path / "out"), "--set", f"simulate.record={bad}", expect=1)
    with pytest.raises(ValueError) as e:
        sa.simulate(sa.Config.default(), record=str(bad))
    assert p.stderr.strip() == "shakearray: error: " + str(e.value)
    assert "bad.txt:2: 'zero' is not a number" in str(e.value)


def test_a_run_that_diverges_returns_with_its_status():
    class Unstable:
        required_signals = ["measured_acceleration"]

        def step(self, s):
            return 1.0 * s["measured_acceleration"]  # positive feedback of 1/(m/s^2)

    cfg = quick().set("safety.fallback", False)
    run = sa.simulate(cfg, compensator=Unstable())
    assert run.status == "diverged" and "diverged" in run.message
    assert 0 < run.samples < sa.simulate(quick()).samples


def test_threads_run_in_parallel_and_give_the_serial_results():
    masses = [6000, 9000, 12000, 15000]
    cfgs = [quick().set("compensator.name", "ffc").set("specimen.mass_kg", m) for m in masses]
    serial = [sa.simulate(c).data for c in cfgs]
    with ThreadPoolExecutor(max_workers=2) as pool:
        parallel = [r.data for r in pool.map(sa.simulate, cfgs)]
    for a, b in zip(serial, parallel, strict=True):
        np.testing.assert_array_equal(a, b)
    assert not np.array_equal(serial[0], serial[1])
    # The interpreter's lock is free while a run goes: this thread counts meanwhile, at
    # a good part of its own rate. (Were the lock held, it would count for a switch
    # interval, 1 ms, at most.)
    sys.setswitchinterval(0.001)
    rate, t0 = 0, time.perf_counter()
    while time.perf_counter() - t0 < 0.1:
        rate += 1
    rate /= time.perf_counter() - t0
    done, took = threading.Event(), []

    def work():
        t = time.perf_counter()
        sa.simulate(sa.Config.default().set("compensator.name", "ffc"))
        took.append(time.perf_counter() - t)
        done.set()

    worker = threading.Thread(target=work)
    count = 0
    worker.start()
    while not done.is_set():
        count += 1
    worker.join()
    assert count > 0.1 * rate * took[0], f"{count} iterations in {took[0]:.3f} s at {rate:.3g}/s: the lock was held"
