"""Figures of a run, after the paper's Figs. 4-12 (matplotlib, no pyplot, no display needed).

Each figure function takes a Result-like object (``.history``, ``.events``, ``.snapshots``,
``.config``; see docs/PYTHON_API_CONTRACT.md) and returns a ``matplotlib.figure.Figure``.
:func:`plot_run` writes every figure the data supports into a directory.
"""
from __future__ import annotations

import functools
import os
from pathlib import Path
from typing import Callable, Optional, Union

import matplotlib
from matplotlib import ticker
import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import LineCollection, PolyCollection
from matplotlib.figure import Figure
from matplotlib.lines import Line2D
from matplotlib.patches import Patch, Polygon

from . import analysis
from .io import RUN_FIGURES

__all__ = ["fracture_map", "fracture_alone", "histories", "pore_pressure_map",
           "injection_pressure", "leakoff_panels", "growth", "growth_window", "box_counting_plot", "fracture_gif",
           "plot_run", "DPI"]

DPI = 150
STYLE = {"font.size": 10, "axes.titlesize": 11, "axes.labelsize": 10.5, "legend.fontsize": 9,
         "xtick.labelsize": 9, "ytick.labelsize": 9, "axes.grid": False, "savefig.dpi": DPI}
ROCK_FACE, ROCK_EDGE = "#efe9dd", "0.55"
FLUID_COLOR, WET_COLOR, BROKEN_COLOR = "#2f6db5", "#d01c1c", "#f08080"
PAPER_T0 = 1600.0  # Fig. 12 bottom: t0 = 1600 s


def _styled(func: Callable) -> Callable:
    """Run a figure function inside the module's rc style (font sizes, dpi)."""
    @functools.wraps(func)
    def wrapper(*args, **kwargs):
        with matplotlib.rc_context(STYLE):
            return func(*args, **kwargs)
    return wrapper


def _new_figure(nrows: int = 1, figsize=(6.4, 5.6), sharex: bool = False):
    """A Figure with an Agg canvas and a column of ``nrows`` axes (constrained layout)."""
    fig = Figure(figsize=figsize, layout="constrained")
    FigureCanvasAgg(fig)
    axes = fig.subplots(nrows, 1, sharex=sharex, squeeze=False)[:, 0]
    return fig, axes


def _get(obj, name: str, default=None):
    """Attribute or mapping item ``name`` of ``obj`` (snapshots and configs may be either)."""
    if obj is None:
        return default
    if isinstance(obj, dict):
        return obj.get(name, default)
    return getattr(obj, name, default)


def _plain_log_ticks(ax) -> None:
    """Log axes labelled 2, 5, 10, 20 ... instead of 2x10^0 (minor labels on short spans)."""
    def label(value, _pos):
        mantissa = value / 10 ** np.floor(np.log10(value)) if value > 0 else 0
        return f"{value:g}" if round(mantissa) in (1, 2, 5) else ""
    for axis in (ax.xaxis, ax.yaxis):
        axis.set_major_formatter(ticker.FuncFormatter(lambda v, p: f"{v:g}"))
        lo, hi = axis.get_view_interval()
        if lo > 0 and hi / lo < 300:
            axis.set_minor_formatter(ticker.FuncFormatter(label))


def _snapshots(res) -> list:
    return list(_get(res, "snapshots", None) or [])


def _snapshot(res, index: int):
    snaps = _snapshots(res)
    if not snaps:
        raise ValueError("the result has no snapshots to draw")
    return snaps[index]


def _segments(array) -> np.ndarray:
    """(W, 4) x0, y0, x1, y1 rows -> (W, 2, 2) for a LineCollection."""
    arr = np.asarray(array if array is not None else np.empty((0, 4)), dtype=float)
    return arr.reshape(-1, 2, 2)


def _boundary(snap) -> np.ndarray:
    arr = np.asarray(_get(snap, "boundary", None) if snap is not None else None, dtype=float)
    return arr.reshape(-1, 2) if arr.size else np.empty((0, 2))


def _run_label(res) -> str:
    """Short text naming the run and its tectonic stresses, for titles."""
    cfg = _get(res, "config")
    name = _get(cfg, "name", None)
    sx, sy = _get(cfg, "sigma_x", None), _get(cfg, "sigma_y", None)
    parts = [str(name)] if name and name != "custom" else []
    if sx is not None and sy is not None:
        parts.append(f"$\\sigma_x$ = {sx / 1e6:.1f} MPa, $\\sigma_y$ = {sy / 1e6:.1f} MPa")
    return ", ".join(parts)


def _domain_limits(res) -> tuple[float, float, float, float]:
    """(x0, x1, y0, y1) covering the polygons of every snapshot, with a small margin."""
    points = [np.vstack(_get(s, "polygons")) for s in _snapshots(res) if _get(s, "polygons")]
    points += [_boundary(s) for s in _snapshots(res)]
    allp = np.vstack([p for p in points if len(p)] or [np.zeros((1, 2))])
    lo, hi = allp.min(axis=0), allp.max(axis=0)
    pad = 0.02 * max(float(np.max(hi - lo)), 1e-9)
    return lo[0] - pad, hi[0] + pad, lo[1] - pad, hi[1] + pad


def _draw_fluid(ax, snap, outline: Optional[str] = None, fill_zorder: float = 2) -> None:
    """Fill the fluid region (from ``boundary``) and draw the wet/broken sides. Drawn under the
    rock (``fill_zorder`` < 1), only the gaps show: the hole and the opened cracks, not the
    fragments that the fluid walk encloses."""
    boundary = _boundary(snap)
    if len(boundary) >= 3:
        ax.add_patch(Polygon(boundary, closed=True, facecolor=FLUID_COLOR, alpha=0.85,
                             edgecolor=outline or "none", linewidth=0.8, zorder=fill_zorder))
    ax.add_collection(LineCollection(_segments(_get(snap, "broken")), colors=BROKEN_COLOR,
                                     linewidths=0.8, zorder=3))
    ax.add_collection(LineCollection(_segments(_get(snap, "wet_sides")), colors=WET_COLOR,
                                     linewidths=1.3, zorder=4))


def _finish_map_axes(ax, title: str) -> None:
    """Equal aspect, axes in metres, the title."""
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title(title)


def _draw_fracture_map(ax, res, index: int, limits=None) -> None:
    snap = _snapshot(res, index)
    polygons = [np.asarray(p, dtype=float) for p in (_get(snap, "polygons") or [])]
    ax.add_collection(PolyCollection(polygons, facecolors=ROCK_FACE, edgecolors=ROCK_EDGE,
                                     linewidths=0.3, zorder=1))
    _draw_fluid(ax, snap, fill_zorder=0.5)
    x0, x1, y0, y1 = limits or _domain_limits(res)
    ax.set_xlim(x0, x1)
    ax.set_ylim(y0, y1)
    ax.set_aspect("equal")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    label = _run_label(res)
    ax.set_title(f"Fracture at t = {float(_get(snap, 't', 0.0)):.4g} s" + (f"\n{label}" if label else ""))
    ax.legend(handles=[Patch(color=FLUID_COLOR, label="fluid region"),
                       Line2D([], [], color=WET_COLOR, lw=1.3, label="wet side"),
                       Line2D([], [], color=BROKEN_COLOR, lw=0.8, label="broken side (dry)")],
              loc="upper right", framealpha=0.9)


@_styled
def fracture_map(res, snapshot: int = -1) -> Figure:
    """Rock polygons (thin grey edges), wet sides (red), broken dry sides (light red) and the
    fluid region (blue) of snapshot ``snapshot``; equal aspect, axes in m (Figs. 4 top, 8)."""
    fig, (ax,) = _new_figure(figsize=(6.4, 6.4))
    _draw_fracture_map(ax, res, snapshot)
    return fig


@_styled
def fracture_alone(res, snapshot: int = -1) -> Figure:
    """The fluid region and its wet sides without the rock, zoomed on the fracture (Fig. 4
    bottom)."""
    snap = _snapshot(res, snapshot)
    fig, (ax,) = _new_figure(figsize=(6.0, 6.0))
    _draw_fluid(ax, snap, outline="navy")
    pts = np.vstack([_boundary(snap), _segments(_get(snap, "wet_sides")).reshape(-1, 2)])
    if len(pts):
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        centre, half = 0.5 * (lo + hi), 0.55 * max(float(np.max(hi - lo)), 1e-6)
        ax.set_xlim(centre[0] - half, centre[0] + half)
        ax.set_ylim(centre[1] - half, centre[1] + half)
    _finish_map_axes(ax, f"Fracture alone, t = {float(_get(snap, 't', 0.0)):.4g} s")
    return fig


def _time_panels(res, history, panels, title: str, figsize) -> Figure:
    """Stacked panels against t sharing the axis: ``panels`` are (column, scale, label, colour,
    drawn as steps), the title gets the run's label."""
    fig, axes = _new_figure(len(panels), figsize=figsize, sharex=True)
    t = history["t"].to_numpy(dtype=float)
    for ax, (column, scale, label, color, steps) in zip(axes, panels):
        values = history[column].to_numpy(dtype=float) * scale
        if steps:
            ax.step(t, values, where="post", color=color, lw=1.2)
        else:
            ax.plot(t, values, color=color, lw=1.2)
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        # Plain values: a nearly constant pressure would otherwise read "+1.034e2" offsets.
        ax.ticklabel_format(axis="y", style="plain", useOffset=False)
    axes[-1].set_xlabel("t (s)")
    label = _run_label(res)
    axes[0].set_title(title + (f"\n{label}" if label else ""))
    return fig


@_styled
def histories(res) -> Figure:
    """Fluid pressure (MPa), fracture area (m^2) and perimeter (m) against time (Figs. 7, 9)."""
    return _time_panels(res, analysis.fluid_history(res), [
        ("p", 1e-6, "pressure (MPa)", "C0", False), ("area", 1.0, "area (m$^2$)", "C1", False),
        ("perimeter", 1.0, "perimeter (m)", "C2", False)],
        "Fluid pressure, fracture area and perimeter", (6.4, 7.2))


def growth_window(res) -> tuple[float, float]:
    """[0, t] around the breaking of a run: to the last break plus a third of the time from the
    first break (at least 10 % past it), within the recorded history; the whole history without
    breaks. A column-law run breaks within seconds and then waits out the equilibrium window,
    which squeezes the steps of Fig. 7 into the first few percent of the history's time axis."""
    history = analysis.fluid_history(res)
    t_end = float(history["t"].max())
    events = _get(res, "events")
    times = np.asarray(events["time"], dtype=float) if events is not None and len(events) else np.zeros(0)
    times = times[times > 0]
    if not len(times):
        return 0.0, t_end
    last = float(times.max())
    return 0.0, min(t_end, max(last + (last - float(times.min())) / 3, 1.1 * last))


@_styled
def growth(res) -> Figure:
    """Fig. 7 as the paper draws it, on the growth window (:func:`growth_window`): the fluid
    pressure (MPa) falling in steps and the broken beams (count) rising in jumps."""
    history = analysis.fluid_history(res)
    start, stop = growth_window(res)
    window = history[(history["t"] >= start) & (history["t"] <= stop)]
    return _time_panels(res, window, [
        ("p", 1e-6, "pressure (MPa)", "C0", False), ("n_broken", 1.0, "broken beams (count)", "C3", True)],
        "Growth: pressure and broken beams", (6.4, 5.6))


def _pore_snapshot(res, index: int):
    """Snapshot ``index``; for -1 the last snapshot that carries a pore-pressure field."""
    snaps = _snapshots(res)
    if index == -1:
        with_field = [s for s in snaps if _get(s, "pore_pressure") is not None]
        snap = with_field[-1] if with_field else None
    else:
        snap = snaps[index]
    if snap is None or _get(snap, "pore_pressure") is None:
        raise ValueError("no pore-pressure field in this snapshot (run without leak-off?)")
    return snap


@_styled
def pore_pressure_map(res, snapshot: int = -1) -> Figure:
    """Pore pressure (MPa) over the grid with a colorbar and the fracture outline (Fig. 10).

    ``snapshot=-1`` takes the last snapshot that has a pore-pressure field."""
    snap = _pore_snapshot(res, snapshot)
    field = np.asarray(_get(snap, "pore_pressure"), dtype=float) / 1e6
    x0, y0, x1, y1 = _get(snap, "pore_extent") or (0.0, 0.0, field.shape[1], field.shape[0])
    fig, (ax,) = _new_figure(figsize=(6.8, 5.8))
    image = ax.imshow(field, origin="lower", extent=(x0, x1, y0, y1), cmap="viridis",
                      interpolation="nearest")
    fig.colorbar(image, ax=ax, label="pore pressure (MPa)", shrink=0.9)
    boundary = _boundary(snap)
    if len(boundary) >= 3:
        closed = np.vstack([boundary, boundary[:1]])
        ax.plot(closed[:, 0], closed[:, 1], color="white", lw=1.2, label="fracture")
        ax.legend(loc="upper right", framealpha=0.8)
    _finish_map_axes(ax, f"Pore pressure at t = {float(_get(snap, 't', 0.0)):.4g} s")
    return fig


@_styled
def injection_pressure(res) -> Figure:
    """Injection pressure (MPa) against time with the three stages of
    :func:`hydrofrac.analysis.stages` marked by vertical lines (Fig. 11)."""
    history = analysis.fluid_history(res)
    st = analysis.stages(res)
    fig, (ax,) = _new_figure(figsize=(6.8, 4.4))
    ax.plot(history["t"], history["p"] / 1e6, color="C0", lw=1.2, label="fluid pressure")
    ax.axhline(st.p_equilibrium / 1e6, color="0.3", ls=":", lw=1,
               label=f"equilibrium {st.p_equilibrium / 1e6:.1f} MPa")
    edges = [st.t_start, *st.boundaries, st.t_end]
    for boundary in st.boundaries:
        ax.axvline(boundary, color="0.4", ls="--", lw=1)
    for numeral, (a, b) in zip(("I", "II", "III"), zip(edges[:-1], edges[1:])):
        ax.text(0.5 * (a + b), 0.97, numeral, transform=ax.get_xaxis_transform(), ha="center",
                va="top", fontsize=11, fontweight="bold", color="0.3")
    ax.set_xlabel("t (s)")
    ax.set_ylabel("pressure (MPa)")
    ax.ticklabel_format(axis="y", style="plain", useOffset=False)
    ax.set_title("Injection pressure and stages: " + ", ".join(f"{b:.0f} s" for b in st.boundaries))
    ax.legend(loc="lower right")
    ax.grid(alpha=0.3)
    return fig


def default_t0(res) -> float:
    """Fig. 12's t0: 1600 s when the run lasts more than 2000 s, else 60% of the run."""
    t = analysis.fluid_history(res)["t"].to_numpy(dtype=float)
    return PAPER_T0 if t[-1] > 2000.0 else float(t[0] + 0.6 * (t[-1] - t[0]))


@_styled
def leakoff_panels(res, t0: Optional[float] = None) -> Figure:
    """Leak-off rate, volumes, and the late-stage power law V - V0 ~ (t - t0)^n in log-log
    with its fit (Fig. 12). ``t0`` defaults to :func:`default_t0`."""
    history = analysis.fluid_history(res)
    t0 = default_t0(res) if t0 is None else float(t0)
    t = history["t"].to_numpy(dtype=float)
    volume = history["V"].to_numpy(dtype=float)
    fig, axes = _new_figure(3, figsize=(6.4, 8.4))
    axes[0].plot(t, history["q_lost"], color="C3", lw=1.2, label="$q_{lost}$")
    q = _get(_get(res, "config"), "injection_rate", None)
    if q:
        axes[0].axhline(q, color="0.3", ls="--", lw=1, label=f"injection rate q = {q:g} m$^3$/s")
    top = max(float(np.nanmax(history["q_lost"])) if len(history) else 0.0, q or 0.0)
    axes[0].set_ylim(min(0.0, float(np.nanmin(history["q_lost"]))), 1.25 * top if top > 0 else 1.0)
    axes[0].set_ylabel("lost rate (m$^3$/s)")
    axes[0].set_title("Leak-off rate, volumes and late-stage growth")
    axes[1].plot(t, volume, color="C0", lw=1.2, label="fracture volume V")
    if "V_lost" in history:
        axes[1].plot(t, history["V_lost"], color="C3", lw=1.0, ls="--", label="lost volume")
    axes[1].axvline(t0, color="0.4", ls=":", lw=1, label=f"t$_0$ = {t0:.4g} s")
    axes[1].set_ylabel("volume (m$^3$)")
    for ax, where in zip(axes[:2], ("lower right", "upper left")):
        ax.set_xlabel("t (s)")
        ax.grid(alpha=0.3)
        ax.legend(loc=where)
    ax = axes[2]
    v0 = float(np.interp(t0, t, volume))
    late = (t > t0) & (volume > v0)
    ax.loglog(t[late] - t0, volume[late] - v0, "o", ms=3, color="C0", label="simulation")
    try:
        fit = analysis.power_law_fit(t, volume, t0=t0)
        dt = np.geomspace((t[late] - t0).min(), (t[late] - t0).max(), 50)
        ax.loglog(dt, fit.prefactor * dt**fit.exponent, color="k", lw=1.2,
                  label=f"fit n = {fit.exponent:.3f} $\\pm$ {fit.stderr:.3f}, r$^2$ = {fit.r2:.4f}")
    except ValueError:
        pass
    if late.any():
        _plain_log_ticks(ax)
    else:
        # A log-log panel cannot show a volume that does not grow: say so instead of an empty frame.
        ax.text(0.5, 0.5, f"V does not grow after t$_0$ = {t0:.4g} s\n(V$_0$ = {v0:.3g} m$^3$, "
                f"final {volume[-1]:.3g} m$^3$): no power law", transform=ax.transAxes, ha="center",
                va="center", color="0.3")
    ax.set_xlabel(f"t - t$_0$ (s), t$_0$ = {t0:.4g} s")
    ax.set_ylabel("V - V$_0$ (m$^3$)")
    ax.grid(alpha=0.3, which="both")
    if late.any():
        ax.legend(loc="upper left")
    return fig


@_styled
def box_counting_plot(fit) -> Figure:
    """Box counts N(s) against box size s in log-log with the fitted power law (Fig. 5)."""
    fig, (ax,) = _new_figure(figsize=(5.6, 4.4))
    sizes, counts = np.asarray(fit.sizes), np.asarray(fit.counts)
    ax.loglog(sizes, counts, "o", color="C0", label="box counts")
    line = np.geomspace(sizes.min(), sizes.max(), 50)
    ax.loglog(line, fit.predict(line), color="k", lw=1.2,
              label=f"d = {fit.dimension:.3f} $\\pm$ {fit.stderr:.3f}, r$^2$ = {fit.r2:.4f}")
    _plain_log_ticks(ax)
    ax.set_xlabel("box size s (m)")
    ax.set_ylabel("number of boxes N")
    ax.set_title("Box-counting dimension of the fracture perimeter")
    ax.grid(alpha=0.3, which="both")
    ax.legend()
    return fig


@_styled
def fracture_gif(res, path: Union[str, os.PathLike], fps: int = 4, max_frames: int = 60) -> Path:
    """Animated GIF of :func:`fracture_map` over the snapshots (PillowWriter); returns path.

    At most ``max_frames`` frames, evenly spread over the snapshots with the first and the
    last among them: a frame costs ~0.3 s to draw, and a run with hundreds of snapshots (the
    faithful fig11 keeps 261) would spend minutes on its animation."""
    from matplotlib.animation import FuncAnimation, PillowWriter

    if isinstance(max_frames, bool) or not isinstance(max_frames, int) or max_frames < 2:
        raise ValueError(f"max_frames: must be an integer >= 2, got {max_frames!r}")
    snaps = _snapshots(res)
    if not snaps:
        raise ValueError("the result has no snapshots to animate")
    frames = sorted({round(k) for k in np.linspace(0, len(snaps) - 1, min(len(snaps), max_frames))})
    fig, (ax,) = _new_figure(figsize=(5.6, 5.6))
    limits = _domain_limits(res)

    def draw(index: int):
        ax.clear()
        _draw_fracture_map(ax, res, index, limits)
        return []

    path = Path(path)
    animation = FuncAnimation(fig, draw, frames=frames, blit=False)
    temporary = path.with_name(path.stem + ".tmp.gif")
    animation.save(temporary, writer=PillowWriter(fps=fps), dpi=100)
    os.replace(temporary, path)
    return path


def _load_result(path: Path):
    """``hydrofrac.load_result`` imported lazily (keeps this module free of the core)."""
    from . import load_result
    return load_result(path)


def _is_injection(res) -> bool:
    model = _get(_get(res, "config"), "fluid_model", None)
    if model is not None:
        return model == "injection"
    history = _get(res, "history")
    return "V_injected" in history and float(history["V_injected"].iloc[-1]) > 0


def _save(fig: Figure, path: Path) -> Path:
    """Write ``fig`` as PNG atomically (temporary name, then rename)."""
    temporary = path.with_name(path.stem + ".tmp.png")
    fig.savefig(temporary, dpi=DPI, format="png")
    os.replace(temporary, path)
    return path


def plot_run(run, out_dir: Optional[Union[str, os.PathLike]] = None) -> list[Path]:
    """Write every figure the data supports as PNG (dpi 150) plus ``fracture.gif``.

    ``growth.png`` (pressure and broken beams over the breaking, :func:`growth`) is written
    for runs with breaks that are not injection runs. ``run`` is a Result-like object or a run directory (loaded with
    ``hydrofrac.load_result``); ``out_dir`` defaults to the run directory and is required for
    an object. The pore-pressure map is skipped without pore data, the injection pressure and
    leak-off panels when the run is not an injection run, snapshot figures without snapshots,
    the box-counting plot when the boundary is too coarse. Returns the written paths.
    """
    if isinstance(run, (str, os.PathLike)):
        res = _load_result(Path(run))
        out = Path(out_dir) if out_dir is not None else Path(run)
    else:
        if out_dir is None:
            raise ValueError("out_dir: required when plotting a Result object")
        res, out = run, Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    snaps = _snapshots(res)
    history = _get(res, "history")
    written: list[Path] = []
    jobs: list[tuple[str, Callable[[], Figure]]] = []
    if history is not None and len(history):
        jobs.append((RUN_FIGURES["histories"], lambda: histories(res)))
        events = _get(res, "events")
        if not _is_injection(res) and events is not None and len(events) and "n_broken" in history:
            jobs.append((RUN_FIGURES["growth"], lambda: growth(res)))
        if _is_injection(res):
            jobs.append((RUN_FIGURES["injection_pressure"], lambda: injection_pressure(res)))
            jobs.append((RUN_FIGURES["leakoff"], lambda: leakoff_panels(res)))
    if snaps:
        jobs.append((RUN_FIGURES["fracture_map"], lambda: fracture_map(res)))
        if len(_boundary(snaps[-1])) >= 3:
            jobs.append((RUN_FIGURES["fracture_alone"], lambda: fracture_alone(res)))
            try:
                fit = analysis.box_counting_dimension(_boundary(snaps[-1]), closed=True)
                jobs.append((RUN_FIGURES["box_counting"], lambda: box_counting_plot(fit)))
            except ValueError:
                pass
        if any(_get(s, "pore_pressure") is not None for s in snaps):
            jobs.append((RUN_FIGURES["pore_pressure"], lambda: pore_pressure_map(res)))
    for name, make in jobs:
        written.append(_save(make(), out / name))
    if snaps:
        written.append(fracture_gif(res, out / RUN_FIGURES["fracture_gif"]))
    return written
