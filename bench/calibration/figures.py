"""The figures of docs/CALIBRATION.md, drawn from the measurements that section quotes.

The numbers below are copied from the runs named beside them (their commands are in
docs/CALIBRATION.md and docs/REPRODUCTION.md); this script only draws them, so a rerun of a
measurement means editing its numbers here. Writes into docs/figures/ (or the directory given):

    fig6_dimension_vs_size.png    Fig. 6: d against N (mean +- standard error), the paper's range
    fig8_orientation.png          Figs. 8-9: x/y extent per seed at 55x55, 1:1 / 2:1 / 3:1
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

# Fig. 6 (`hydrofrac sweep fig6` / fig6-thresholds, uniform thresholds, fig4-cal's 96 m rock):
# N -> (mean, standard error, runs with a fracture).
FIG6 = {10: (1.217, 0.030, 5), 20: (1.244, 0.024, 5), 30: (1.255, 0.008, 5), 40: (1.244, 0.0043, 5),
        50: (1.244, 0.0055, 6)}
# The same fractures over the finest (50x50) array's box sizes, 1.01-16.6 m, for every N
# (`python bench/calibration/fig6_windows.py OUT`, seeds 1-5; 40x40 seed 2 has no fracture).
FIG6_COMMON = {10: (1.131, 0.014, 5), 20: (1.199, 0.012, 5), 30: (1.238, 0.005, 5), 40: (1.242, 0.005, 4),
               50: (1.249, 0.006, 5)}
PAPER_FIG6 = (1.052, 1.259)

# Figs. 8-9 at 55x55 (`wet_sides_stress.py NAME SEED 55`): x/y extent of the fluid fracture per seed.
FIG8_XY = {
    "1:1": [1.39, 1.12, 0.76, 1.12, 0.90, 1.00, 2.73, 1.09, 0.73, 1.71],
    "2:1": [1.67, 2.09, 1.65, 1.95, 0.86, 4.00, 2.23, 1.30, 1.65, 1.34,
            1.67, 1.52, 1.40, 0.95, 1.24, 1.61, 1.30, 2.32, 1.58],
    "3:1": [1.87, 2.11, 2.25, 2.81, 1.67, 2.72, 2.25, 2.11, 2.72, 2.45,
            2.24, 2.80, 1.62, 2.29, 2.37, 2.36, 1.96, 3.34, 2.85],
}

# Fig. 9 (fig8c-cal / fig9-cal, 3:1) and equal stresses (fig8a-cal, 1:1): arrest pressure (MPa)
# per seed where it was recorded per seed, and the window's mean +- standard error over all its
# arrests where only that was kept (45x45: the fig8 sweep; larger windows: wet_sides_stress.py).
FIG9_SEEDS = {
    45: [58.2, 58.8, 56.3, 60.2, 60.4, 60.8, 58.2, 56.7, 57.8],  # seeds 1-5, 7-10 (6 reaches the edge)
    55: [58.85, 55.71, 50.57, 56.75, 58.16, 56.44, 56.40, 54.51, 56.32],  # seeds 11-19 (1-10: mean only)
    65: [56.74, 51.93, 51.90, 51.89, 54.13],  # seeds 1-5
    85: [49.55, 48.90, 49.46, 49.01, 44.37, 46.39, 51.02],  # seeds 1-7
}
FIG9_MEAN = {45: (58.6, 0.5, 9), 55: (56.0, 0.55, 19)}
EQUAL_SEEDS = {65: [46.40, 42.58], 85: [40.67, 38.95, 40.32, 41.17]}  # seeds 1-2; 1-4
EQUAL_MEAN = {55: (47.6, 0.8, 10)}
PAPER_FIG9 = (44.5, 5.0)


def stderr(values):
    values = np.asarray(values, float)
    return values.std(ddof=1) / np.sqrt(len(values))


def fig6(ax):
    n = np.array(sorted(FIG6))
    mean, err, runs = (np.array([FIG6[k][i] for k in n]) for i in range(3))
    ax.errorbar(n, mean, yerr=err, fmt="o-", capsize=3, label="each array's own box sizes (mean $\\pm$ s.e.)")
    for x, y, r in zip(n, mean, runs):
        ax.annotate(f"n={r}", (x, y), textcoords="offset points", xytext=(5, -12), fontsize=8, color="0.35")
    common = np.array(sorted(FIG6_COMMON))
    mean, err = (np.array([FIG6_COMMON[k][i] for k in common]) for i in range(2))
    ax.errorbar(common + 0.6, mean, yerr=err, fmt="s--", mfc="none", capsize=3,
                label="the 50x50 array's box sizes for every N (1.0-16.6 m)")
    ax.axhspan(*PAPER_FIG6, color="C1", alpha=0.15, label="the paper's range (1.052-1.259)")
    ax.set_xlabel("polygons per side N (the same 96 m rock)")
    ax.set_ylabel("box-counting dimension d")
    ax.set_title("Fig. 6: d against the array size")
    ax.legend(fontsize=8, loc="lower right")


def fig8(ax):
    rng = np.random.default_rng(0)  # horizontal jitter of the points only
    for k, (label, xy) in enumerate(FIG8_XY.items()):
        xy = np.asarray(xy)
        ax.scatter(k + 0.12 * rng.standard_normal(len(xy)), xy, s=14, color=f"C{k}", alpha=0.7)
        ax.errorbar(k + 0.3, xy.mean(), yerr=stderr(xy), fmt="D", color="k", capsize=4)
    ax.axhline(1.0, color="0.5", lw=1)
    ax.axhline(1.5, color="k", ls="--", lw=1, label="x/y = 1.5 (the target for 2:1 and 3:1)")
    ax.set_xticks(range(len(FIG8_XY)), [f"$\\sigma_x:\\sigma_y$ = {k}" for k in FIG8_XY])
    ax.set_ylabel("x / y extent of the fluid fracture")
    ax.set_title("Figs. 8-9 at 55x55: one point per seed (diamond: mean $\\pm$ s.e.)")
    ax.legend(fontsize=8, loc="upper left")


def _window_series(ax, per_seed, kept_means, color, label, rng):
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
    ax.errorbar([w + 2 for w in windows], [m[0] for m in means], yerr=[m[1] for m in means], fmt="D-",
                color=color, mec="k", capsize=4, label=label)
    for w, m in zip(windows, means):
        ax.annotate(f"n={m[2]}", (w + 2, m[0]), textcoords="offset points", xytext=(6, 4), fontsize=8, color="0.35")


def fig9(ax):
    rng = np.random.default_rng(1)
    _window_series(ax, FIG9_SEEDS, FIG9_MEAN, "C0", "3:1 (Fig. 9): seeds, mean $\\pm$ s.e.", rng)
    _window_series(ax, EQUAL_SEEDS, EQUAL_MEAN, "C2", "1:1: seeds, mean $\\pm$ s.e.", rng)
    p, band = PAPER_FIG9
    ax.axhspan(p - band, p + band, color="C1", alpha=0.15, label="the paper: 44.5 $\\pm$ 5 MPa")
    ax.axhline(34.5, color="0.5", ls=":", lw=1, label="$\\sigma_y$ = 34.5 MPa (closure stress)")
    ax.set_xlim(40, max(FIG9_SEEDS) + 8)
    ax.set_xlabel("window N x N (polygons of 4.8 m)")
    ax.set_ylabel("arrest pressure (MPa)")
    ax.set_title("Fig. 9: arrest pressure against the window")
    ax.legend(fontsize=8, loc="upper right")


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
