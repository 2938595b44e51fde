"""Quasi-static vs dynamic on a scaled fig11-cal (small rock, fast ramp)."""
import sys, time, numpy as np, hydrofrac as hf
n = int(sys.argv[1]); qf = float(sys.argv[2]); t_end = float(sys.argv[3])
out = {}
for loading in ["dynamic", "quasi_static"]:
    cfg = hf.scenario("fig11-cal").replace(nx=n, ny=n, injection_rate=0.0069 * qf, t_end=t_end, loading=loading,
                                           leakoff_spacing=2.0, quasi_static_sync_every=t_end / 200)
    w = time.time(); sim = hf.Simulation(cfg)
    res = sim.run(record_every=t_end / 200, snapshot_every=None, checkpoint_every=None)
    h = res.history; ev = res.events
    tb = float(ev["time"].min()) if len(ev) else float("nan")
    out[loading] = dict(tb=tb, pmax=float(h["p"].max()), p_end=float(h["p"].iloc[-1]), nb=int(sim.n_broken),
                        area=float(h["area"].iloc[-1]), steps=int(sim._sim.step_count), wall=round(time.time() - w, 1))
    print(loading, out[loading], flush=True)
d, q = out["dynamic"], out["quasi_static"]
for k in ["tb", "pmax", "p_end", "nb", "area"]:
    print(k, d[k], q[k], "rel", (q[k] - d[k]) / d[k] if d[k] else None)
