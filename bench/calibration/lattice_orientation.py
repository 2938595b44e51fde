"""How the cell sides of the tessellation are oriented, against the jitter of its sites.

A crack runs along cell sides, so the orientation of the sides is the orientation its faces can
take. For an isotropic lattice half of the side length lies within 22.5 degrees of the x or y
axis; a lattice whose sides gather near the axes has cracks along x (or y) that are straighter
than cracks in any other direction, i.e. a preferred direction of its own, aligned with the
border elements' principal stresses. Printed per jitter (mean over the seeds): that fraction,
and the length-weighted mean |sin theta| of the sides within 45 degrees of x (how much a crack
along x zigzags). Pure geometry: no simulation.

usage: python bench/calibration/lattice_orientation.py [--n N] [--seeds K] [--jitter J ...]
"""
import argparse

import numpy as np

import hydrofrac.geometry as geometry

parser = argparse.ArgumentParser(description="Orientation of the cell sides against the jitter.")
parser.add_argument("--n", type=int, default=45, help="N x N cells (default 45, as fig9-cal)")
parser.add_argument("--seeds", type=int, default=5, help="seeds 1..K (default 5)")
parser.add_argument("--jitter", type=float, nargs="+", default=[1.0, 0.7, 0.5])
args = parser.parse_args()

print(f"{args.n}x{args.n} cells, seeds 1-{args.seeds}")
print("jitter | side length within 22.5 deg of x or y (isotropic 0.5) | mean |sin| of the x-ish sides")
for jitter in args.jitter:
    near_axis, zigzag = [], []
    for seed in range(1, args.seeds + 1):
        sides = geometry.side_orientation(geometry.tessellate(args.n, args.n, 4.8, seed, jitter).cells)
        near_axis.append(sides.near_axes)
        zigzag.append(sides.zigzag)
    print(f"{jitter:6.2f} | {np.mean(near_axis):.3f} +- {np.std(near_axis, ddof=1):.3f} "
          f"| {np.mean(zigzag):.3f}")
