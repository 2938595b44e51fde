#!/usr/bin/env python3
"""Our step next to Yade's bonded spheres, in one invocation and one table.

    HYDROFRAC_PEERS=/path/to/peers python bench/run.py   # 25, 50, 100, 200 x 1, 2 threads (~8 min)
    python bench/run.py --sizes 25 50 --threads 1 --yade-model cohfrict
    python bench/run.py --yade-sizes none        # ours only

Ours: ``bench/bench_step.py``'s cases (each in a fresh process, past the stress ramp into the
fluid phase, median of the chunks). Yade: the peer script ``bench_yade_bonded2d.py`` (one layer
of spheres on the same jittered lattice, Delaunay bonds, confinement and a pressurised hole),
run from a temporary directory as ``yade -n -x -jT SCRIPT --n N --steps S --warmup 1000
--model M``. Its path: ``--yade-script``, else ``$HYDROFRAC_PEERS/yade/bench_yade_bonded2d.py``
(the directory holding the peer benchmarks; not part of this repository). Yade is skipped with a
note when the ``yade`` command or the script is missing. The ratio is ours per polygon-step over Yade's per
sphere-step at the same lattice side and thread count (below 1: we are cheaper per particle).
The header gives the machine (CPU model, cores) and the load average before and after.
"""
from __future__ import annotations

import argparse
import os
import platform
import re
import shutil
import subprocess
import sys
import tempfile
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
from bench_step import SCENARIOS, run_case  # noqa: E402

YADE_STEPS = {25: 10000, 50: 5000, 100: 2000, 200: 500}


def default_yade_script() -> str:
    peers = os.environ.get("HYDROFRAC_PEERS")
    return os.path.join(peers, "yade", "bench_yade_bonded2d.py") if peers else ""


def shown(path: str) -> str:
    """The script's path as printed: relative to $HYDROFRAC_PEERS when it lies there."""
    peers = os.environ.get("HYDROFRAC_PEERS")
    if peers and path.startswith(peers.rstrip("/") + "/"):
        return "$HYDROFRAC_PEERS/" + path[len(peers.rstrip("/")) + 1:]
    return path


def cpu_model() -> str:
    try:
        with open("/proc/cpuinfo") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or "unknown CPU"


def load_average() -> str:
    try:
        return " ".join(f"{x:.2f}" for x in os.getloadavg())
    except OSError:
        return "unknown"


def yade_environment() -> dict:
    """Our environment without the virtualenv: Yade runs on the system Python, and the venv's
    numpy/scipy (other versions) break its imports."""
    env = {k: v for k, v in os.environ.items() if k not in ("VIRTUAL_ENV", "PYTHONPATH", "PYTHONHOME")}
    venv = os.environ.get("VIRTUAL_ENV")
    if venv:
        env["PATH"] = os.pathsep.join(p for p in env.get("PATH", "").split(os.pathsep)
                                      if not p.startswith(venv))
    return env


def run_yade(script: str, n: int, threads: int, model: str) -> dict | None:
    """One Yade run; its last ``yade N=... ms_per_step=...`` line as a dict, None on failure."""
    steps = YADE_STEPS.get(n, 500)
    with tempfile.TemporaryDirectory() as tmp:  # Yade writes scratch files into its cwd
        cmd = ["yade", "-n", "-x", f"-j{threads}", script, "--n", str(n), "--steps", str(steps),
               "--warmup", "1000", "--model", model]
        p = subprocess.run(cmd, cwd=tmp, capture_output=True, text=True, env=yade_environment())
    lines = [ln for ln in (p.stdout + p.stderr).splitlines() if ln.startswith("yade N=")]
    if not lines:
        err = (p.stderr.strip().splitlines() or ["no output"])[-1]
        print(f"# yade {n}x{n} -j{threads} failed: {err}", flush=True)
        return None
    kv = dict(re.findall(r"(\w+)=(\S+)", lines[-1]))
    return dict(n=int(kv["N"]), steps=int(kv["steps"]), ms=float(kv["ms_per_step"]),
                us=float(kv["us_per_particle_step"]))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--sizes", type=int, nargs="+", default=[25, 50, 100, 200], help="lattice sides")
    ap.add_argument("--threads", type=int, nargs="+", default=[1, 2])
    ap.add_argument("--scenario", choices=sorted(SCENARIOS), default="tectonic")
    ap.add_argument("--chunks", type=int, default=10)
    ap.add_argument("--yade-script", default=default_yade_script(),
                    help="path of bench_yade_bonded2d.py (default $HYDROFRAC_PEERS/yade/...)")
    ap.add_argument("--yade-model", choices=["jcfpm", "cohfrict"], default="jcfpm")
    ap.add_argument("--yade-sizes", nargs="+", default=["25", "50", "100"],
                    help="sides Yade runs at ('none': ours only)")
    a = ap.parse_args()
    yade_sizes = set() if a.yade_sizes == ["none"] else {int(s) for s in a.yade_sizes}
    have_yade = bool(yade_sizes) and shutil.which("yade") is not None and os.path.isfile(a.yade_script)

    print(f"# {time.strftime('%Y-%m-%d %H:%M:%S UTC', time.gmtime())}; {cpu_model()}; "
          f"{os.cpu_count()} logical CPUs; load average before: {load_average()}")
    print(f"# ours: bench/bench_step.py scenario {a.scenario}, median of {a.chunks} chunks; "
          + (f"Yade: {shown(a.yade_script)} --model {a.yade_model}" if have_yade else
             f"Yade: not run (no `yade` command, or no script at '{shown(a.yade_script)}': "
             "set HYDROFRAC_PEERS or --yade-script)"), flush=True)
    rows = []
    for n in a.sizes:
        for th in a.threads:
            try:
                ours = run_case(n, th, chunks=a.chunks, scenario=a.scenario)
            except subprocess.CalledProcessError as e:
                last = (e.stderr or "").strip().splitlines()[-1:] or ["no output"]
                print(f"# ours {n}x{n} threads {th} failed: {last[0]}", flush=True)
                continue
            yade = run_yade(a.yade_script, n, th, a.yade_model) if have_yade and n in yade_sizes else None
            rows.append((n, th, ours, yade))
            print(f"# done {n}x{n} threads {th}", file=sys.stderr, flush=True)
    print(f"# load average after: {load_average()}")
    print()
    print("| N x N | threads | polygons | dt (s) | steps | ms/step | us/polygon-step | bytes/polygon "
          "| Yade spheres | Yade steps | Yade ms/step | Yade us/sphere-step | ours / Yade |")
    print("|---|---|---|---|---|---|---|---|---|---|---|---|---|")
    one_thread = {}
    for n, th, r, y in rows:
        us = 1e6 * r["s_per_step"] / r["polygons"]
        if th == 1:
            one_thread[n] = r["s_per_step"]
        ys = (f"{y['n']} | {y['steps']} | {y['ms']:.3f} | {y['us']:.3f} | {us / y['us']:.2f}" if y
              else "- | - | - | - | -")
        print(f"| {n}x{n} | {th} | {r['polygons']} | {r['dt']:.2g} | {r['steps']} | {1e3 * r['s_per_step']:.3f} | {us:.3f} | "
              f"{r['bytes_per_polygon']:.0f} | {ys} |")
    speedups = [f"{n}x{n}: {one_thread[n] / r['s_per_step']:.2f}x" for n, th, r, _ in rows
                if th == 2 and n in one_thread]
    if speedups:
        print()
        print("2 threads over 1 thread: " + ", ".join(speedups))


if __name__ == "__main__":
    main()
