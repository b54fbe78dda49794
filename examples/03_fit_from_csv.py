"""03 (Python twin of 03_fit_from_csv.cpp): a fit from your DAQ's CSV: the channels mapped by
name and unit, a transfer fitted from the command to the measured displacement, and the fit
checked against the record's known truth (gain 1.01, a 7 Hz lag, 3.5 ms beyond the hold).

The CSV is made here with numpy from the shipped MTS export (datasets/lab/, its truth in
datasets/SOURCES.md): a time column and the two channels in mm, as a lab's CSV holds them.
    PYTHONPATH=build/python python3 examples/03_fit_from_csv.py
"""
import os
import tempfile
from pathlib import Path

import numpy as np

import shakearray as sa

export = Path(__file__).resolve().parents[1] / "datasets" / "lab" / "mts_daq_chirp_synthetic.txt"
# rows "n, date time, CHANNEL0, CHANNEL1, CHANNEL2[, events]" in volts at 10 mm/V, 1 ms apart
volts = np.loadtxt(export, delimiter=",", skiprows=8, usecols=(2, 3, 4))
with tempfile.TemporaryDirectory() as tmp:
    csv = os.path.join(tmp, "chirp.csv")
    t = np.arange(len(volts)) * 1e-3
    np.savetxt(csv, np.column_stack([t, 10 * volts[:, 2], 10 * volts[:, 0]]), delimiter=",", fmt="%.10g",
               header="time_s,command_mm,displacement_mm", comments="")
    fit = sa.identify(sa.Config.from_text(f"""
[identify]
data = "{csv}"
time = "time_s"
kind = "transfer"
input = "xc"
outputs = ["x"]
poles = 1
band_hz = [0.5, 20.0]
[identify.channels.xc]
column = "command_mm"
role = "reference"
unit = "mm"
[identify.channels.x]
column = "displacement_mm"
role = "displacement"
unit = "mm"
"""))
gain, pole_hz, delay_s = fit["gain"], fit["poles"][0]["frequency_hz"], fit["delay_s"]
print(f"fit: gain {gain:.4f} (truth 1.01), pole {pole_hz:.3f} Hz (7), delay {1e3 * delay_s:.2f} ms beyond the hold (3.5)")
ok = abs(gain / 1.01 - 1) < 0.005 and abs(pole_hz / 7 - 1) < 0.01 and abs(delay_s - 0.0035) < 0.25e-3
print("example 03 (Python):", "ok" if ok else "FAILED")
raise SystemExit(0 if ok else 1)
