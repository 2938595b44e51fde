#!/usr/bin/env python3
"""Wall-clock cost of ``hydrofrac._core.Simulation.step`` on N x N Voronoi rocks.

Each (size, threads) case runs in its own process (RAYON_NUM_THREADS must be set before the
core loads). A case builds the rock, steps past the stress ramp and settling into the fluid
phase (set-up, not timed), then times ``--chunks`` chunks of steps and reads ``stage_times()``
before and after for the per-stage split of the timed window.

    python bench/bench_step.py                       # 25, 50, 100; 1 and 2 threads
    python bench/bench_step.py --sizes 25 --threads 1 --steps 4000
    python bench/bench_step.py --csv                 # one machine-readable line per case

Scenarios: ``tectonic`` (the criterion bench: 69/34.5 MPa borders, column fluid at 50 MPa),
``peer`` (the Yade peer's loads: 10 MPa confinement, 15 MPa in the hole; see
the peer benchmark's README, ``$HYDROFRAC_PEERS/yade/README.md``) and ``injection`` (the bundled
``fig11-cal`` rock and fluid at N x N: constant-rate injection with the leak-off grid, its
rasterization and solves, in dynamic loading, with the well's wall open so that the grid has a
fluid boundary from the first step). Times are medians over the chunks (min in brackets).
"""
from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import time

SCENARIOS = {
    "tectonic": dict(sigma_x=69e6, sigma_y=34.5e6, fluid_model="column", p0=50e6),
    "peer": dict(sigma_x=10e6, sigma_y=10e6, fluid_model="column", p0=15e6),
    "injection": None,  # built from the bundled fig11-cal (scenario_params)
}
DEFAULT_STEPS = {25: 4000, 50: 1000, 100: 300, 200: 100}


def resident_bytes() -> int:
    """Resident set size of this process (Linux /proc), 0 where unknown."""
    try:
        with open("/proc/self/status") as f:
            for line in f:
                if line.startswith("VmRSS:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    return 0


def scenario_params(scenario: str, n: int) -> dict:
    """The core parameters of one bench scenario at N x N."""
    if scenario == "injection":
        from hydrofrac.scenarios import scenario as bundled

        cfg = bundled("fig11-cal").replace(nx=n, ny=n, well_wall="open", loading="dynamic")
        return cfg.core_params()
    return dict(SCENARIOS[scenario], nx=n, ny=n, stress_ramp_time=0.05, settle_max_time=0.05)


def worker(n: int, steps: int, chunks: int, scenario: str) -> dict:
    from hydrofrac import _core

    params = scenario_params(scenario, n)
    # Large rocks have smaller cells somewhere: keep the default step where it is stable, else
    # 0.9 of the critical one (reported in the result).
    dt_critical = _core.critical_dt(dict(params))
    if dt_critical < 1e-4:
        params["dt"] = 0.9 * dt_critical
    rss_before = resident_bytes()
    sim = _core.Simulation(params)
    t0 = time.perf_counter()
    while sim.phase == "settling":
        sim.step(100)
    sim.step(100)
    setup = time.perf_counter() - t0
    before = sim.stage_times()
    per = max(1, steps // chunks)
    times = []
    for _ in range(chunks):
        t = time.perf_counter()
        sim.step(per)
        times.append((time.perf_counter() - t) / per)
    after = sim.stage_times()
    done = per * chunks
    stages = {k: (after[k] - before.get(k, 0.0)) / done for k in after}
    return dict(
        n=n,
        polygons=sim.n_polygons,
        beams=sim.n_beams,
        threads=int(os.environ.get("RAYON_NUM_THREADS", "0")),
        dt=sim.dt,
        steps=done,
        scenario=scenario,
        s_per_step=statistics.median(times),
        s_per_step_min=min(times),
        setup_s=setup,
        stages=stages,
        # Resident memory the simulation added (built, stepped: its buffers are all allocated).
        bytes_per_polygon=(resident_bytes() - rss_before) / sim.n_polygons,
    )


def run_case(n: int, threads: int, steps: int | None = None, chunks: int = 10, scenario: str = "tectonic") -> dict:
    """Runs one (size, threads) case in a fresh process (RAYON_NUM_THREADS is read at load)."""
    steps = steps or DEFAULT_STEPS.get(n, 300)
    env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
    cmd = [sys.executable, os.path.abspath(__file__), "--worker", str(n), "--steps", str(steps),
           "--chunks", str(chunks), "--scenario", scenario]
    out = subprocess.run(cmd, env=env, check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[25, 50, 100])
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--steps", type=int, default=None, help="timed steps per case (default by size)")
    ap.add_argument("--chunks", type=int, default=10)
    ap.add_argument("--scenario", choices=sorted(SCENARIOS), default="tectonic")
    ap.add_argument("--csv", action="store_true", help="print one machine-readable line per case")
    ap.add_argument("--worker", type=int, default=None, help=argparse.SUPPRESS)
    a = ap.parse_args()
    if a.worker is not None:
        print(json.dumps(worker(a.worker, a.steps, a.chunks, a.scenario)))
        return
    rows = []
    for n in a.sizes:
        for th in a.threads:
            r = run_case(n, th, a.steps, a.chunks, a.scenario)
            rows.append(r)
            us_pp = 1e6 * r["s_per_step"] / r["polygons"]
            if a.csv:
                print(f"hydrofrac N={r['polygons']} threads={th} model=polygon+beam scenario={a.scenario} "
                      f"steps={r['steps']} ms_per_step={1e3 * r['s_per_step']:.4f} "
                      f"us_per_particle_step={us_pp:.4f}", flush=True)
    if a.csv:
        return
    print(f"scenario {a.scenario}; median over {a.chunks} chunks (min in brackets)")
    print("| N x N | polygons | beams | threads | steps | ms/step | us/polygon-step |")
    print("|---|---|---|---|---|---|---|")
    for r in rows:
        ms = 1e3 * r["s_per_step"]
        print(f"| {r['n']}x{r['n']} | {r['polygons']} | {r['beams']} | {r['threads']} | {r['steps']} | "
              f"{ms:.3f} ({1e3 * r['s_per_step_min']:.3f}) | {1e3 * ms / r['polygons']:.3f} |")
    print()
    print("per stage, us/step (timed window):")
    names = [k for k in rows[0]["stages"]]
    print("| N | threads | " + " | ".join(names) + " |")
    print("|---|---|" + "---|" * len(names))
    for r in rows:
        print(f"| {r['n']} | {r['threads']} | " + " | ".join(f"{1e6 * r['stages'][k]:.1f}" for k in names) + " |")


if __name__ == "__main__":
    main()
