"""The quasi-static clock against the damping it runs ahead with (docs/MODEL.md §11).

    python bench/calibration/qs_damping.py [T_END] [FACTOR ...]

Runs fig11-cal quasi-statically to T_END (default 800 s: the ramp before the first break) once
per `quasi_static_damping_factor` (default 1 0.2 0.1 0.05 0.025) and prints one JSON line each:
steps, p and V at T_END, broken beams, wall time. The rock at rest must not depend on the
factor (p, V), only the steps spent following the ramp.
"""
import json
import sys
import time

import hydrofrac as hf

t_end = float(sys.argv[1]) if len(sys.argv) > 1 else 800.0
factors = [float(f) for f in sys.argv[2:]] or [1.0, 0.2, 0.1, 0.05, 0.025]
for factor in factors:
    cfg = hf.scenario("fig11-cal").replace(t_end=t_end, quasi_static_damping_factor=factor)
    wall = time.time()
    sim = hf.Simulation(cfg)
    h = sim.run(record_every=5.0, snapshot_every=None, checkpoint_every=None).history
    print(json.dumps(dict(factor=factor, steps=int(sim._sim.step_count), p=float(h["p"].iloc[-1]), V=float(h["V"].iloc[-1]),
                          n_broken=int(sim.n_broken), wall=round(time.time() - wall, 1))), flush=True)
