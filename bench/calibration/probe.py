"""Calibration probe: run one config (scenario + overrides as JSON) and print a compact summary."""
import json, sys, time, math
import numpy as np
import hydrofrac as hf

name = sys.argv[1]
over = json.loads(sys.argv[2]) if len(sys.argv) > 2 else {}
rec = float(over.pop("_record", 0.05))
tag = over.pop("_tag", "")
over.setdefault("quasi_static_sync_every", rec)  # the clock lands on the records, as when measured
cfg = hf.scenario(name).replace(**over)
t0 = time.time()
sim = hf.Simulation(cfg)
res = sim.run(record_every=rec, snapshot_every=None, checkpoint_every=None)
h = res.history
wall = time.time() - t0
ev = res.events
def extent():
    loops = sim._sim.fracture_loops()
    pts = np.concatenate([np.asarray(l).reshape(-1, 2) for l in loops]) if loops else np.zeros((0, 2))
    if len(pts) == 0: return float("nan"), float("nan")
    return float(np.ptp(pts[:, 0])), float(np.ptp(pts[:, 1]))
ex, ey = extent()
p = h["p"].to_numpy() / 1e6
t = h["t"].to_numpy()
nb = h["n_broken"].to_numpy() if "n_broken" in h else None
# pressure samples at a few times
idx = np.unique(np.linspace(0, len(t) - 1, 12).astype(int))
samples = " ".join(f"{t[i]:.3g}:{p[i]:.1f}" for i in idx)
first_break = float(ev["time"].min()) if len(ev) else float("nan")
print(json.dumps(dict(tag=tag, scen=name, over=over, stop=res.stop_reason, t=float(sim.time), wall=round(wall, 1),
      n_broken=int(sim.n_broken), settle_broken=int((ev["time"] <= 0).sum()) if len(ev) else 0,
      p_end=round(float(sim.pressure) / 1e6, 2), p_max=round(float(p.max()), 2) if len(p) else None,
      area=round(float(sim._sim.fracture_area - sim._sim.initial_fracture_area), 2), V=round(float(sim._sim.fracture_volume), 3),
      Vlost=round(float(sim._sim.lost_volume), 3), ext=[round(ex, 1), round(ey, 1)], first_break=first_break,
      steps=int(sim._sim.step_count))))
print("   p(t):", samples, flush=True)
