"""Quasi-static vs dynamic at 12x12 fig11-cal to 1200 s (the paper's rate): one loading per process."""
import sys, time, json, hydrofrac as hf
loading = sys.argv[1]
seed = int(sys.argv[2]) if len(sys.argv) > 2 else 1
q_factor = float(sys.argv[3]) if len(sys.argv) > 3 else 1.0
base = hf.scenario("fig11-cal")  # the injection q_factor x faster, and its static fatigue as much
cfg = base.replace(nx=12, ny=12, t_end=1200.0, loading=loading, seed=seed, injection_rate=base.injection_rate * q_factor,
                   fatigue_time=base.fatigue_time / q_factor)
w = time.time(); sim = hf.Simulation(cfg)
res = sim.run(record_every=5.0, snapshot_every=None, checkpoint_every=None)
h = res.history; ev = res.events
tb = float(ev["time"].min()) if len(ev) else float("nan")
late = h[h["t"] >= 1000]
print(json.dumps(dict(loading=loading, breakdown=tb, p_peak=float(h["p"].max()), p_plateau=float(late["p"].mean()),
      n_broken=int(sim.n_broken), last_break=float(ev["time"].max()) if len(ev) else None, area=float(h["area"].iloc[-1]), V=float(h["V"].iloc[-1]), V_lost=float(h["V_lost"].iloc[-1]),
      steps=int(sim._sim.step_count), wall=round(time.time() - w, 1))), flush=True)
h.to_csv(f"qsfull-{loading}-{seed}.csv", index=False)
