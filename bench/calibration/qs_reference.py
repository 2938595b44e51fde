"""A quasi-static fig11-cal run against the stored dynamic reference (or any two run directories).

    python bench/calibration/qs_reference.py RUN_DIR [REFERENCE_DIR] [T ...]

prints, up to each time T (and to the end both runs reach), the numbers of the quasi-static
requirement (docs/PERFORMANCE.md "Quasi-static loading"): breakdown, peak, plateau (mean p for
t >= 2000 s), area, broken beams, and V, V_lost, the lost rate and Eq. (15)'s efficiency, each
with its relative difference. The default reference, `reference/fig11-cal-25x25-dynamic`, is
the full-size dynamic run of the bundled fig11-cal (2026-12-25, 26,000,000 steps, 2 h 14 min):
`hydrofrac run fig11-cal --set 'loading="dynamic"'`.
`reference/fig11-25x25-dynamic` is the faithful fig11's (Table I, no break; 26,000,000 steps, 2 h 3 min),
its history kept every 5 s: `python bench/calibration/qs_reference.py RUN_DIR reference/fig11-25x25-dynamic`.
"""
import sys
from pathlib import Path

import numpy as np
import pandas as pd

REFERENCE = Path(__file__).parent / "reference" / "fig11-cal-25x25-dynamic"
PLATEAU_FROM = 2000.0


def measures(run: Path, t_max: float) -> dict:
    history = pd.read_csv(run / "history.csv")
    history = history[history.t <= t_max + 1e-9]
    events = pd.read_csv(run / "events.csv")
    events = events[events.time <= t_max + 1e-9]
    last = history.iloc[-1]
    peak = history.p.idxmax()
    plateau = history[history.t >= PLATEAU_FROM]
    return {
        "breakdown (s)": events.time.min() if len(events) else np.nan,
        "last break (s)": events.time.max() if len(events) else np.nan,
        "peak p (MPa)": history.p[peak] / 1e6,
        "peak at (s)": history.t[peak],
        "p at the end (MPa)": last.p / 1e6,
        "plateau p (MPa)": plateau.p.mean() / 1e6 if len(plateau) else np.nan,
        "area (m2)": last.area,
        "broken beams": float(last.n_broken),
        "V (m3)": last.V,
        "V_lost (m3)": last.V_lost,
        "q_lost (m3/s)": last.q_lost,
        "efficiency (%)": 100 * (last.V_injected - last.V_lost) / last.V_injected if last.V_injected > 0 else np.nan,
    }


def main(argv: list) -> None:
    if not argv:
        sys.exit(__doc__)
    run = Path(argv[0])
    reference = Path(argv[1]) if len(argv) > 1 and not argv[1].replace(".", "").isdigit() else REFERENCE
    times = [float(t) for t in argv[1:] if t.replace(".", "").isdigit()]
    end = min(pd.read_csv(d / "history.csv").t.max() for d in (run, reference))
    for t_max in sorted({t for t in times if t < end} | {end}):
        print(f"--- to t = {t_max:g} s: {run} against {reference}")
        ours, theirs = measures(run, t_max), measures(reference, t_max)
        for name, value in ours.items():
            ref = theirs[name]
            diff = 100 * (value - ref) / ref if ref and np.isfinite(ref) else np.nan
            print(f"{name:20s} {value:12.5g} {ref:12.5g} {diff:+8.3f} %")


if __name__ == "__main__":
    main(sys.argv[1:])
