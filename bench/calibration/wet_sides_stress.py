"""The tectonic normal stress on the wet sides of an arrested crack (Figs. 8-9).

Runs a scenario to its stop (the quasi-static clock landing, and recording, every 0.1 s) and
prints one JSON line: the stop, the pressure, the broken beams, the x/y extent of the fluid
fracture, its area A (hole included) and h A, and over the wet polygon sides more than 6 m from the hole (its first ring left out), weighted
by length: the mean |sin theta| (theta the side's angle to x) and the mean normal stress
sigma_n = sigma_y cos^2 theta + sigma_x sin^2 theta, its 90th percentile and maximum, and the
share of the wet length whose sigma_n exceeds the fluid pressure.

usage: python wet_sides_stress.py fig8c-cal SEED [N] [key=value ...]
       (N x N cells, default the scenario's; key=value: further config overrides, value as JSON)
"""
import json
import sys
import time

import numpy as np

import hydrofrac as hf
from hydrofrac import analysis

name, seed = sys.argv[1], int(sys.argv[2])
# The clock lands every 0.1 s, the records' interval (docs/MODEL.md §11): the 55x55 runs of
# docs/CALIBRATION.md were measured so.
cfg = hf.scenario(name).replace(seed=seed, quasi_static_sync_every=0.1)
rest = sys.argv[3:]
if rest and "=" not in rest[0]:  # the optional N (an N x N window) before any key=value
    cfg = cfg.replace(nx=int(rest[0]), ny=int(rest[0]))
    rest = rest[1:]
overrides = {k: json.loads(v) for k, v in (a.split("=", 1) for a in rest)}
cfg = cfg.replace(**overrides)
start = time.time()
sim = hf.Simulation(cfg)
res = sim.run(record_every=0.1, snapshot_every=None, checkpoint_every=None)
hole = sim.core.hole
centre = np.asarray(sim.polygon(hole)).mean(axis=0) if hole is not None else np.zeros(2)
sides = sim.wet_sides()
direction = sides[:, 2:] - sides[:, :2]
length = np.hypot(direction[:, 0], direction[:, 1])
theta = np.arctan2(direction[:, 1], direction[:, 0])
far = np.hypot(*(0.5 * (sides[:, :2] + sides[:, 2:]) - centre).T) > 6.0
sigma_n = cfg.sigma_y * np.cos(theta) ** 2 + cfg.sigma_x * np.sin(theta) ** 2
w, s = length[far], sigma_n[far]
# A crack that never left the hole's ring has no such sides: its side statistics are None.
stat = (lambda f: float(f())) if far.any() else (lambda f: None)
print(json.dumps(dict(
    scenario=name, seed=seed, n=cfg.nx, overrides=overrides, stop=res.stop_reason, p_MPa=sim.pressure / 1e6,
    broken=sim.n_broken, x_over_y=analysis.anisotropy(res, source="fluid"), area_m2=sim.fracture_area,
    h_area_m3=cfg.thickness * sim.fracture_area, wet_sides=int(far.sum()),
    mean_abs_sin=stat(lambda: (w * np.abs(np.sin(theta[far]))).sum() / w.sum()),
    sigma_n_mean_MPa=stat(lambda: (w * s).sum() / w.sum() / 1e6),
    sigma_n_p90_MPa=stat(lambda: np.quantile(s, 0.9) / 1e6), sigma_n_max_MPa=stat(lambda: s.max() / 1e6),
    share_above_p=stat(lambda: w[s > sim.pressure].sum() / w.sum()), wall_s=round(time.time() - start))))
