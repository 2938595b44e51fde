"""The hole of a scenario's rock, seed by seed: the polygon removed at t = 0 (the one whose
centroid is nearest the domain centre, docs/MODEL.md §9) before any settling, its area, number
of sides and x / y extents. The tessellation depends on the seed and the array only, so the
rows hold for every scenario of the same array (fig8a/b/c-cal share them).

usage: python bench/calibration/hole_shape.py fig8c-cal [SEEDS...]   (default seeds 1-15)
"""
import sys

import numpy as np

import hydrofrac as hf
from hydrofrac.geometry import polygon_area

name = sys.argv[1]
seeds = [int(s) for s in sys.argv[2:]] or list(range(1, 16))
print("seed, hole area (m^2), sides, x extent (m), y extent (m)")
for seed in seeds:
    cfg = hf.scenario(name).replace(seed=seed)
    sim = hf.Simulation(cfg)
    centre = np.array([cfg.nx * cfg.cell, cfg.ny * cfg.cell]) / 2
    # The bodies' positions are their centroids (the core's choice of the hole, MODEL §9).
    nearest = int(np.argmin(np.hypot(*(np.asarray(sim.positions)[:, :2] - centre).T)))
    hole = np.asarray(sim.polygon(nearest))
    area = abs(polygon_area(hole))
    extent = hole.max(axis=0) - hole.min(axis=0)
    print(f"{seed}, {area:.2f}, {len(hole)}, {extent[0]:.2f}, {extent[1]:.2f}")
