"""examples/python/figure12.py runs and draws the paper's Figure 12."""

import os
import re
import subprocess
import sys
from pathlib import Path

SOURCE = Path(os.environ.get("SHAKEARRAY_SOURCE_DIR", Path(__file__).resolve().parents[2]))


def test_the_figure12_example_draws_h12_under_tvc_and_ffc(tmp_path):
    png = tmp_path / "figure12.png"
    p = subprocess.run([sys.executable, str(SOURCE / "examples" / "python" / "figure12.py"), str(png)],
                       capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    assert png.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n" and png.stat().st_size > 20000
    peaks = dict(re.findall(r"^(.*): H12 peak (-?[\d.]+) dB at [\d.]+ Hz$", p.stdout, re.M))
    # the values `shakearray paper` reports for Figure 12 (README, the headline table):
    # TVC's peak -4.2 dB at 8.1 Hz; FFC realized leaves a narrow peak of -2.9 dB at 8.9 Hz
    assert abs(float(peaks["TVC"]) - (-4.2)) < 0.05
    assert abs(float(peaks["TVC + FFC"]) - (-2.9)) < 0.1
    assert list(tmp_path.iterdir()) == [png]
