"""Figures of a sweep (``hf.plotting`` style): a result against a grid key, mean +- standard
error over the seeds, e.g. Fig. 6 (fractal dimension vs array size) and Fig. 8's anisotropy
vs sigma_x / sigma_y. The bundled sweeps say what to draw in their ``[plot]`` table.
"""
from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any, Optional, Sequence, Union

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from .plotting import _new_figure, _save, _styled

__all__ = ["seed_statistics", "statistics_lines", "sweep_figure", "plot_sweep"]

LABELS = {"nx": "polygons per side (array nx x nx)", "n_broken": "broken beams",
          "fracture_area": "fracture area A - A$_0$ (m$^2$)", "peak_pressure": "peak pressure (Pa)",
          "breakdown_time": "breakdown time (s)", "fractal_dimension": "fractal dimension d",
          "anisotropy": "anisotropy (x extent / y extent)", "efficiency": "efficiency $\\eta$",
          "wall_time_s": "wall time per run (s)"}


def seed_statistics(summary: pd.DataFrame, x: str, y: str, series: Sequence[str] = ()) -> pd.DataFrame:
    """Per value of ``x`` (and of the ``series`` keys): mean of ``y`` over the ``ok`` points
    with a finite ``y``, its standard error (sample std / sqrt(n); NaN for n = 1) and n.
    Sorted by the series keys, then ``x``."""
    values = summary[y].astype(float)
    ok = summary.assign(**{y: values})[(summary["status"] == "ok") & np.isfinite(values)]
    keys = [*series, x]
    grouped = ok.groupby(keys)[y]
    stats = pd.DataFrame({"mean": grouped.mean(), "stderr": grouped.std(ddof=1) / np.sqrt(grouped.count()),
                          "n": grouped.count()})
    return stats.reset_index().sort_values(keys).reset_index(drop=True)


def _mean_and_error(mean: float, stderr: float) -> str:
    """``mean +- stderr`` with the error to two significant digits and the mean to the same
    decimal place (``1.2440 +- 0.0043``); the mean alone to 4 digits without a finite error."""
    if not (np.isfinite(stderr) and stderr > 0 and np.isfinite(mean)):
        return f"{mean:.4g}"
    decimals = max(0, 1 - int(math.floor(math.log10(stderr))))
    return f"{mean:.{decimals}f} +- {stderr:.{decimals}f}"


def statistics_lines(summary: pd.DataFrame, x: str, y: str, series: Sequence[str] = ()) -> list[str]:
    """What the sweep's figure shows, as text: a header, then one line per value of ``x`` (and
    of the ``series`` keys) with the mean +- standard error of ``y`` and n, and how many ``ok``
    points there have no finite ``y`` (e.g. no fracture, hence no fractal dimension), so that a
    mean over fewer seeds than were run is never silent."""
    stats = seed_statistics(summary, x, y, series)
    keys = [*series, x]
    ok = summary[summary["status"] == "ok"]
    lines = [f"{y} by {', '.join(keys)} (mean +- standard error over the seeds):"]
    for row in stats.to_dict("records"):  # keeps each column's type (iterrows would make 40 a 40.0)
        where = np.logical_and.reduce([ok[k] == row[k] for k in keys])
        missing = int((~np.isfinite(ok.loc[where, y].astype(float))).sum())
        label = " ".join(f"{k} {row[k]}" for k in keys)
        note = f"; {missing} of {missing + int(row['n'])} without a value" if missing else ""
        lines.append(f"  {label}: {_mean_and_error(row['mean'], row['stderr'])} (n = {int(row['n'])}{note})")
    return lines


@_styled
def sweep_figure(summary: pd.DataFrame, x: str, y: str, x_over: float = 1.0,
                 xlabel: Optional[str] = None, ylabel: Optional[str] = None,
                 title: Optional[str] = None, reference: Sequence[float] = (),
                 reference_label: Optional[str] = None, series: Sequence[str] = ()) -> Figure:
    """``y`` (mean +- stderr over seeds) against ``x`` / ``x_over``, one line per combination of
    the ``series`` keys; horizontal dashed lines at ``reference`` (e.g. the 1.44 and 1.39 of
    Ref. [11] in Fig. 6). The number of seeds behind each point is written beside it."""
    stats = seed_statistics(summary, x, y, series)
    fig, (ax,) = _new_figure(figsize=(5.6, 4.4))
    groups = stats.groupby(list(series), sort=False) if series else [((), stats)]
    for k, (key, part) in enumerate(groups):
        key = key if isinstance(key, tuple) else (key,)
        name = " ".join(str(v) for v in key)  # the values only: the keys go in the legend title
        xs = part[x].to_numpy(dtype=float) / x_over
        ax.errorbar(xs, part["mean"], yerr=np.nan_to_num(part["stderr"].to_numpy(dtype=float)),
                    fmt="o-", color=f"C{k}", capsize=3,
                    label=name or "mean $\\pm$ standard error")
        for xv, yv, n in zip(xs, part["mean"], part["n"]):
            ax.annotate(f"n={n}", (xv, yv), textcoords="offset points", xytext=(5, -12), fontsize=8,
                        color="0.35")
    for k, level in enumerate(reference):
        ax.axhline(level, color="k", ls="--", lw=1,
                   label=(reference_label or "reference") if k == 0 else None)
    ax.set_xlabel(xlabel or LABELS.get(x, x))
    ax.set_ylabel(ylabel or LABELS.get(y, y))
    if title:
        ax.set_title(title)
    ax.grid(alpha=0.3)
    ax.legend(loc="best", fontsize=8, title=", ".join(series) if series else None, title_fontsize=8)
    return fig


def plot_sweep(result: Any, path: Optional[Union[str, os.PathLike]] = None) -> Optional[Path]:
    """Draw a :class:`~hydrofrac.sweep.SweepResult` as its spec's ``[plot]`` table says and
    write it (PNG; default ``OUT/<y>_vs_<x>.png``). None when there is no ``[plot]`` or no
    ``ok`` point with a finite result."""
    plot = dict(result.spec.plot)
    if not plot:
        return None
    x, y = plot.pop("x"), plot.pop("y")
    over_key = plot.pop("x_over", None)
    x_over = float(getattr(result.spec.base, over_key)) if over_key else 1.0
    if not math.isfinite(x_over) or x_over == 0:
        raise ValueError(f"plot.x_over: {over_key} is {x_over:g} in the base config; cannot divide by it")
    if not len(seed_statistics(result.summary, x, y, plot.get("series", ()))):
        return None
    fig = sweep_figure(result.summary, x, y, x_over=x_over, **plot)
    target = Path(path) if path is not None else Path(result.out_dir) / f"{y}_vs_{x}.png"
    return _save(fig, target)
