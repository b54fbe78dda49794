"""01 (Python twin of 01_own_compensator.cpp): a compensator of your own in Python, registered
with its parameter, chosen by a config line and run on El Centro: the interaction force
F = M_T a_m - A_p p_m fed back to the drive through a gain. Checks: with gain 0 the run is
TVC's to the last digit, with the default gain it acts, and the conformance suite passes.

    PYTHONPATH=build/python python3 examples/01_own_compensator.py
"""
import numpy as np

import shakearray as sa


class ForceGain:
    required_signals = ["measured_acceleration", "measured_delta_p"]

    def __init__(self, gain_per_n=5e-8):
        self.gain = gain_per_n

    def configure(self, context):
        tables = context["model"]["tables"]
        self.mass = np.array([t["mass_kg"] for t in tables])
        self.area = np.array([t["piston_area_m2"] for t in tables])
        a, p = sa.SIGNALS.index("measured_acceleration"), sa.SIGNALS.index("measured_delta_p")
        self.columns = (a, p)

    def step(self, signals):
        a, p = self.columns
        force = self.mass * signals.values[:, a] - self.area * signals.values[:, p]
        return -self.gain * force


sa.register_compensator(ForceGain, name="py_force_gain", summary="interaction force times a gain",
                        params={"gain_per_n": {"default": 5e-8, "unit": "1/N", "min": 0.0, "help": "drive per newton"}})
j2 = {}
for label, cfg in [("TVC", sa.Config.default()),
                   ("gain 0", sa.Config.default().set("compensator.name", "py_force_gain").set("compensator.gain_per_n", 0.0)),
                   ("gain 5e-8", sa.Config.default().set("compensator.name", "py_force_gain"))]:
    run = sa.simulate(cfg)
    assert run.status == "ok", (label, run.status, run.message)
    j2[label] = run.metrics["tables"][0]["acceleration"]["nrms_error_percent_J2"]
print("table 1 acceleration NRMS error: " + ", ".join(f"{k} {v:.4f} %" for k, v in j2.items()))
conformance = sa.conformance(ForceGain)
print(conformance["text"], end="")
ok = j2["gain 0"] == j2["TVC"] and j2["gain 5e-8"] != j2["TVC"] and conformance["passed"]
print("example 01 (Python):", "ok" if ok else "FAILED")
raise SystemExit(0 if ok else 1)
