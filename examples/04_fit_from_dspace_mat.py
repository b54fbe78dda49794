"""04 (Python twin of 04_fit_from_dspace_mat.cpp): a fit from a dSPACE ControlDesk recording
(.mat), channels picked from the recorder's struct by Name or by Path, fitted as in example
03. Checks: the truth (gain 1.01, 7 Hz, 3.5 ms beyond the hold), and the same fit by Path.

The recording is datasets/lab/dspace_chirp_synthetic.mat (datasets/lab/make_dspace_chirp.m).
    PYTHONPATH=build/python python3 examples/04_fit_from_dspace_mat.py
"""
import shakearray as sa


def fit_with_command(column):
    return sa.identify(sa.Config.from_text(f"""
[identify]
data = "lab/dspace_chirp_synthetic.mat"
kind = "transfer"
input = "xc"
outputs = ["x"]
poles = 1
band_hz = [0.5, 20.0]
[identify.channels.xc]
column = "{column}"
role = "reference"
unit = "mm"
[identify.channels.x]
column = "x_meas"
role = "displacement"
unit = "mm"
"""))


by_name = fit_with_command("x_cmd")
by_path = fit_with_command("Model Root/Controller/Command [mm]")
gain, pole_hz, delay_s = by_name["gain"], by_name["poles"][0]["frequency_hz"], by_name["delay_s"]
print(f"fit: gain {gain:.4f} (truth 1.01), pole {pole_hz:.3f} Hz (7), delay {1e3 * delay_s:.2f} ms beyond the hold "
      f"(3.5); {by_name['data']['format']}, {by_name['data']['samples']} samples")
ok = (abs(gain / 1.01 - 1) < 0.005 and abs(pole_hz / 7 - 1) < 0.01 and abs(delay_s - 0.0035) < 0.25e-3
      and by_path["gain"] == gain and by_path["delay_s"] == delay_s)
print("example 04 (Python):", "ok" if ok else "FAILED")
raise SystemExit(0 if ok else 1)
