"""How much pressure a pre-cut crack along x needs to open, under equal and unequal stresses.

Fig. 9 arrests ~8 MPa higher above the closure stress sigma_y than the crack under equal
stresses (docs/CALIBRATION.md). LEFM says the stress along a straight crack, sigma_x, does not
act on its opening: a crack of half-length a under p > sigma_y opens by an area
A - A_0 ~ (p - sigma_y) a^2. A crack through the cells is not straight: its faces are the cell
sides, which zigzag, and the inclined ones carry sigma_x too. This measures it directly: the
calibrated rock of fig8c-cal (bonds cemented under the stress, elastic far field), unbreakable,
a crack pre-cut along x through the hole (every beam whose line of centres crosses the segment),
filled at a constant pressure p, run to rest; printed: the opening area A - A_0 (A_0 just after
the cut) against p for each sigma_x, and the same 0.5 s before the end (whether it is at rest).
Under equal stresses the opening is linear in p - sigma_y, as LEFM's; how much less the crack
opens under a larger sigma_x is what sigma_x takes of the net pressure.

usage: python bench/calibration/zigzag_closure.py [N] [half_length_m] [seed] [p_MPa ...]
                                                  [--sigma-x MPa,MPa,...]   (default 34.5,103.5)
                                                  [--t-end s]               (default 1.5)
                                                  [--jitter J]              (default 1, the paper's)
"""
import argparse
import time

import hydrofrac as hf

parser = argparse.ArgumentParser(description="Opening of a pre-cut crack along x against p.")
parser.add_argument("n", nargs="?", type=int, default=35, help="N x N cells")
parser.add_argument("half_length", nargs="?", type=float, default=30.0, help="half-length of the cut (m)")
parser.add_argument("seed", nargs="?", type=int, default=1)
parser.add_argument("pressures", nargs="*", type=float, default=[40, 45, 50, 55, 60], help="p (MPa)")
parser.add_argument("--sigma-x", default="34.5,103.5", help="sigma_x values (MPa), comma-separated")
parser.add_argument("--t-end", type=float, default=1.5, help="fluid time to run after the cut (s)")
parser.add_argument("--jitter", type=float, default=1.0, help="lattice jitter (1: the paper's)")
args = parser.parse_args()
n, half_length, seed, t_end, jitter = args.n, args.half_length, args.seed, args.t_end, args.jitter
sigmas = [float(v) * 1e6 for v in args.sigma_x.split(",")]
pressures = [p * 1e6 for p in args.pressures]


def opening(sigma_x: float, p: float) -> tuple[float, float, int, float]:
    """(area just after the cut, area at the end, beams cut, area 0.5 s before the end) for the
    pre-cut crack at pressure p."""
    cfg = hf.scenario("fig8c-cal").replace(
        nx=n, ny=n, seed=seed, jitter=jitter, sigma_x=sigma_x, fluid_model="constant", p0=p, column_pump_rate=0.0,
        threshold_tensile=1.0,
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
