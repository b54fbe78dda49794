"""10: prototyping a compensator in Python: an idea in a dozen lines of numpy (the measured
interaction force F = M_T a_m - A_p p_m, low-passed at 20 Hz, fed to the drive through a
gain), its gain swept on El Centro, the best set beside the paper's FFC and TVC alone.

What it finds: force feedback through a bare gain takes the J2 from 29.7 % (TVC) to 27.3 % at
its best gain; FFC, whose C(s) inverts the table's model, reaches 20.5 %. The model is worth
its cost. Checks: gain 0 is TVC's run to the last digit, the best gain beats TVC alone, and
the prototype passes the conformance suite (a candidate for C++, example 01).
    PYTHONPATH=build/python python3 examples/10_python_prototype.py
"""
import numpy as np

import shakearray as sa


class ForceLowPass:
    required_signals = ["measured_acceleration", "measured_delta_p"]

    def __init__(self, gain_per_n=2e-7, cutoff_hz=20.0):
        self.gain, self.cutoff_hz = gain_per_n, cutoff_hz

    def configure(self, context):
        tables = context["model"]["tables"]
        self.mass = np.array([t["mass_kg"] for t in tables])
        self.area = np.array([t["piston_area_m2"] for t in tables])
        self.a, self.p = sa.SIGNALS.index("measured_acceleration"), sa.SIGNALS.index("measured_delta_p")
        self.alpha = 1.0 - np.exp(-2 * np.pi * self.cutoff_hz * context["dt_s"])  # one-pole low-pass
        self.y = np.zeros(context["n_tables"])

    def reset(self):
        self.y[:] = 0.0

    def step(self, signals):
        v = signals.values
        force = self.mass * v[:, self.a] - self.area * v[:, self.p]
        self.y += self.alpha * (force - self.y)
        return self.gain * self.y


def j2(run):
    assert run.status == "ok", run.message
    return max(t["acceleration"]["nrms_error_percent_J2"] for t in run.metrics["tables"])


cfg = sa.Config.default()
tvc, ffc = j2(sa.simulate(cfg)), j2(sa.simulate(cfg.copy().set("compensator.name", "ffc")))
sweep = {g: j2(sa.simulate(cfg, compensator=ForceLowPass(g))) for g in (0.0, 1e-7, 2e-7, 4e-7, 8e-7)}
best = min(sweep, key=sweep.get)
print("gain [1/N] -> J2 [%]: " + ", ".join(f"{g:g} -> {v:.2f}" for g, v in sweep.items()))
print(f"TVC alone {tvc:.2f} %, the prototype at its best gain ({best:g}) {sweep[best]:.2f} %, FFC {ffc:.2f} %")
conformance = sa.conformance(ForceLowPass)
print(conformance["text"], end="")
ok = sweep[0.0] == tvc and sweep[best] < tvc and conformance["passed"]
print("example 10:", "ok" if ok else "FAILED")
raise SystemExit(0 if ok else 1)
