"""02 (Python twin of 02_lead_plugin.cpp): a compensator of your own as a plugin file, used by
every subcommand: `python3 -m shakearray simulate --plugin 02_lead_plugin.py --set
compensator.name=py_lead` (and freq, bench, tune, iterate; docs/python.md).

The compensator: a phase lead on TVC's drive, u = L(s) u_tvc, L(s) = (s/w_z + 1)/(s/w_p + 1),
so its correction is (L - 1) u_tvc, stepped in numpy from its Tustin discretization, which it
declares (so that freq and the suite's frequency columns take it exactly). Run as a script,
it runs the tool on itself. Checks: simulate, freq and bench run it; the lead changes the run;
its conformance passes, the step and the declared realization agreeing.
    PYTHONPATH=build/python python3 examples/02_lead_plugin.py
"""
import numpy as np

import shakearray as sa


class PyLead:
    required_signals = ["tvc_drive"]

    def __init__(self, zero_hz=30.0, pole_hz=45.0):
        if not pole_hz > zero_hz:
            raise ValueError("compensator.pole_hz must be above zero_hz (a lead)")
        self.wz, self.wp = 2 * np.pi * zero_hz, 2 * np.pi * pole_hz

    def configure(self, context):
        n, dt = context["n_tables"], context["dt_s"]
        k = self.wp / self.wz - 1.0
        # L - 1 = k s / (s + w_p): x' = -w_p x + u, c = -k w_p x + k u, per table; then Tustin
        a, b, c, d = -self.wp, 1.0, -k * self.wp, k
        q = 1.0 / (1.0 - a * dt / 2)
        self.ad, self.bd, self.cd, self.dd = q * (1 + a * dt / 2), q * b * dt, c, d + c * q * b * dt / 2
        self.column = sa.SIGNALS.index("tvc_drive")
        eye = np.eye(n)
        self.realization = {"A": self.ad * eye, "B": self.bd * eye, "C": self.cd * eye, "D": self.dd * eye,
                            "inputs": [f"table{i + 1}.tvc_drive" for i in range(n)],
                            "outputs": [f"table{i + 1}.drive_correction" for i in range(n)], "discrete": True}
        self.x = np.zeros(n)

    def reset(self):
        self.x[:] = 0.0

    def step(self, signals):
        u = signals.values[:, self.column]
        y = self.cd * self.x + self.dd * u
        self.x = self.ad * self.x + self.bd * u
        return y


sa.register_compensator(PyLead, name="py_lead", summary="a phase lead on TVC's drive (example 02, a Python plugin)",
                        params={"zero_hz": {"default": 30.0, "unit": "Hz", "min": 0.0, "help": "the lead's zero"},
                                "pole_hz": {"default": 45.0, "unit": "Hz", "min": 0.0, "help": "the lead's pole"}})

if __name__ == "__main__":
    import os
    import subprocess
    import sys
    import tempfile

    def tool(*args):
        p = subprocess.run([sys.executable, "-m", "shakearray", *args, "--no-plots", "--plugin", os.path.abspath(__file__)],
                           capture_output=True, text=True)
        print(p.stdout.strip().splitlines()[-1] if p.stdout.strip() else p.stderr.strip())
        return p.returncode

    with tempfile.TemporaryDirectory() as tmp:
        quick = ["--set", "simulate.time_scale=0.25"]
        rc = [tool("simulate", "--set", "compensator.name=py_lead", *quick, "--out", f"{tmp}/run"),
              tool("freq", "--set", "compensator.name=py_lead", "--set", "freq.points=5", "--out", f"{tmp}/freq")]
        with open(f"{tmp}/s.toml", "w") as f:
            f.write('[suite]\nname = "p"\nset = ["simulate.time_scale=0.25"]\n[axes]\n'
                    'compensators = [{ label = "tvc", name = "none" }, { label = "lead", name = "py_lead" }]\n')
        rc.append(tool("bench", "--suite", f"{tmp}/s.toml", "--jobs", "2", "--out", f"{tmp}/bench"))
        rows = [r.split(",") for r in open(f"{tmp}/bench/results.csv").read().splitlines()] if rc[-1] == 0 else [[]]
    j2 = [r[rows[0].index("j2_nrms_pct")] for r in rows[1:]]  # TVC's row and the lead's
    conformance = sa.conformance(PyLead, n_tables=[2])
    print(conformance["text"], end="")
    ok = rc == [0, 0, 0] and len(j2) == 2 and j2[0] != j2[1] and conformance["passed"] \
        and "views agree: ok" in conformance["text"]
    print("example 02 (Python):", "ok" if ok else "FAILED")
    raise SystemExit(0 if ok else 1)
