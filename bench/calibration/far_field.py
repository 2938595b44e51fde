"""The far-field shear modulus of the lattice, measured on Lamé's problem itself.

A disc of radius `a` (cells cut along 36 rays from the hole) in an unbreakable calibrated rock
of N x N cells is filled with fluid at a constant pressure p. For a hole in an unbounded plane
the wall moves out by u = p a / (2 G) (plane strain and plane stress alike), so the fluid area
grows by dA = 2 pi a u and G = p pi a^2 / dA. The outer sides (free or walls) bracket the
unbounded value (docs/MODEL.md §6 gives the annulus corrections).

Under a confinement sigma0 (`--confine MPa`: sigma_x = sigma_y = sigma0 on the border elements,
bonds cemented in the settled packing as in the calibrated scenarios) the modulus is incremental:
the same rock at p = sigma0 and at p = sigma0 + dp, G = dp pi a^2 / (A_2 - A_1).

usage: python bench/calibration/far_field.py [N] [radius_m] [dp_MPa ...] [--confine MPa]
"""
import math
import sys

import numpy as np

import hydrofrac as hf

args = sys.argv[1:]
confinement = 0.0
if "--confine" in args:
    k = args.index("--confine")
    confinement = float(args[k + 1]) * 1e6
    del args[k:k + 2]
n = int(args[0]) if len(args) > 0 else 30
radius = float(args[1]) if len(args) > 1 else 12.0
increments = [float(x) * 1e6 for x in args[2:]] or [5e6, 10e6, 20e6]
# column_pump_rate = 0: the pump belongs to the column law, and this probe fills the disc at constant p.
rock = hf.scenario("fig7-cal").replace(sigma_x=confinement, sigma_y=confinement, settle_max_time=2.0, column_pump_rate=0.0)


def opened(boundary: str, p: float) -> tuple[float, float, float, hf.Config]:
    """Fluid area at t = 0 (just cut) and at rest, the area the disc's wall encloses, config."""
    cfg = rock.replace(nx=n, ny=n, boundary=boundary, fluid_model="constant", p0=p, threshold_tensile=1.0,
                       threshold_shear=1.0, threshold_angle=1.0, loading="dynamic", stop_at_equilibrium=False,
                       t_end=2.0)
    sim = hf.Simulation(cfg)
    while sim._sim.phase == "settling":
        sim._sim.step(100)
    x0, y0, x1, y1 = sim._sim.domain
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    for k in range(36):
        angle = 2 * math.pi * k / 36
        sim.cut(cx, cy, cx + radius * math.cos(angle), cy + radius * math.sin(angle))
    sim._sim.step(1)
    area_cut = sim._sim.fracture_area
    # The disc the wall encloses: the fluid plus the floating fragments inside it.
    inside = np.hypot(*(np.asarray(sim._sim.positions)[:, :2] - [cx, cy]).T) < radius
    polygon_area = np.asarray(sim._sim.masses) / (cfg.density * cfg.thickness)
    enclosed = area_cut + float(polygon_area[inside & np.asarray(sim._sim.active)].sum())
    sim.run(record_every=1.0, snapshot_every=None, checkpoint_every=None)
    return area_cut, sim._sim.fracture_area, enclosed, cfg


for boundary in ("free", "walls"):
    base = opened(boundary, confinement)[1] if confinement > 0 else None
    for dp in increments:
        area_cut, area, enclosed, cfg = opened(boundary, confinement + dp)
        grown = area - (base if base is not None else area_cut)
        shear = dp * enclosed / grown
        print(f"{boundary:6s} N={n} sigma0={confinement / 1e6:5.1f} MPa a={math.sqrt(enclosed / math.pi):5.2f} m "
              f"dp={dp / 1e6:5.1f} MPa  dA={grown:8.4f} m^2  G={shear / 1e9:6.3f} GPa = {shear / cfg.young_modulus:5.3f} E",
              flush=True)
