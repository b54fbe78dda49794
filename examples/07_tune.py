"""07 (Python twin of 07_tune.cpp): tuning from Python: the configured [tune] section (the flat
objective over design_tvc's targets, NLopt), as `shakearray tune` runs it, with the loop's
measures at the start and at the optimum. Checks: the tuned point is feasible and no worse.

    PYTHONPATH=build/python python3 examples/07_tune.py
"""
import shakearray as sa

cfg = sa.Config.default()
t = sa.tune(cfg)
print(f"{t['algorithm']}: objective {t['objective_initial']:.4f} -> {t['objective_final']:.4f} "
      f"in {t['evaluations']} evaluations ({t['stopped']})")
for p in t["parameters"]:
    print(f"  {p['name']}: {p['initial']:.4g} -> {p['final']:.4g} {p['unit']}")
for when in ("initial", "tuned"):
    m = t[when]
    print(f"  {when}: H11 flat within {m['flat']['worst_db']:.2f} dB (worst at {m['flat']['worst_f_hz']:.1f} Hz), "
          f"gain margin {m['gain_margin_db']:.1f} dB")
ok = t["feasible"] and t["objective_final"] <= t["objective_initial"]
print("example 07 (Python):", "ok" if ok else "FAILED")
raise SystemExit(0 if ok else 1)
