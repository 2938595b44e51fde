"""The rock at t = 0: how far the settling has compressed it, at the centre and over the window.

Settles a scenario (no fluid is started: the run stops at t = 0) and prints one JSON line: when
settling ended, each border element's net force over its load (settled by the rule only when
all are below 1e-3), and the strain (exx, eyy) of the settled rock against the rock as built,
fitted by least squares to the polygons' displacements in a central square of half width 10 %
of the window ("centre"), 30 m ("centre_30m", the same rock at every window) and 40 % ("inner").

usage: python bench/calibration/settle_state.py SCENARIO N [key=value ...]
       (N x N cells; key=value: further config overrides, value as JSON)
e.g.   python bench/calibration/settle_state.py fig8c-cal 45 settle_max_time=4.0
"""
import json
import sys
import time

import numpy as np

import hydrofrac as hf

name, n = sys.argv[1], int(sys.argv[2])
overrides = {k: json.loads(v) for k, v in (a.split("=", 1) for a in sys.argv[3:])}
cfg = hf.scenario(name).replace(nx=n, ny=n, fluid_model="none", column_pump_rate=0.0, t_end=0.01, **overrides)
start = time.time()
sim = hf.Simulation(cfg)
built = np.asarray(sim.positions)[:, :2].copy()
while sim.phase == "settling":
    sim.step(200)
displacement = np.asarray(sim.positions)[:, :2] - built
side = n * cfg.cell
offset = built - 0.5 * side
distance = np.abs(offset).max(axis=1)


def strain(half_width: float) -> list:
    near = distance < half_width
    design = np.column_stack([offset[near], np.ones(near.sum())])
    exx = np.linalg.lstsq(design, displacement[near, 0], rcond=None)[0][0]
    eyy = np.linalg.lstsq(design, displacement[near, 1], rcond=None)[0][1]
    return [round(float(exx), 5), round(float(eyy), 5), int(near.sum())]


stress = np.array([cfg.sigma_x, cfg.sigma_x, cfg.sigma_y, cfg.sigma_y])
length = np.array([side, side, side, side])
imbalance = np.asarray(sim.core.border_state())[:, 2] / (stress * length * cfg.thickness)
print(json.dumps(dict(
    scenario=name, n=n, overrides=overrides, settle_time_s=round(sim.core.settle_time, 4),
    imbalance=[round(float(x), 5) for x in imbalance], centre=strain(0.1 * side), centre_30m=strain(30.0),
    inner=strain(0.4 * side), wall_s=round(time.time() - start))))
