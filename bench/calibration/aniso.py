import sys, json, time, hydrofrac as hf
n = int(sys.argv[1]); seeds = [int(s) for s in sys.argv[2].split(",")]
for s in seeds:
    for sx, sy in [(103.5e6, 34.5e6), (34.5e6, 103.5e6), (34.5e6, 34.5e6)]:
        w = time.time()
        cfg = hf.scenario("fig8c-cal").replace(nx=n, ny=n, seed=s, sigma_x=sx, sigma_y=sy, t_end=60.0,
                                               quasi_static_sync_every=0.5)
        sim = hf.Simulation(cfg); res = sim.run(record_every=0.5, snapshot_every=None, checkpoint_every=None)
        try: a = hf.analysis.anisotropy(res)
        except Exception as e: a = repr(e)[:60]
        print(n, s, sx/1e6, sy/1e6, res.stop_reason, "nb", sim.n_broken, "p", round(sim.pressure/1e6,1), "aniso", a, "wall", round(time.time()-w,1), flush=True)
