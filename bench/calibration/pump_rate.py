"""Is the breakdown pressure of a pumped column the rock's, not the pump's? (docs/MODEL.md §9a)

Runs `fig7-cal` at 12x12 (seed 1) from a p0 the rock keeps (34 MPa), with the column pump at
q/2, q, 2q and 4q (q = Table I's 0.0069 m^3/s), and prints one JSON line per rate: when the pump
started, the breakdown (time, pressure), the pumped volume, the stop, the pressure and beams at
the stop. ~4 s a run.

usage: python pump_rate.py [SCENARIO] [N] [P0]
"""
import json
import sys
import time

import hydrofrac as hf

name = sys.argv[1] if len(sys.argv) > 1 else "fig7-cal"
n = int(sys.argv[2]) if len(sys.argv) > 2 else 12
p0 = float(sys.argv[3]) if len(sys.argv) > 3 else 34e6
for factor in (0.5, 1.0, 2.0, 4.0):
    cfg = hf.scenario(name).replace(nx=n, ny=n, seed=1, p0=p0, column_pump_rate=0.0069 * factor)
    start = time.time()
    sim = hf.Simulation(cfg)
    res = sim.run(record_every=0.01, snapshot_every=None, checkpoint_every=None)
    t_b, p_b = sim.breakdown or (None, None)
    print(json.dumps(dict(rate=cfg.column_pump_rate, pump_start_s=sim.pump_start_time, breakdown_s=t_b,
                          breakdown_MPa=None if p_b is None else round(p_b / 1e6, 4),
                          pumped_m3=round(sim.injected_volume, 4), stop=res.stop_reason,
                          p_MPa=round(sim.pressure / 1e6, 3), broken=int(sim.n_broken),
                          wall_s=round(time.time() - start, 1))), flush=True)
