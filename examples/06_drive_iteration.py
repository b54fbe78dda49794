"""06 (Python twin of 06_drive_iteration.cpp): drive iteration from Python: the default dual
tables with the specimen on El Centro, the 2 x 2 matrix measured from a noise run, the full
iteration against the diagonal one. Checks: the full one tracks within 5 % (J2), the diagonal worse.

    PYTHONPATH=build/python python3 examples/06_drive_iteration.py
"""
import shakearray as sa

full = sa.Config.default().set("iterate.online", "")  # the online inverse is `shakearray iterate`'s report
worst = {}
for mode in ("full", "diagonal"):
    r = sa.iterate(full.copy().set("iterate.mode", mode))
    best = r["runs"][r["best_iteration"]]
    worst[mode] = max(best["nrms_error_pct"])
    print(f"{mode}: TVC alone {max(r['runs'][0]['nrms_error_pct']):.2f} %, best run {r['best_iteration']}: "
          f"worst J2 {worst[mode]:.2f} % ({r['stopped']})")
ok = worst["full"] < 5.0 and worst["diagonal"] > worst["full"]
print("example 06 (Python):", "ok" if ok else "FAILED")
raise SystemExit(0 if ok else 1)
