"""08 (Python twin of 08_suite_heatmap.cpp): a benchmark suite from Python: three compensators
over a grid of sensor errors (alpha, gamma) into a folder, its summary with the J2 heatmap,
and the results by column as numpy arrays. Checks: 48 rows, the heatmap drawn, FFC below TVC.

    PYTHONPATH=build/python python3 examples/08_suite_heatmap.py
"""
import os
import tempfile

import numpy as np

import shakearray as sa

SUITE = """
[suite]
name = "errors_grid"
[axes]
compensators = [{ label = "tvc", name = "none" }, { label = "ffc", name = "ffc" }, { label = "rfc", name = "rfc" }]
alpha_pct = [0, 5, 10, 15]
gamma_pct = [0, 5, 10, 15]
[[study]]
name = "errors"
vary = ["compensators", "alpha_pct", "gamma_pct"]
"""
with tempfile.TemporaryDirectory() as tmp:
    suite = os.path.join(tmp, "errors_grid.toml")
    with open(suite, "w") as f:
        f.write(SUITE)
    out = sa.bench(suite, os.path.join(tmp, "bench"), jobs=2, plots=True)
    r = out["results"]
    heatmap = os.path.getsize(os.path.join(out["folder"], "heatmap_j2.png"))
compensator = np.array(r["compensator"])  # a text column is a list of strings
exact = (r["alpha_pct"] == 0) & (r["gamma_pct"] == 0)
j2 = {c: float(r["j2_nrms_pct"][exact & (compensator == c)][0]) for c in ("tvc", "ffc", "rfc")}
print(f"{len(r['run'])} rows; alpha = gamma = 0: " + ", ".join(f"{c} {v:.2f} %" for c, v in j2.items()))
worst = {c: float(np.max(r["j2_nrms_pct"][compensator == c])) for c in ("ffc", "rfc")}
print("worst over the grid: " + ", ".join(f"{c} {v:.2f} %" for c, v in worst.items()))
ok = len(r["run"]) == 48 and heatmap > 10000 and j2["ffc"] < j2["tvc"]
print("example 08 (Python):", "ok" if ok else "FAILED")
raise SystemExit(0 if ok else 1)
