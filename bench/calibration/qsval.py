"""Quasi-static vs dynamic on a scaled fig11-cal (small rock, fast ramp).

    python qsval.py N Q_FACTOR T_END [JSON]

The injection and the static fatigue Q_FACTOR x faster (as tests/conftest.py's
`faster_injection`), a coarser leak-off grid, the clock landing every T_END / 240 s; JSON
overrides apply to the quasi-static run only. `python qsval.py 10 50 24` is the injection
reference of tests/test_calibrated.py.
"""
import json
import sys
import time

import hydrofrac as hf

n, qf, t_end = int(sys.argv[1]), float(sys.argv[2]), float(sys.argv[3])
over = json.loads(sys.argv[4]) if len(sys.argv) > 4 else {}
base = hf.scenario("fig11-cal")
out = {}
for loading in ["dynamic", "quasi_static"]:
    cfg = base.replace(nx=n, ny=n, injection_rate=base.injection_rate * qf, fatigue_time=base.fatigue_time / qf,
                       t_end=t_end, loading=loading, leakoff_spacing=2.0, quasi_static_sync_every=t_end / 240,
                       **(over if loading == "quasi_static" else {}))
    w = time.time(); sim = hf.Simulation(cfg)
    res = sim.run(record_every=t_end / 240, snapshot_every=None, checkpoint_every=None)
    h = res.history; ev = res.events
    tb = float(ev["time"].min()) if len(ev) else float("nan")
    out[loading] = dict(tb=tb, pmax=float(h["p"].max()), p_end=float(h["p"].iloc[-1]), nb=int(sim.n_broken),
                        area=float(h["area"].iloc[-1]), steps=int(sim._sim.step_count), wall=round(time.time() - w, 1))
    print(loading, out[loading], flush=True)
d, q = out["dynamic"], out["quasi_static"]
for k in ["tb", "pmax", "p_end", "nb", "area"]:
    print(k, d[k], q[k], "rel", (q[k] - d[k]) / d[k] if d[k] else None)
