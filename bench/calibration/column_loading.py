"""fig7-cal (the column law of Eq. 9) in quasi-static and in dynamic loading: the same breaks?

Under the column law the fluid time drives only the stop rules, so both loadings follow the same
mechanical trajectory (docs/MODEL.md §11); the quasi-static clock only runs the equilibrium
window faster while the rock is quiet. Runs both to their stop and prints one JSON line per
loading (stop, pressure, broken beams, steps, fluid time, wall time, step of the last break),
then whether the two break sequences (step, beam) agree on their common part.

usage: python bench/calibration/column_loading.py [N] [SEED]    (default: fig7-cal's own size, seed 1)
"""
import json
import sys
import time

import numpy as np

import hydrofrac as hf

n = int(sys.argv[1]) if len(sys.argv) > 1 else hf.scenario("fig7-cal").nx
seed = int(sys.argv[2]) if len(sys.argv) > 2 else 1
out = {"n": n, "seed": seed}
events = {}
for loading in ("quasi_static", "dynamic"):
    cfg = hf.scenario("fig7-cal").replace(nx=n, ny=n, seed=seed, loading=loading, vtk=False)
    sim = hf.Simulation(cfg)
    start = time.time()
    res = sim.run(snapshot_every=None, checkpoint_every=None)
    breaks = res.events[["step", "beam"]].to_numpy() if len(res.events) else np.zeros((0, 2))
    events[loading] = breaks
    out[loading] = {"stop": res.stop_reason, "p_MPa": sim.pressure / 1e6, "broken": int(sim.n_broken),
                    "steps": int(sim.core.step_count), "time": sim.time, "wall_s": round(time.time() - start, 1),
                    "last_break_step": int(breaks[-1, 0]) if len(breaks) else None}
    print(json.dumps({loading: out[loading]}), flush=True)
common = min(len(events["quasi_static"]), len(events["dynamic"]))
out["same_break_sequence_on_common_part"] = bool(
    np.array_equal(events["quasi_static"][:common], events["dynamic"][:common]))
out["breaks"] = [len(events["quasi_static"]), len(events["dynamic"])]
print(json.dumps(out), flush=True)
