#!/usr/bin/env python3
"""Draws a command's figures in one Python process, as the command asks for them.

Each line on stdin is a JSON array: a script of tools/ (bode.py, lines.py, suite_figures.py)
and its arguments, as it would be run alone. The script is imported once and its main() run
with those arguments, so that matplotlib is imported once for all of a command's figures
rather than once per figure, and the figures are drawn while the command computes
(experiments/output/figures.hpp, FigureBatch).

After a figure fails, its message goes to stderr, the rest of stdin is read and ignored, and
the process writes "failed INDEX SCRIPT" (the failed job's 0-based index) to stdout and exits
with 1. Otherwise it writes nothing and exits with 0 at the end of stdin.

usage: figures.py < jobs
"""
import importlib
import json
import os
import sys
import traceback

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))


def run(script, args):
    """main() of tools/SCRIPT on ARGS; None on success, else the failure's message."""
    name = os.path.basename(script)
    if not name.endswith(".py") or os.path.dirname(script):
        return f"figures.py: '{script}' is not a script of tools/"
    module = importlib.import_module(name[:-3])
    saved = sys.argv
    sys.argv = [name] + list(args)
    try:
        module.main()
    except SystemExit as e:  # argparse's errors and the scripts' own
        if e.code not in (None, 0):
            return str(e.code) if not isinstance(e.code, int) else f"{name} exited with {e.code}"
    except Exception:  # noqa: BLE001 - any failure of a figure is reported, not raised
        return traceback.format_exc()
    finally:
        sys.argv = saved
        plt.close("all")
    return None


def main():
    failed = None
    for index, line in enumerate(sys.stdin):
        if failed is not None or not line.strip():
            continue
        try:
            job = json.loads(line)
        except json.JSONDecodeError as e:
            job, message = None, f"figures.py: job {index} is not JSON: {e}"
        else:
            message = run(job[0], job[1:]) if isinstance(job, list) and job else "figures.py: an empty job"
        if message is not None:
            print(message, file=sys.stderr, flush=True)
            failed = (index, job[0] if isinstance(job, list) and job else "?")
    if failed is not None:
        print(f"failed {failed[0]} {failed[1]}", flush=True)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
