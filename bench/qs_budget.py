"""Where the steps of a quasi-static run go (docs/PERFORMANCE.md, quasi-static section).

    python bench/qs_budget.py [scenario] [key=value ...] [--save trace.npz]

Steps the core one step at a time (the clock lands where the config's quasi_static_sync_every
says, as in `hydrofrac run`, so the step count matches the CLI run), and logs each step's fluid-time step
(`fluid_speedup`), fluid time and broken-beam count. Prints the steps by clock speed-up, by phase
of the run (before the first break, between the first and the last break, after the last), and
the recovery after each break: the steps from a break until the speed-up is back at its maximum
(or the next break). Example: `python bench/qs_budget.py fig11-cal` (25x25, 2600 s).
"""
from __future__ import annotations

import math
import sys
import time

import numpy as np

import hydrofrac as hf

BINS = [(1, 1), (2, 10), (11, 100), (101, 999), (1000, 10**9)]


def parse(argv: list[str]) -> tuple[str, dict, str | None]:
    name, overrides, save = "fig11-cal", {}, None
    it = iter(argv)
    for arg in it:
        if arg == "--save":
            save = next(it)
        elif "=" in arg:
            k, v = arg.split("=", 1)
            for conv in (int, float):
                try:
                    overrides[k] = conv(v)
                    break
                except ValueError:
                    pass
            else:
                overrides[k] = v
        else:
            name = arg
    return name, overrides, save


def trace(cfg: hf.Config) -> dict[str, np.ndarray]:
    """Per running step: fluid time after it, fluid-time step (dt units), broken beams."""
    core = hf.Simulation(cfg)._sim
    while core.phase == "settling":
        core.step(100_000, until=0.0)
    settle_steps = core.step_count
    record_every, t_end, eps = float(cfg.record_every), float(cfg.t_end), 0.5 * core.dt
    t, s, nb = [], [], []
    while core.phase != "stopped" and core.time < t_end - eps:
        target = min(t_end, (math.floor((core.time + eps) / record_every) + 1) * record_every)
        core.step(1, until=target)
        t.append(core.time)
        s.append(core.fluid_speedup)
        nb.append(core.n_broken)
    return dict(t=np.array(t), speedup=np.array(s, dtype=np.int64), n_broken=np.array(nb, dtype=np.int64),
                settle_steps=np.int64(settle_steps), max_speedup=np.int64(cfg.quasi_static_max_speedup))


def table(tr: dict[str, np.ndarray]) -> str:
    t, s, nb, smax = tr["t"], tr["speedup"], tr["n_broken"], int(tr["max_speedup"])
    n = len(s)
    lines = [f"running steps {n:,} (+ {int(tr['settle_steps']):,} settling); fluid time {t[-1]:.1f} s; "
             f"broken beams {nb[-1]}"]
    lines.append("by speed-up:   " + "  ".join(
        f"{lo}-{hi if hi < 10**9 else 'max'}: {np.count_nonzero((s >= lo) & (s <= hi)):,}" for lo, hi in BINS))
    broke = np.flatnonzero(np.diff(np.concatenate([[0], nb])) > 0)  # steps in which a beam broke
    if len(broke):
        first, last = broke[0], broke[-1]
        phases = [("before first break", 0, first), ("first..last break", first, last + 1), ("after last", last + 1, n)]
        lines.append(f"first break t = {t[first]:.1f} s, last break t = {t[last]:.1f} s; "
                     f"{len(broke)} steps with a break")
    else:
        phases = [("no break", 0, n)]
    for label, a, b in phases:
        seg = s[a:b]
        lines.append(f"  {label:20s} steps {b - a:>9,}  fluid time {(t[b - 1] - (t[a - 1] if a else 0.0)) if b > a else 0:8.1f} s"
                     f"  mean speed-up {seg.mean() if len(seg) else 0:7.1f}  at s=1: {np.count_nonzero(seg == 1):,}")
    # Recovery: from each break step to the next step at the maximum speed-up (or next break).
    # A recovery cut short by the next break is counted as "interrupted".
    at_max = s >= smax
    rec, interrupted = [], 0
    for k, b in enumerate(broke):
        end = broke[k + 1] if k + 1 < len(broke) else n
        hit = np.flatnonzero(at_max[b + 1:end])
        if len(hit):
            rec.append(hit[0] + 1)
        else:
            interrupted += 1
            rec.append(end - b)
    if rec:
        rec = np.array(rec)
        lines.append(f"recovery after a break (steps to s = {smax}): total {rec.sum():,}, median {int(np.median(rec)):,}, "
                     f"max {rec.max():,}; {interrupted} cut short by the next break or the end")
        hist = np.histogram(rec, bins=[0, 250, 500, 1000, 2000, 5000, 10**9])[0]
        lines.append("  recoveries by length <250/250-500/500-1k/1k-2k/2k-5k/>5k: " + "/".join(map(str, hist)))
    return "\n".join(lines)


def main() -> None:
    name, overrides, save = parse(sys.argv[1:])
    cfg = hf.scenario(name).replace(**overrides)
    wall = time.perf_counter()
    tr = trace(cfg)
    print(f"{name} {overrides} loading={cfg.loading}: wall {time.perf_counter() - wall:.0f} s (one step per call)")
    print(table(tr))
    if save:
        np.savez_compressed(save, **tr)


if __name__ == "__main__":
    main()
