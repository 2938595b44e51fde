import json, sys, numpy as np, hydrofrac as hf
f = float(sys.argv[1]); C = float(sys.argv[2]); extra = json.loads(sys.argv[3]) if len(sys.argv) > 3 else {}
scen = extra.pop("_scen", "fig4")
cfg = hf.scenario(scen).replace(young_modulus=34.5e9/f, shear_modulus=13.8e9/f, granular_modulus=69e9/f,
    damping=C, fluid_model="constant", threshold_tensile=1.0, threshold_shear=1.0, threshold_angle=1.0,
    target_volume=None, stop_at_equilibrium=False, t_end=extra.pop("_t", 2.0), **extra)
sim = hf.Simulation(cfg)
while sim.phase == "settling": sim.step(1000)
out = []
for k in range(4):
    sim.step(5000)
    b = sim.beams(); ok = b["intact"]
    out.append((round(sim.time,2), float(b["strain_tensile"][ok].max()), float(b["strain_shear"][ok].max()), float(b["end_rotation"][ok].max())))
print(f, C, cfg.p0/1e6, extra, "KE", sim.kinetic_energy, out)
