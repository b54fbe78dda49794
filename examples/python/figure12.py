"""The seed paper's Figure 12: H12, table 2's acceleration per table 1's reference, under TVC
and under TVC + FFC, with the Section 4 specimen (the built-in default).

    PYTHONPATH=build/python /usr/bin/python3 examples/python/figure12.py [figure12.png]
"""
import sys

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt
import numpy as np

import shakearray as sa

f = np.geomspace(0.4, 50.0, 500)
fig, (mag, phase) = plt.subplots(2, 1, sharex=True, figsize=(7, 6))
for label, cfg in [("TVC", sa.Config.default()), ("TVC + FFC", sa.Config.default().set("compensator.name", "ffc"))]:
    _, H = sa.frequency_response(cfg, f)
    h12 = H[1, 0]  # H[i, j]: table i+1 per reference of table j+1
    mag.semilogx(f, 20 * np.log10(np.abs(h12)), label=label)
    phase.semilogx(f, np.degrees(np.unwrap(np.angle(h12))), label=label)
    k = np.argmax(np.abs(h12))
    print(f"{label}: H12 peak {20 * np.log10(np.abs(h12[k])):.2f} dB at {f[k]:.2f} Hz")
mag.set(ylabel="|H12| [dB]", title="Figure 12: interaction of the dual tables through the specimen")
phase.set(xlabel="frequency [Hz]", ylabel="phase [deg]")
for ax in (mag, phase):
    ax.grid(True, which="both", alpha=0.3)
    ax.legend()
fig.savefig(sys.argv[1] if len(sys.argv) > 1 else "figure12.png", dpi=120, bbox_inches="tight")
