"""The figures of docs/CALIBRATION.md, drawn from the measurements that section quotes.

The numbers below are copied from the runs named beside them (their commands are in
docs/CALIBRATION.md and docs/REPRODUCTION.md); this script only draws them, so a rerun of a
measurement means editing its numbers here. Writes into docs/figures/ (or the directory given):

    fig6_dimension_vs_size.png    Fig. 6: d against N (mean +- standard error), the paper's range
    fig8_orientation.png          Figs. 8-9: x/y extent per seed, 1:1 / 2:1 / 3:1 / 3:1 swapped
    fig9_pressure_vs_window.png   Fig. 9: the arrest pressure against the window, the paper's band

usage: python bench/calibration/figures.py [OUT_DIR]
"""
import sys
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

OUT = Path(sys.argv[1]) if len(sys.argv) > 1 else Path(__file__).resolve().parents[2] / "docs" / "figures"

# Each figure draws the adopted set (friction 0.6, Y = 0.75 E, the whole sides' outline, the
# column pumped to breakdown: "The chosen set") in colour and the frictionless set before it
# (until 2026-12-22) in grey, so the older sections that show these figures keep their data.

# Fig. 6 (fig4-cal's 96 m rock cut into N x N): N -> (mean, standard error, runs with a fracture).
# Adopted: `python bench/calibration/fig6_windows.py OUT --sizes 10 20 30 40 50 --seeds 1 2 3 4 5 6`
# (docs/REPRODUCTION.md, Fig. 6 row; 40x40 seed 2 breaks no beam).
FIG6 = {10: (1.133, 0.010, 6), 20: (1.191, 0.006, 6), 30: (1.202, 0.010, 6), 40: (1.208, 0.010, 5),
        50: (1.198, 0.005, 6)}
# The frictionless set (`hydrofrac sweep fig6`, uniform thresholds), and the same fractures over
# the finest (50x50) array's box sizes for every N (`fig6_windows.py`, seeds 1-5).
FIG6_BEFORE = {10: (1.217, 0.030, 5), 20: (1.244, 0.024, 5), 30: (1.255, 0.008, 5), 40: (1.244, 0.0043, 5),
               50: (1.244, 0.0055, 6)}
FIG6_BEFORE_COMMON = {10: (1.131, 0.014, 5), 20: (1.199, 0.012, 5), 30: (1.238, 0.005, 5),
                      40: (1.242, 0.005, 4), 50: (1.249, 0.006, 5)}
PAPER_FIG6 = (1.052, 1.259)

# Figs. 8-9: x/y extent of the fluid fracture per seed. Adopted: 45x45 (`onset_margin.py` /
# `wet_sides_stress.py NAME SEED`; "The fluid outline: whole sides, adopted" and "the column
# pumped to breakdown, adopted": the pumped seeds' values from the latter).
FIG8_XY = {
    "1:1": [1.50, 0.61, 1.60, 0.76, 0.71, 2.02, 1.31, 0.71, 0.69, 1.71],  # seeds 1-10
    "2:1": [2.94, 3.77, 2.11, 4.21, 3.02, 6.95, 2.09, 4.53, 1.41, 3.70,
            3.45, 4.91, 4.14, 1.58, 3.47, 3.18, 2.50, 4.25, 2.42, 4.97],  # seeds 1-20
    "3:1": [4.54, 4.25, 3.91, 3.81, 4.02, 4.83, 3.02, 5.39, 4.62, 4.33,
            4.30, 4.54, 3.90, 3.05, 4.21],  # seeds 1-15
    "3:1 swapped": [0.38, 0.35, 0.19, 0.22, 0.24, 0.35, 0.19, 0.22, 0.23, 0.25, 0.20, 0.21],  # seeds 1-12
}
# The frictionless set at 55x55 (`wet_sides_stress.py NAME SEED 55`).
FIG8_XY_BEFORE = {
    "1:1": [1.39, 1.12, 0.76, 1.12, 0.90, 1.00, 2.73, 1.09, 0.73, 1.71],
    "2:1": [1.67, 2.09, 1.65, 1.95, 0.86, 4.00, 2.23, 1.30, 1.65, 1.34,
            1.67, 1.52, 1.40, 0.95, 1.24, 1.61, 1.30, 2.32, 1.58],
    "3:1": [1.87, 2.11, 2.25, 2.81, 1.67, 2.72, 2.25, 2.11, 2.72, 2.45,
            2.24, 2.80, 1.62, 2.29, 2.37, 2.36, 1.96, 3.34, 2.85],
}

# Fig. 9 (fig8c-cal / fig9-cal, 3:1) and equal stresses (fig8a-cal, 1:1): arrest pressure (MPa)
# per seed of the runs that arrest inside, and the window's mean +- standard error where only
# that was kept. Adopted: 45x45 the fig8c-cal seeds 1-15 but 12 (edge), 85x85 `onset_margin.py
# fig9-cal SEED` seeds 1-11, 105x105 the same with nx=105 ny=105, seeds 1, 4, 5, 6.
FIG9_SEEDS = {
    45: [56.12, 53.65, 56.18, 56.65, 51.83, 54.08, 50.76, 53.10, 54.07, 59.11, 54.94, 54.99, 57.44, 53.47],
    85: [47.87, 48.78, 49.97, 54.38, 49.97, 51.09, 48.70, 53.88, 51.98, 48.59, 54.45],
    105: [51.56, 46.90, 50.64, 48.76],  # seeds 1, 4, 5, 6
}
EQUAL_SEEDS = {45: [56.01, 57.08, 52.93, 53.62, 56.41, 55.62, 53.43, 52.16, 51.12, 54.13]}  # seeds 1-10
# The frictionless set (45x45: the fig8 sweep; larger windows: wet_sides_stress.py).
FIG9_SEEDS_BEFORE = {
    45: [58.2, 58.8, 56.3, 60.2, 60.4, 60.8, 58.2, 56.7, 57.8],  # seeds 1-5, 7-10 (6 reaches the edge)
    55: [58.85, 55.71, 50.57, 56.75, 58.16, 56.44, 56.40, 54.51, 56.32],  # seeds 11-19 (1-10: mean only)
    65: [56.74, 51.93, 51.90, 51.89, 54.13],  # seeds 1-5
    85: [49.55, 48.90, 49.46, 49.01, 44.37, 46.39, 51.02],  # seeds 1-7
}
FIG9_MEAN_BEFORE = {45: (58.6, 0.5, 9), 55: (56.0, 0.55, 19)}
EQUAL_SEEDS_BEFORE = {65: [46.40, 42.58], 85: [40.67, 38.95, 40.32, 41.17]}  # seeds 1-2; 1-4
EQUAL_MEAN_BEFORE = {55: (47.6, 0.8, 10)}
PAPER_FIG9 = (44.5, 5.0)
GREY = "0.6"


def stderr(values):
    values = np.asarray(values, float)
    return values.std(ddof=1) / np.sqrt(len(values))


def _errorbars(ax, table, shift, fmt, color, label, annotate=False, **style):
    n = np.array(sorted(table))
    mean, err, runs = (np.array([table[k][i] for k in n]) for i in range(3))
    ax.errorbar(n + shift, mean, yerr=err, fmt=fmt, color=color, capsize=3, label=label, **style)
    if annotate:
        for x, y, r in zip(n, mean, runs):
            ax.annotate(f"n={r}", (x + shift, y), textcoords="offset points", xytext=(5, -12), fontsize=8,
                        color="0.35")


def fig6(ax):
    _errorbars(ax, FIG6, 0.0, "o-", "C0", "adopted set, each array's own box sizes (mean $\\pm$ s.e.)",
               annotate=True)
    _errorbars(ax, FIG6_BEFORE, -0.6, "o-", GREY, "frictionless set before", alpha=0.8)
    _errorbars(ax, FIG6_BEFORE_COMMON, 0.6, "s--", GREY, "frictionless, the 50x50 array's box sizes for every N",
               mfc="none", alpha=0.8)
    ax.axhspan(*PAPER_FIG6, color="C1", alpha=0.15, label="the paper's range (1.052-1.259)")
    ax.set_xlabel("polygons per side N (the same 96 m rock)")
    ax.set_ylabel("box-counting dimension d")
    ax.set_title("Fig. 6: d against the array size")
    ax.legend(fontsize=7, loc="lower right")


def fig8(ax):
    rng = np.random.default_rng(0)  # horizontal jitter of the points only
    for k, label in enumerate(FIG8_XY):
        for xy, shift, color, alpha in ((FIG8_XY_BEFORE.get(label), -0.22, GREY, 0.5),
                                        (FIG8_XY[label], 0.0, f"C{k}", 0.7)):
            if xy is None:
                continue
            xy = np.asarray(xy)
            ax.scatter(k + shift + 0.06 * rng.standard_normal(len(xy)), xy, s=12, color=color, alpha=alpha)
        xy = np.asarray(FIG8_XY[label])
        ax.errorbar(k + 0.22, np.exp(np.log(xy).mean()), fmt="D", color="k", capsize=4)
    ax.set_yscale("log")
    ax.axhline(1.0, color="0.5", lw=1)
    ax.axhline(1.5, color="k", ls="--", lw=1, label="x/y = 1.5 (the target for 2:1 and 3:1)")
    ax.axhline(1 / 1.5, color="k", ls=":", lw=1, label="x/y = 1/1.5 (the swapped stresses)")
    ax.scatter([], [], s=12, color=GREY, label="frictionless set before, 55x55")
    ax.set_xticks(range(len(FIG8_XY)), [f"$\\sigma_x:\\sigma_y$\n{k}" for k in FIG8_XY])
    ax.set_ylabel("x / y extent of the fluid fracture")
    ax.set_title("Figs. 8-9, adopted set at 45x45: a point per seed\n(diamond: geometric mean)", fontsize=10)
    ax.legend(fontsize=7, loc="lower left")


def _window_series(ax, per_seed, kept_means, color, label, rng, offset=2.0):
    windows = sorted(w for w in per_seed.keys() | kept_means.keys() if len(per_seed.get(w, ())) or w in kept_means)
    for w in windows:
        seeds = np.asarray(per_seed.get(w, ()))
        if len(seeds):
            ax.scatter(w + 0.6 * rng.standard_normal(len(seeds)), seeds, s=14, color=color, alpha=0.6)
    means = []
    for w in windows:
        seeds = per_seed.get(w, ())
        if w in kept_means:
            means.append(kept_means[w])
        else:
            means.append((np.mean(seeds), stderr(seeds) if len(seeds) > 1 else 0.0, len(seeds)))
    ax.errorbar([w + offset for w in windows], [m[0] for m in means], yerr=[m[1] for m in means], fmt="D-",
                color=color, mec="k", capsize=4, label=label)
    for w, m in zip(windows, means):
        ax.annotate(f"n={m[2]}", (w + offset, m[0]), textcoords="offset points", xytext=(6, 4), fontsize=8,
                    color="0.35")


def fig9(ax):
    rng = np.random.default_rng(1)
    _window_series(ax, FIG9_SEEDS_BEFORE, FIG9_MEAN_BEFORE, GREY, "frictionless set before: 3:1", rng)
    _window_series(ax, EQUAL_SEEDS_BEFORE, EQUAL_MEAN_BEFORE, "0.8", "frictionless set before: 1:1", rng)
    _window_series(ax, FIG9_SEEDS, {}, "C0", "3:1 (Fig. 9), adopted: seeds, mean $\\pm$ s.e.", rng)
    _window_series(ax, EQUAL_SEEDS, {}, "C2", "1:1, adopted: seeds, mean $\\pm$ s.e.", rng, offset=-3.0)
    p, band = PAPER_FIG9
    ax.axhspan(p - band, p + band, color="C1", alpha=0.15, label="the paper: 44.5 $\\pm$ 5 MPa")
    ax.axhline(34.5, color="0.5", ls=":", lw=1, label="$\\sigma_y$ = 34.5 MPa (closure stress)")
    ax.set_xlim(40, max(FIG9_SEEDS) + 8)
    ax.set_xlabel("window N x N (polygons of 4.8 m)")
    ax.set_ylabel("arrest pressure (MPa)")
    ax.set_title("Fig. 9: arrest pressure against the window")
    ax.legend(fontsize=7, loc="lower left")


if __name__ == "__main__":
    OUT.mkdir(parents=True, exist_ok=True)
    for name, draw in (("fig6_dimension_vs_size", fig6), ("fig8_orientation", fig8),
                       ("fig9_pressure_vs_window", fig9)):
        fig, ax = plt.subplots(figsize=(6.0, 4.4), layout="constrained")
        draw(ax)
        ax.grid(alpha=0.3)
        fig.savefig(OUT / f"{name}.png", dpi=110)
        plt.close(fig)
        print(OUT / f"{name}.png")
