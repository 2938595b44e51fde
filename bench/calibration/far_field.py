"""The far-field shear modulus of the lattice, measured on Lamé's problem itself.

A disc of radius `a` (cells cut along 36 rays from the hole) in an unbreakable calibrated rock
of N x N cells is filled with fluid at a constant pressure p. For a hole in an unbounded plane
the wall moves out by u = p a / (2 G) (plane strain and plane stress alike), so the fluid area
grows by dA = 2 pi a u and G = p pi a^2 / dA. The outer sides (free or walls) are many radii
away: their correction is of order (a / b)^2, ~3 % here, and the two bracket it.

usage: python bench/calibration/far_field.py [N] [radius_m] [p_MPa ...]
"""
import math
import sys

import numpy as np

import hydrofrac as hf

n = int(sys.argv[1]) if len(sys.argv) > 1 else 30
radius = float(sys.argv[2]) if len(sys.argv) > 2 else 12.0
pressures = [float(x) * 1e6 for x in sys.argv[3:]] or [5e6, 10e6, 20e6]
rock = hf.scenario("fig7-cal")
for boundary in ("free", "walls"):
    for p in pressures:
        cfg = rock.replace(nx=n, ny=n, boundary=boundary, fluid_model="constant", p0=p, threshold_tensile=1.0,
                           threshold_shear=1.0, threshold_angle=1.0, loading="dynamic", stop_at_equilibrium=False,
                           t_end=2.0)
        sim = hf.Simulation(cfg)
        x0, y0, x1, y1 = sim._sim.domain
        cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
        for k in range(36):
            angle = 2 * math.pi * k / 36
            sim.cut(cx, cy, cx + radius * math.cos(angle), cy + radius * math.sin(angle))
        sim._sim.step(1)
        area0 = sim._sim.fracture_area
        # The disc the wall encloses: the fluid plus the floating fragments inside it.
        inside = np.hypot(*(np.asarray(sim._sim.positions)[:, :2] - [cx, cy]).T) < radius
        enclosed = area0 + float((np.asarray(sim._sim.masses) / (cfg.density * cfg.thickness))[inside & np.asarray(sim._sim.active)].sum())
        sim.run(record_every=1.0, snapshot_every=None, checkpoint_every=None)
        grown = sim._sim.fracture_area - area0
        shear = p * enclosed / grown
        kinetic = sim._sim.kinetic_energy / max(sim._sim.elastic_energy, 1e-30)
        print(f"{boundary:6s} N={n} a={math.sqrt(enclosed / math.pi):5.2f} m p={p / 1e6:5.1f} MPa  dA={grown:8.4f} m^2  "
              f"G={shear / 1e9:6.3f} GPa = {shear / cfg.young_modulus:5.3f} E   (kinetic/elastic {kinetic:.1e})", flush=True)
