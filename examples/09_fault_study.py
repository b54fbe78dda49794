"""09 (Python twin of 09_fault_study.cpp): a fault study: table 1's delta-P sensor, which FFC
reads and TVC does not, sticks at 10 bar 3 s into the strong motion; FFC with its fallback
against FFC without it. Checks: the fallback within 0.1 s of the onset, and it helps.

    PYTHONPATH=build/python python3 examples/09_fault_study.py
"""
import shakearray as sa

FAULT = {"fault.dp.table": 1, "fault.dp.sensor": "delta_p", "fault.dp.type": "stuck", "fault.dp.value": 1.0e6,
         "fault.dp.onset_s": 3.0}


def run(compensator, fault, fallback):
    cfg = sa.Config.default().set("compensator.name", compensator).set("simulate.sensor_noise", True)
    cfg.set("safety.fallback", fallback)
    for k, v in (FAULT.items() if fault else ()):
        cfg.set(k, v)
    return sa.simulate(cfg)


def j2(r):
    return max(t["acceleration"]["nrms_error_percent_J2"] for t in r.metrics["tables"])


runs = {"TVC alone": run("none", False, True), "FFC, no fault": run("ffc", False, True),
        "FFC, fallback": run("ffc", True, True), "FFC, no fallback": run("ffc", True, False)}
for name, r in runs.items():
    print(f"{name:<17} {r.status}, J2 {j2(r):.2f} %")
    for e in r.metrics["events"]:
        print("   ", e["text"])
events = runs["FFC, fallback"].metrics["events"]
onset = [e["t_s"] for e in events if e["kind"] == "fault"]
fell_back = [e["t_s"] for e in events if e["kind"] == "fallback"]
without = runs["FFC, no fallback"]
ok = (onset and fell_back and 0 <= fell_back[0] - onset[0] < 0.1 and runs["FFC, fallback"].status == "ok"
      and (without.status == "diverged" or j2(without) > j2(runs["FFC, fallback"])))
print("example 09 (Python):", "ok" if ok else "FAILED")
raise SystemExit(0 if ok else 1)
