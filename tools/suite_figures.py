#!/usr/bin/env python3
"""Figures of a benchmark suite's results.csv (experiments/suite/suite.hpp).

heatmap: one panel per compensator, the median of METRIC over the runs of STUDY at each
         (alpha_pct, gamma_pct), the other axes pooled; runs that did not complete
         (unstable, interlock, diverged) are left out and a cell with none is hatched.
box:     one box per compensator of METRIC over every completed run (ok or saturated)
         with a value; the number of runs left out as unstable is printed under each box.
faults:  a grid of fault (rows) by compensator (columns), each cell split by the fault's
         onset: its colour the run's outcome (stable within the limits, an interlock
         tripped, diverged, refused or unstable before the run), its text how long the
         compensator's fallback took to detect the fault.

usage: suite_figures.py heatmap --csv FILE --out PNG --metric COL --label TEXT --study NAME
       suite_figures.py box --csv FILE --out PNG --metric COL --label TEXT
       suite_figures.py faults --csv FILE --out PNG
"""
import argparse
import csv
import math

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import LogNorm, Normalize  # noqa: E402

COMPLETED = ("ok", "saturated")


def read(path):
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


def number(text):
    try:
        v = float(text)
    except ValueError:
        return math.nan
    return v


def compensators(rows):
    seen = []
    for r in rows:
        if r["compensator"] not in seen:
            seen.append(r["compensator"])
    return seen


def heatmap(a, rows):
    rows = [r for r in rows if r["study"] == a.study]
    comps = compensators(rows)
    alphas = sorted({number(r["alpha_pct"]) for r in rows})
    gammas = sorted({number(r["gamma_pct"]) for r in rows})
    grids = []
    for c in comps:
        g = np.full((len(alphas), len(gammas)), np.nan)
        for i, al in enumerate(alphas):
            for j, ga in enumerate(gammas):
                vals = [number(r[a.metric]) for r in rows
                        if r["compensator"] == c and number(r["alpha_pct"]) == al
                        and number(r["gamma_pct"]) == ga and r["status"] in COMPLETED]
                vals = [v for v in vals if not math.isnan(v)]
                if vals:
                    g[i, j] = float(np.median(vals))
        grids.append(g)
    finite = np.concatenate([g[np.isfinite(g)] for g in grids]) if grids else np.array([])
    vmin, vmax = (float(finite.min()), float(finite.max())) if finite.size else (0.0, 1.0)
    # A log scale where the values span decades (a run gone wild beside the rest).
    log = finite.size > 0 and vmin > 0 and vmax / vmin > 30
    norm = LogNorm(vmin=vmin, vmax=vmax) if log else Normalize(vmin=vmin, vmax=vmax)
    n = len(comps)
    cols = min(3, n)
    rows_n = int(math.ceil(n / cols))
    fig, axes = plt.subplots(rows_n, cols, figsize=(3.4 * cols + 1.4, 2.9 * rows_n + 0.8), squeeze=False,
                             constrained_layout=True)
    im = None
    for k, (c, g) in enumerate(zip(comps, grids)):
        ax = axes[k // cols][k % cols]
        im = ax.imshow(g, origin="lower", cmap="viridis", norm=norm, aspect="auto")
        ax.set_facecolor("#dddddd")
        for i in range(len(alphas)):
            for j in range(len(gammas)):
                if np.isfinite(g[i, j]):
                    ax.text(j, i, f"{g[i, j]:.3g}", ha="center", va="center", fontsize=7,
                            color="white" if norm(g[i, j]) < 0.5 else "black")
                else:
                    ax.text(j, i, "none", ha="center", va="center", fontsize=7, color="red")
        ax.set_xticks(range(len(gammas)), [f"{v:g}" for v in gammas])
        ax.set_yticks(range(len(alphas)), [f"{v:g}" for v in alphas])
        if k // cols == rows_n - 1 or k + cols >= n:
            ax.set_xlabel("γ, force sensor error [%]")
        if k % cols == 0:
            ax.set_ylabel("α, acceleration error [%]")
        ax.set_title(c, fontsize=10)
    for k in range(n, rows_n * cols):
        axes[k // cols][k % cols].axis("off")
    if im is not None:
        fig.colorbar(im, ax=axes, shrink=0.8, label=a.label)
    fig.suptitle(f"{a.label}: median over the study '{a.study}'" + (" (log colour scale)" if log else "")
                 + "; 'none': no completed run", fontsize=11)
    fig.savefig(a.out, dpi=110)


def box(a, rows):
    comps = compensators(rows)
    data, unstable = [], []
    for c in comps:
        vals = [number(r[a.metric]) for r in rows if r["compensator"] == c and r["status"] in COMPLETED]
        data.append([v for v in vals if not math.isnan(v)])
        unstable.append(sum(1 for r in rows if r["compensator"] == c and r["status"] == "unstable"))
    fig, ax = plt.subplots(figsize=(max(6.0, 1.0 * len(comps) + 2.0), 4.6))
    shown = [d if d else [math.nan] for d in data]
    ax.boxplot(shown, showfliers=True, whis=(0, 100))
    ax.set_xticks(range(1, len(comps) + 1), [f"{c}\n{u} unstable" for c, u in zip(comps, unstable)],
                  fontsize=8, rotation=0)
    ax.set_ylabel(a.label)
    values = [v for d in data for v in d]
    if values and min(values) > 0 and max(values) / min(values) > 100:
        ax.set_yscale("log")
    ax.grid(True, axis="y", alpha=0.3)
    ax.set_title(f"{a.label} over every completed run (whiskers: min and max)", fontsize=10)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)


# Outcome of one run: (colour index, short text).
OUTCOMES = ["stable, within the limits", "an interlock tripped (indicated or stopped)", "diverged",
            "not run (unstable or refused)"]
OUTCOME_COLOURS = ["#4caf50", "#ffb300", "#d32f2f", "#9e9e9e"]


def outcome(r):
    if r["status"] in ("unstable", "refused"):
        return 3
    if r["status"] == "diverged":
        return 2
    if r["status"] == "interlock" or r["trip"]:
        return 1
    return 0


def faults(a, rows):
    from matplotlib.patches import Patch, Rectangle
    comps = compensators(rows)
    names, onsets = [], []
    for r in rows:
        if r["fault"] not in names:
            names.append(r["fault"])
        if r["fault_onset_s"] != "-" and r["fault_onset_s"] not in onsets:
            onsets.append(r["fault_onset_s"])
    onsets = sorted(onsets, key=number) or ["-"]
    fig, ax = plt.subplots(figsize=(1.35 * len(comps) + 2.6, 0.42 * len(names) + 1.9))
    for i, f in enumerate(names):
        for j, c in enumerate(comps):
            cell = [r for r in rows if r["fault"] == f and r["compensator"] == c]
            width = 1.0 / max(1, len(cell))
            for k, r in enumerate(sorted(cell, key=lambda r: number(r["fault_onset_s"]))):
                x0 = j + k * width
                ax.add_patch(Rectangle((x0, i), width, 1.0, facecolor=OUTCOME_COLOURS[outcome(r)],
                                       edgecolor="white", linewidth=1.5))
                d, fb = number(r["detect_s"]), number(r["fallback_s"])
                text = (f"{1e3 * d:.0f} ms" if d < 1 else f"{d:.1f} s") if not math.isnan(d) else \
                    ("fb" if not math.isnan(fb) else "")
                ax.text(x0 + width / 2, i + 0.5, text, ha="center", va="center", fontsize=6.5)
    ax.set_xlim(0, len(comps))
    ax.set_ylim(len(names), 0)
    ax.set_xticks([j + 0.5 for j in range(len(comps))], comps, fontsize=8, rotation=20)
    ax.set_yticks([i + 0.5 for i in range(len(names))], names, fontsize=8)
    ax.tick_params(length=0)
    for s in ax.spines.values():
        s.set_visible(False)
    ax.legend(handles=[Patch(color=col, label=lab) for col, lab in zip(OUTCOME_COLOURS, OUTCOMES)],
              loc="upper center", bbox_to_anchor=(0.5, -0.07), ncol=2, fontsize=7.5, frameon=False)
    ax.set_title("Sensor faults on table 1: each cell one run per onset (" + ", ".join(f"{o} s" for o in onsets) +
                 ", left to right);\ntext: the compensator's fallback after the onset (fb: with no fault)",
                 fontsize=9)
    fig.tight_layout()
    fig.savefig(a.out, dpi=110)


def main():
    ap = argparse.ArgumentParser(description=__doc__)
    ap.add_argument("kind", choices=["heatmap", "box", "faults"])
    ap.add_argument("--csv", required=True)
    ap.add_argument("--out", required=True)
    ap.add_argument("--metric", default="")
    ap.add_argument("--label", default="")
    ap.add_argument("--study", default="")
    a = ap.parse_args()
    rows = read(a.csv)
    if a.kind != "faults" and not a.metric:
        raise SystemExit("suite_figures.py: --metric and --label are required for " + a.kind)
    if rows and a.metric and a.metric not in rows[0]:
        raise SystemExit(f"suite_figures.py: no column '{a.metric}' in {a.csv}")
    {"heatmap": heatmap, "box": box, "faults": faults}[a.kind](a, rows)


if __name__ == "__main__":
    main()
