"""Fig. 6 with the box sizes fixed in metres: d against N for several windows.

Runs the points of the bundled sweep ``fig6`` (``fig4-cal`` on the same 96 m rock cut into
N x N polygons, its cell and dt; the sweep's own runs give the same fractures), saves each final
fluid boundary as OUT/boundary_N_SEED.npy (a saved one is reused, not rerun), and prints
d (mean +- standard error over the seeds) per N for each window: "own" is each array's own
window (`hf.analysis.box_counting_dimension`'s default: from about one polygon side to a quarter
of the fracture's extent, what the sweep reports); the others are one set of box sizes (12,
log-spaced) for every N: "finest array's" is the own window of the largest N (the medians of its
seeds' smallest and largest sizes; `hydrofrac.reproduce_metrics.finest_window_sizes`, the second
series of `hydrofrac reproduce`'s Fig. 6), "Fig. 5's" the 20 x 20 array's own window.

usage: python bench/calibration/fig6_windows.py OUT [--sizes 10 20 30 40 50] [--seeds 1 2 3 4 5]
"""
import argparse
import json
import time
from pathlib import Path

import numpy as np

import hydrofrac as hf
from hydrofrac import analysis
from hydrofrac.reproduce_metrics import finest_window_sizes

# The sweep's axis (python/hydrofrac/sweeps/fig6.toml): cell and dt per array size.
CELL = {10: 9.6, 20: 4.8, 30: 3.2, 40: 2.4, 50: 1.92}
DT = {10: 1e-4, 20: 1e-4, 30: 5e-5, 40: 3.5e-5, 50: 2.8e-5}
FIXED_WINDOWS = {
    "Fig. 5's (2.4-14.4 m)": (2.4, 14.4),
    "0.5-14.4 m": (0.5, 14.4),
    "2.4-24 m": (2.4, 24.0),
}


def boundary(out: Path, n: int, seed: int) -> tuple[np.ndarray, int | None]:
    """The final fluid boundary of one run and its broken beams (None: not recorded)."""
    path = out / f"boundary_{n}_{seed}.npy"
    summary = path.with_suffix(".json")
    if not path.exists():
        cfg = hf.scenario("fig4-cal").replace(seed=seed, nx=n, ny=n, cell=CELL[n], dt=DT[n], vtk=False)
        start = time.time()
        sim = hf.Simulation(cfg)
        res = sim.run(snapshot_every=None, checkpoint_every=None)
        np.save(path, np.asarray(sim.fracture_boundary()).reshape(-1, 2))
        line = json.dumps(dict(n=n, seed=seed, stop=res.stop_reason, broken=sim.n_broken,
                               wall_s=round(time.time() - start)))
        summary.write_text(line)
        print(line, flush=True)
    broken = json.loads(summary.read_text())["broken"] if summary.exists() else None
    return np.load(path), broken


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("out", type=Path)
    parser.add_argument("--sizes", type=int, nargs="+", default=sorted(CELL))
    parser.add_argument("--seeds", type=int, nargs="+", default=[1, 2, 3, 4, 5])
    args = parser.parse_args()
    args.out.mkdir(parents=True, exist_ok=True)
    curves: dict = {}
    sides: dict = {}
    for n in args.sizes:
        for seed in args.seeds:
            b, broken = boundary(args.out, n, seed)
            if broken == 0:  # no fracture: the hole's outline is not Fig. 6's (the sweep leaves it out too)
                print(f"# N = {n}, seed {seed}: no beam broke, left out", flush=True)
                continue
            try:  # the hole alone can be too coarse to count at all
                own = analysis.box_counting_dimension(b, closed=True)
            except ValueError:
                continue
            curves.setdefault(n, []).append((b, own))
            segments = np.hypot(*np.diff(np.vstack([b, b[:1]]), axis=0).T)
            sides.setdefault(n, []).append(float(np.median(segments[segments > 0])))
    finest = finest_window_sizes({n: [fit for _, fit in runs] for n, runs in curves.items()})
    low, high = finest[0], finest[-1]
    windows = {"own": None, f"finest array's ({low:.2f}-{high:.1f} m)": (low, high), **FIXED_WINDOWS}
    dims: dict = {}
    for n, runs in curves.items():
        for b, own in runs:
            for name, window in windows.items():
                d = own.dimension if window is None else analysis.box_counting_dimension(
                    b, sizes=np.geomspace(*window, 12), closed=True).dimension
                dims.setdefault(name, {}).setdefault(n, []).append(d)
    print("| window | " + " | ".join(f"N = {n}" for n in args.sizes) + " |")
    print("|---|" + "---|" * len(args.sizes))
    for name, by_n in [("median side (m)", sides)] + list(dims.items()):
        cells = []
        for n in args.sizes:
            v = np.asarray(by_n.get(n, []))
            err = v.std(ddof=1) / np.sqrt(v.size) if v.size > 1 else float("nan")
            cells.append(f"{v.mean():.3f} +- {err:.3f} ({v.size})" if v.size else "-")
        print(f"| {name} | " + " | ".join(cells) + " |")


if __name__ == "__main__":
    main()
