"""fig11-cal with overrides (JSON): one line of totals, then the Fig. 11-12 metrics of
`hydrofrac reproduce` (stages, stage-3 power law, Eq. 15 efficiency), the times of the breaks
and the history every 100 s (p, V, V_lost, q_lost / q, broken beams).

usage: python injection.py '{"young_modulus": 6.9e9, "seed": 2}'
"""
import json
import sys
import time

import numpy as np

import hydrofrac as hf
from hydrofrac import reproduce_metrics

overrides = json.loads(sys.argv[1]) if len(sys.argv) > 1 else {}
start = time.time()
sim = hf.Simulation(hf.scenario("fig11-cal").replace(**overrides))
res = sim.run(snapshot_every=None, checkpoint_every=None)
last = res.history.iloc[-1]
print(json.dumps(overrides), f"wall {time.time() - start:.0f} s, steps {sim._sim.step_count}, "
      f"broken {sim.n_broken}, V {last['V']:.2f}, V_lost {last['V_lost']:.2f}, "
      f"q_lost/q {last['q_lost'] / sim.config.injection_rate:.2f}, p_end {last['p'] / 1e6:.1f} MPa")
for metric in ("stages", "volume_power_law", "efficiency"):
    print("  ", metric, reproduce_metrics.METRICS[metric]([res]))
break_times = np.sort(res.events["time"].to_numpy())
breaks, per_bin = np.unique(np.round(break_times, -1), return_counts=True)
print("   break times (10 s bins):", breaks.tolist()[:40], flush=True)
if len(break_times):
    # One burst or steps: the largest 10-s bin's share of the beams, and when 95 % had broken.
    print(f"   largest bin {per_bin.max()} of {len(break_times)} beams at {breaks[per_bin.argmax()]:.0f} s; "
          f"95 % broken by {break_times[int(np.ceil(0.95 * len(break_times))) - 1]:.0f} s; "
          f"bins with a break {len(breaks)}", flush=True)
history = res.history
times = history["t"].to_numpy()
for t in range(100, int(times[-1]) + 1, 100):
    row = history.iloc[min(np.searchsorted(times, t), len(times) - 1)]
    print(f"   t {row['t']:6.0f} p {row['p'] / 1e6:6.2f} V {row['V']:6.3f} Vlost {row['V_lost']:6.2f} "
          f"ql/q {row['q_lost'] / sim.config.injection_rate:5.2f} nb {int(row['n_broken'])}", flush=True)
