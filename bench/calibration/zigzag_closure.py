"""How much pressure a pre-cut crack along x needs to open, under equal and unequal stresses.

Fig. 9 arrests ~8 MPa higher above the closure stress sigma_y than the crack under equal
stresses (docs/CALIBRATION.md). LEFM says the stress along a straight crack, sigma_x, does not
act on its opening: a crack of half-length a under p > sigma_y opens by an area
A - A_0 ~ (p - sigma_y) a^2. A crack through the cells is not straight: its faces are the cell
sides, which zigzag, and the inclined ones carry sigma_x too. This measures it directly: the
calibrated rock of fig8c-cal (bonds cemented under the stress, elastic far field), unbreakable,
a crack pre-cut along x through the hole (every beam whose line of centres crosses the segment),
filled at a constant pressure p, run to rest; printed: the opening area A - A_0 (A_0 just after
the cut) against p, for sigma_x = sigma_y and for sigma_x = 3 sigma_y. Where the opening meets
zero is the pressure that holds the crack open; its shift between the two rows is the closure
that sigma_x adds.

usage: python bench/calibration/zigzag_closure.py [N] [half_length_m] [seed] [p_MPa ...]
                                                  [--sigma-x MPa,MPa,...]   (default 34.5,103.5)
                                                  [--t-end s]               (default 1.5)
                                                  [--jitter J]              (default 1, the paper's)
"""
import sys
import time

import hydrofrac as hf

args = sys.argv[1:]
sigmas = [34.5e6, 103.5e6]
if "--sigma-x" in args:
    k = args.index("--sigma-x")
    sigmas = [float(v) * 1e6 for v in args[k + 1].split(",")]
    del args[k:k + 2]
t_end = 1.5
jitter = 1.0
if "--jitter" in args:
    k = args.index("--jitter")
    jitter = float(args[k + 1])
    del args[k:k + 2]
if "--t-end" in args:
    k = args.index("--t-end")
    t_end = float(args[k + 1])
    del args[k:k + 2]
n = int(args[0]) if len(args) > 0 else 35
half_length = float(args[1]) if len(args) > 1 else 30.0
seed = int(args[2]) if len(args) > 2 else 1
pressures = [float(x) * 1e6 for x in args[3:]] or [40e6, 45e6, 50e6, 55e6, 60e6]


def opening(sigma_x: float, p: float) -> tuple[float, float, int]:
    """(area just after the cut, area at rest, beams cut) for the pre-cut crack at pressure p."""
    cfg = hf.scenario("fig8c-cal").replace(
        nx=n, ny=n, seed=seed, jitter=jitter, sigma_x=sigma_x, fluid_model="constant", p0=p, threshold_tensile=1.0,
        threshold_shear=1.0, threshold_angle=1.0, loading="dynamic", stop_at_equilibrium=False,
        stop_at_breakthrough=False, t_end=t_end)
    sim = hf.Simulation(cfg)
    while sim._sim.phase == "settling":
        sim._sim.step(100)
    x0, y0, x1, y1 = sim._sim.domain
    cx, cy = (x0 + x1) / 2, (y0 + y1) / 2
    cut = sim.cut(cx - half_length, cy, cx + half_length, cy)
    sim._sim.step(1)
    area_cut = sim._sim.fracture_area
    res = sim.run(record_every=0.5, snapshot_every=None, checkpoint_every=None)
    h = res.history
    area_before = float(h["area"][h["t"] <= cfg.t_end - 0.5 + 1e-9].iloc[-1])
    return area_cut, sim._sim.fracture_area, cut, area_before


for sigma_x in sigmas:
    for p in pressures:
        start = time.time()
        area_cut, area, cut, area_before = opening(sigma_x, p)
        print(f"N={n} a={half_length:g} m seed={seed} jitter={jitter:g} sigma_x={sigma_x / 1e6:6.1f} sigma_y=34.5 MPa "
              f"p={p / 1e6:5.1f} MPa  beams cut {cut:3d}  A0={area_cut:8.3f}  A={area:8.3f}  "
              f"A-A0={area - area_cut:8.3f} m^2 (0.5 s before the end {area_before - area_cut:8.3f})  "
              f"({time.time() - start:.0f} s)", flush=True)
