"""What Python costs: a compensator written in Python against its C++ twin, and runs in
threads against runs in a row. Prints one line per measurement, with the machine.

    PYTHONPATH=build/python /usr/bin/python3 bench/python_bench.py

The runs are El Centro with the Section 4 specimen (the built-in default), 228 312 ticks
at 4096 Hz; every time is the best of three.
"""
import os
import platform
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor

import numpy as np

import shakearray as sa


def best(f, repeat=3):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        r = f()
        times.append(time.perf_counter() - t)
    return min(times), r


class Zero:
    required_signals = ["measured_acceleration"]

    def step(self, s):
        return (0.0, 0.0)


class FfcTwin:
    """The C++ FFC's discrete realization, stepped in numpy."""

    def __init__(self):
        cpp = sa.create_compensator("ffc")
        self.Ad, self.Bd, self.Cd, self.Dd, self.inputs, self.outputs = cpp.discrete_realization()
        self.required_signals = cpp.required_signals
        self.reset()

    def reset(self):
        self.z = np.zeros(self.Ad.shape[0])

    def step(self, s):
        u = s.values.ravel()[self.inputs]
        y = self.Cd @ self.z + self.Dd @ u
        self.z = self.Ad @ self.z + self.Bd @ u
        out = np.zeros(2)
        np.add.at(out, self.outputs, y)
        return out


def main():
    cpu = next((l.split(":", 1)[1].strip() for l in open("/proc/cpuinfo") if l.startswith("model name")), "?")
    print(f"machine: {cpu}, {os.cpu_count()} cores, Python {platform.python_version()}, shakearray {sa.__version__}")
    base = sa.Config.default()
    ffc = base.copy().set("compensator.name", "ffc")
    t_tvc, r = best(lambda: sa.simulate(base))
    ticks = r.samples
    t_ffc, _ = best(lambda: sa.simulate(ffc))
    t_zero, _ = best(lambda: sa.simulate(base, compensator=Zero()))
    t_twin, _ = best(lambda: sa.simulate(base, compensator=FfcTwin()))
    us = lambda t: 1e6 * t / ticks
    print(f"TVC alone:                {t_tvc:6.3f} s  {us(t_tvc):6.2f} us/tick")
    print(f"TVC + FFC (C++):          {t_ffc:6.3f} s  {us(t_ffc):6.2f} us/tick")
    print(f"TVC + Python, zeros:      {t_zero:6.3f} s  {us(t_zero):6.2f} us/tick  (+{us(t_zero - t_tvc):.2f} us/tick: the call)")
    print(f"TVC + FFC in numpy:       {t_twin:6.3f} s  {us(t_twin):6.2f} us/tick  (+{us(t_twin - t_ffc):.2f} us/tick over C++)")
    cfgs = [ffc.copy().set("specimen.mass_kg", m) for m in (6000, 9000, 12000, 15000)]
    t_serial, _ = best(lambda: [sa.simulate(c) for c in cfgs])
    with ThreadPoolExecutor(max_workers=os.cpu_count()) as pool:
        t_threads, _ = best(lambda: list(pool.map(sa.simulate, cfgs)))
    print(f"4 FFC runs in a row:      {t_serial:6.3f} s")
    print(f"4 FFC runs, {os.cpu_count()} threads:   {t_threads:6.3f} s  (x{t_serial / t_threads:.2f})")
    # A Python compensator in a suite (its runs one at a time in the suite's workers, each
    # worker keeping its Python thread state), against the same run in simulate.
    sa.register_compensator(FfcTwin, name="bench_ffc_twin", params={})
    t_sim, _ = best(lambda: sa.simulate(base.copy().set("compensator.name", "bench_ffc_twin")))
    with tempfile.TemporaryDirectory() as d:
        suite = os.path.join(d, "suite.toml")
        with open(suite, "w") as f:
            f.write('[suite]\nname = "py"\n[axes]\ncompensators = [{ name = "bench_ffc_twin" }, '
                    '{ label = "again", name = "bench_ffc_twin" }]\n')
        for jobs in (1, 2):
            t_bench, _ = best(lambda: sa.bench(suite, os.path.join(d, f"out{jobs}_{time.perf_counter_ns()}"), jobs=jobs))
            print(f"FFC in numpy, bench jobs={jobs}: {t_bench / 2:6.3f} s a run against {t_sim:.3f} s in simulate "
                  f"(x{t_bench / 2 / t_sim:.2f})")


if __name__ == "__main__":
    main()
