"""Streaming probe: prints t, p, n_broken, V, speedup every `every` s of fluid time."""
import json, sys, time
import hydrofrac as hf
name = sys.argv[1]; over = json.loads(sys.argv[2]); every = float(over.pop("_every", 1.0)); over.pop("_tag", None)
cfg = hf.scenario(name).replace(**over)
sim = hf.Simulation(cfg); core = sim._sim
w0 = time.time()
while core.phase == "settling":
    core.step(100000, until=0.0)
print(f"settled: steps={core.step_count} broken={core.n_broken} wall={time.time()-w0:.1f}", flush=True)
k = 1
while core.phase != "stopped":
    core.step(10**7, until=k * every)
    k += 1
    print(f"t={core.time:.4g} p={core.pressure/1e6:.2f} nb={core.n_broken} V={core.fracture_volume:.3f} "
          f"Vl={core.lost_volume:.3f} s={core.fluid_speedup} steps={core.step_count} wall={time.time()-w0:.0f}", flush=True)
print("stop", core.stop_reason, flush=True)
