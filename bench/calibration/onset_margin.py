"""How far a rock that keeps the column's pressure is from fracturing (Figs. 8-9).

Runs a scenario to its stop (the clock landing every 0.1 s) and prints one JSON line: the stop,
the column pump's start and the breakdown (docs/MODEL.md §9a), the area A and h A,
the pressure, the broken beams, the fluid fracture's x/y extent and, over the intact beams, the largest criticality of Eq. (4)
(tensile strain, shear strain or end rotation over its threshold; 1 breaks), its mode, the
distance of that beam from the hole's centre and the angle of its shared side to x; the same
for the largest criticality among the beams of the hole's first ring (beams between two
polygons that touch the hole's wet sides).

usage: python onset_margin.py fig8b-cal SEED [key=value ...]   (value as JSON)
"""
import json
import sys
import time

import numpy as np

import hydrofrac as hf
from hydrofrac import analysis

name, seed = sys.argv[1], int(sys.argv[2])
overrides = {k: json.loads(v) for k, v in (a.split("=", 1) for a in sys.argv[3:])}
cfg = hf.scenario(name).replace(seed=seed, quasi_static_sync_every=0.1, **overrides)
start = time.time()
sim = hf.Simulation(cfg)
res = sim.run(record_every=0.1, snapshot_every=None, checkpoint_every=None)
core = sim.core
hole = core.hole
centre = np.asarray(sim.polygon(hole)).mean(axis=0)
beams = core.beams()
intact = beams["intact"] & ~beams["removed"]
factor = beams["threshold_factor"]
modes = np.stack(
    [
        beams["strain_tensile"] / (cfg.threshold_tensile * factor),
        beams["strain_shear"] / (cfg.threshold_shear * factor),
        beams["end_rotation"] / (cfg.threshold_angle * factor),
    ]
)
criticality = np.where(intact, modes.max(axis=0), -np.inf)
side = beams["side"]
midpoint = 0.5 * (side[:, :2] + side[:, 2:])
distance = np.hypot(*(midpoint - centre).T)
angle = np.degrees(np.arctan2(side[:, 3] - side[:, 1], side[:, 2] - side[:, 0])) % 180.0
# The first ring: beams whose both polygons share a side with the hole.
ring_polygons = {int(p) for b in np.flatnonzero(beams["removed"]) for p in (beams["i"][b], beams["j"][b])} - {hole}
in_ring = np.array([int(i) in ring_polygons and int(j) in ring_polygons for i, j in zip(beams["i"], beams["j"])])


def describe(mask):
    if not mask.any():
        return None  # no intact beam there (the ring broke)
    c = np.where(mask, criticality, -np.inf)
    b = int(np.argmax(c))
    return dict(
        criticality=round(float(c[b]), 4),
        mode=["tension", "shear", "bending"][int(np.argmax(modes[:, b]))],
        distance_m=round(float(distance[b]), 2),
        side_angle_deg=round(float(angle[b]), 1),
    )


print(
    json.dumps(
        dict(
            scenario=name,
            seed=seed,
            stop=res.stop_reason,
            p_MPa=round(sim.pressure / 1e6, 3),
            t_stop_s=round(sim.time, 2),
            last_break_s=round(float(res.events["time"].max()), 2) if len(res.events) else None,
            broken=int(sim.n_broken),
            pump_start_s=sim.pump_start_time,
            breakdown=None if sim.breakdown is None else dict(
                t_s=round(sim.breakdown[0], 3), p_MPa=round(sim.breakdown[1] / 1e6, 3)),
            pumped_m3=round(sim.injected_volume, 3),
            area_m2=round(sim.fracture_area, 2),
            A0_m2=round(core.initial_fracture_area, 2),
            hA_m3=round(cfg.thickness * sim.fracture_area, 2),
            x_over_y=analysis.anisotropy(res, source="fluid") if sim.n_broken else None,
            largest=describe(intact),
            largest_in_ring=describe(intact & in_ring),
            wall_s=round(time.time() - start, 1),
        )
    ),
    flush=True,
)
