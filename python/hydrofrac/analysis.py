"""Post-processing of simulation results: fractal dimension, power laws, efficiency, stages.

Every function that takes ``res`` accepts any Result-like object: it needs ``.history`` (a
pandas DataFrame with the columns of ``docs/PYTHON_API_CONTRACT.md``) and, for ``stages``,
``.events`` (beam breaks). Nothing here imports the compiled core.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Optional, Sequence

import numpy as np
import pandas as pd

__all__ = [
    "Fit",
    "PowerLawFit",
    "Stages",
    "box_counting_dimension",
    "power_law_fit",
    "efficiency",
    "efficiency_series",
    "stages",
    "equilibrium_pressure",
    "fluid_history",
]


# --------------------------------------------------------------------------- least squares
def _linear_fit(x: np.ndarray, y: np.ndarray) -> tuple[float, float, float, float]:
    """Ordinary least squares y = a + b x. Returns (slope, stderr of slope, r^2, intercept).

    The slope's standard error is sqrt(SSR / (n - 2) / Sxx), the same as
    ``scipy.stats.linregress``; it is NaN for n = 2 points.
    """
    x = np.asarray(x, dtype=float)
    y = np.asarray(y, dtype=float)
    n = x.size
    xm, ym = x.mean(), y.mean()
    sxx = float(np.sum((x - xm) ** 2))
    syy = float(np.sum((y - ym) ** 2))
    if sxx == 0.0:
        raise ValueError("all abscissae are equal; cannot fit a line")
    slope = float(np.sum((x - xm) * (y - ym)) / sxx)
    intercept = float(ym - slope * xm)
    residual = y - (intercept + slope * x)
    ssr = float(np.sum(residual**2))
    r2 = 1.0 - ssr / syy if syy > 0 else 1.0
    stderr = float(np.sqrt(ssr / (n - 2) / sxx)) if n > 2 else float("nan")
    return slope, stderr, r2, intercept


# --------------------------------------------------------------------------- box counting
@dataclass(frozen=True)
class Fit:
    """Box-counting fit  log N' = intercept + dimension * log(1/s).

    ``sizes`` are the box sizes s (m), ``counts`` the number N(s) of occupied boxes (mean
    over the grid offsets), ``stderr`` the standard error of the slope, ``r2`` its r^2.
    N' = N - ``end_boxes``: 1 for an open curve (the box of its second end, see
    :func:`box_counting_dimension`), 0 for a closed one.
    """

    dimension: float
    stderr: float
    r2: float
    sizes: np.ndarray = field(repr=False)
    counts: np.ndarray = field(repr=False)
    intercept: float = 0.0
    end_boxes: float = 0.0

    def predict(self, sizes: np.ndarray | Sequence[float]) -> np.ndarray:
        """Fitted N(s) = end_boxes + exp(intercept) * s^-dimension."""
        s = np.asarray(sizes, dtype=float)
        return self.end_boxes + np.exp(self.intercept) * s ** (-self.dimension)


def _boxes_touched(points: np.ndarray, size: float, offset: np.ndarray) -> int:
    """Exact number of grid boxes (side ``size``, grid shifted by ``offset`` boxes) that the
    polyline ``points`` passes through: the boxes of the vertices plus, at every crossing of
    a grid line, the two boxes on either side of it."""
    p = points / size + offset
    a, b = p[:-1], p[1:]
    cells = [np.floor(p).astype(np.int64)]
    for axis in (0, 1):
        other = 1 - axis
        lo = np.minimum(a[:, axis], b[:, axis])
        hi = np.maximum(a[:, axis], b[:, axis])
        first = np.floor(lo).astype(np.int64) + 1  # grid lines strictly inside the segment
        n_lines = np.maximum(np.ceil(hi).astype(np.int64) - first, 0)
        seg = np.repeat(np.arange(len(a)), n_lines)
        if seg.size == 0:
            continue
        line = first[seg] + (np.arange(seg.size) - np.repeat(np.cumsum(n_lines) - n_lines, n_lines))
        t = (line - a[seg, axis]) / (b[seg, axis] - a[seg, axis])
        across = np.floor(a[seg, other] + t * (b[seg, other] - a[seg, other])).astype(np.int64)
        for side in (line - 1, line):
            cell = np.empty((seg.size, 2), dtype=np.int64)
            cell[:, axis], cell[:, other] = side, across
            cells.append(cell)
    keys = np.vstack(cells) @ _CELL_KEY
    return int(np.unique(keys).size)


_CELL_KEY = np.array([4_000_037, 1], dtype=np.int64)  # (ix, iy) -> unique integer key
_FINE_SEGMENTS = 3.0  # smallest box: 3 typical segments (the polyline is straight below one)
_COARSE_FALLBACK = (1.0, 4.0)  # window for coarse curves: 1 segment .. extent / 4
_MIN_WINDOW = 4.0  # the preferred window must span a factor 4 in s, else the fallback is used


def _default_sizes(seg_length: float, extent: float, n_sizes: int, min_boxes_across: int) -> np.ndarray:
    """Log-spaced box sizes over the scaling window (see :func:`box_counting_dimension`)."""
    s_lo, s_hi = _FINE_SEGMENTS * seg_length, extent / min_boxes_across
    if s_hi < _MIN_WINDOW * s_lo:
        s_lo, s_hi = _COARSE_FALLBACK[0] * seg_length, extent / _COARSE_FALLBACK[1]
    if s_hi <= s_lo:
        return np.empty(0)
    return np.geomspace(s_lo, s_hi, n_sizes)


def box_counting_dimension(
    xy: np.ndarray,
    sizes: Optional[Sequence[float]] = None,
    n_sizes: int = 12,
    closed: bool = False,
    min_boxes_across: int = 10,
    n_offsets: int = 4,
) -> Fit:
    """Box-counting (Minkowski) dimension of a polyline or closed walk.

    Parameters
    ----------
    xy : (M, 2) array
        Vertices of the curve in order (e.g. ``sim.fracture_boundary()``).
    sizes : box sizes s (m) to use. Default: ``n_sizes`` log-spaced sizes over the scaling
        window [3 l, E / ``min_boxes_across``], l the median segment length, E the larger
        side of the bounding box. Below a few segment lengths a polyline is straight
        (local slope -> 1); above E/10 the few boxes are dominated by the overall shape.
        A coarse curve whose window would span less than a factor 4 (a fracture boundary of
        a few tens of polygon sides) gets the wider window [l, E/4] instead: read such a
        fit's ``sizes`` and ``r2`` before trusting it.
    closed : the curve is a loop (a fluid boundary walk whose first point is not repeated):
        the segment from the last vertex back to the first is counted too.
    n_offsets : the grid (anchored at the bounding box's corner) is shifted by
        (i + 0.382)/n_offsets and (j + 0.618)/n_offsets of a box in x and y,
        i, j = 0 .. n_offsets-1; N(s) is the mean count over these n_offsets^2 grids
        (deterministic; the mean, unlike the minimum, is an unbiased estimate of the
        count over random grid positions).

    Counting is exact: a box counts when the polyline passes through it. The dimension is
    the least-squares slope of log(N - e) against log(1/s), e = 1 for an open curve and
    0 for a closed one: averaged over grid positions, a segment of length L touches
    exactly 1 + L (|cos a| + |sin a|) / s boxes, and the "+1" (the extra box of the
    second end) would otherwise bend a short fit down at coarse sizes.

    Measured on reference curves (tests): straight segment 1.000, circle 1.000, Koch
    levels 5-7 1.249-1.255 (exact log 4 / log 3 = 1.262), rotated and shifted copies
    within 0.005 of these.
    """
    points = np.asarray(xy, dtype=float)
    if points.ndim != 2 or points.shape[1] != 2 or len(points) < 2:
        raise ValueError(f"xy: expected an (M, 2) array with M >= 2, got shape {points.shape}")
    if not np.all(np.isfinite(points)):
        raise ValueError("xy: contains NaN or infinite coordinates")
    if closed and not np.array_equal(points[0], points[-1]):
        points = np.vstack([points, points[:1]])
    is_loop = bool(np.array_equal(points[0], points[-1]))
    steps = np.hypot(*np.diff(points, axis=0).T)
    points = np.vstack([points[:1], points[1:][steps > 0]])  # repeated vertices add nothing
    seg_lengths = steps[steps > 0]
    extent = float(np.max(points.max(axis=0) - points.min(axis=0)))
    if seg_lengths.size == 0 or extent <= 0:
        raise ValueError("xy: the curve has zero length")
    if sizes is None:
        sizes_arr = _default_sizes(float(np.median(seg_lengths)), extent, n_sizes, min_boxes_across)
    else:
        sizes_arr = np.sort(np.asarray(sizes, dtype=float))
    if sizes_arr.size < 3 or np.any(sizes_arr <= 0) or not np.all(np.isfinite(sizes_arr)):
        raise ValueError(
            f"box counting needs at least 3 positive box sizes, got {sizes_arr.size} "
            f"(curve of {len(points) - 1} segments is too coarse; pass sizes= explicitly)"
        )
    if n_offsets < 1:
        raise ValueError(f"n_offsets: must be >= 1, got {n_offsets}")
    relative = points - points.min(axis=0)
    shifts = [np.array([(i + 0.382) / n_offsets, (j + 0.618) / n_offsets])
              for i in range(n_offsets) for j in range(n_offsets)]
    counts = np.array([np.mean([_boxes_touched(relative, s, shift) for shift in shifts])
                       for s in sizes_arr])
    end_boxes = 0.0 if is_loop else 1.0
    net = counts - end_boxes
    if np.any(net <= 0):
        raise ValueError("sizes: a box size is larger than the whole curve (a single box covers it)")
    slope, stderr, r2, intercept = _linear_fit(np.log(1.0 / sizes_arr), np.log(net))
    return Fit(slope, stderr, r2, sizes_arr, counts, intercept, end_boxes)


# --------------------------------------------------------------------------- power laws
@dataclass(frozen=True)
class PowerLawFit:
    """Fit of y - y0 = prefactor * (t - t0)^exponent by least squares in log-log.

    ``stderr`` is the standard error of the exponent (as ``scipy.stats.linregress`` on the
    logs), ``n_points`` how many points entered the fit; t0 = y0 = 0 for a plain power law.
    """

    exponent: float
    stderr: float
    r2: float
    prefactor: float
    n_points: int = 0
    t0: float = 0.0
    y0: float = 0.0

    def predict(self, t: np.ndarray | Sequence[float]) -> np.ndarray:
        """Fitted y(t) = y0 + prefactor * (t - t0)^exponent (for t > t0)."""
        return self.y0 + self.prefactor * (np.asarray(t, dtype=float) - self.t0) ** self.exponent


def power_law_fit(
    t: Sequence[float],
    y: Sequence[float],
    t0: Optional[float] = None,
    y0: Optional[float] = None,
) -> PowerLawFit:
    """Fit y ~ A t^n, or (y - y0) ~ A (t - t0)^n when ``t0`` is given (Fig. 12 bottom).

    With ``t0`` given and ``y0`` not, y0 is y interpolated at t0 (the paper's V_0 = V(t0)).
    Points with non-positive (t - t0) or (y - y0) are ignored; fewer than 3 remaining raise
    ValueError. The exponent is the least-squares slope of log(y - y0) vs log(t - t0).
    """
    t_arr = np.asarray(t, dtype=float)
    y_arr = np.asarray(y, dtype=float)
    if t_arr.shape != y_arr.shape or t_arr.ndim != 1:
        raise ValueError(f"t and y must be 1-D of equal length, got {t_arr.shape} and {y_arr.shape}")
    t_origin = 0.0 if t0 is None else float(t0)
    if y0 is not None:
        y_origin = float(y0)
    elif t0 is not None:
        order = np.argsort(t_arr)
        y_origin = float(np.interp(t_origin, t_arr[order], y_arr[order]))
    else:
        y_origin = 0.0
    dt = t_arr - t_origin
    dy = y_arr - y_origin
    keep = np.isfinite(dt) & np.isfinite(dy) & (dt > 0) & (dy > 0)
    n_keep = int(keep.sum())
    if n_keep < 3:
        raise ValueError(
            f"power_law_fit: only {n_keep} point(s) with positive t - t0 and y - y0 "
            f"(t0={t_origin:g}, y0={y_origin:g}); need at least 3"
        )
    slope, stderr, r2, intercept = _linear_fit(np.log(dt[keep]), np.log(dy[keep]))
    return PowerLawFit(slope, stderr, r2, float(np.exp(intercept)), n_keep, t_origin, y_origin)


# --------------------------------------------------------------------------- history helpers
def fluid_history(res) -> pd.DataFrame:
    """The rows of ``res.history`` from the fluid phase (drops 'settling' rows if marked)."""
    history = res.history
    if "phase" in history.columns:
        running = history[history["phase"].astype(str) != "settling"]
        if len(running):
            history = running
    if len(history) == 0:
        raise ValueError("history is empty")
    return history.reset_index(drop=True)


def _injection_only(res, what: str) -> None:
    """Eq. (15) is the injection law's: a pumped column (docs/MODEL.md §9a) also injects, but
    its column holds far more than it pumped, so the ratio would mean nothing."""
    model = getattr(getattr(res, "config", None), "fluid_model", None)
    if model is not None and model != "injection":
        raise ValueError(f"{what}: Eq. (15) needs fluid_model = 'injection', this run has {model!r}")


def efficiency_series(res) -> pd.Series:
    """Eq. (15) at every record: (V_injected - V_lost) / V_injected, indexed by t.

    NaN where nothing has been injected yet. Raises ValueError for a run whose fluid model is not
    the injection law.
    """
    _injection_only(res, "efficiency_series")
    history = fluid_history(res)
    injected = history["V_injected"].to_numpy(dtype=float)
    lost = history["V_lost"].to_numpy(dtype=float)
    with np.errstate(divide="ignore", invalid="ignore"):
        eta = np.where(injected > 0, (injected - lost) / injected, np.nan)
    return pd.Series(eta, index=pd.Index(history["t"].to_numpy(dtype=float), name="t"), name="efficiency")


def efficiency(res) -> float:
    """Eq. (15), eta = (V_injected - V_lost) / V_injected, at the last record of the run.

    Raises ValueError for a run whose fluid model is not the injection law, or when no fluid was
    injected.
    """
    _injection_only(res, "efficiency")
    history = fluid_history(res)
    injected = float(history["V_injected"].iloc[-1])
    lost = float(history["V_lost"].iloc[-1])
    if not injected > 0:
        raise ValueError("efficiency: V_injected is 0 at the end of the run (not an injection run)")
    return (injected - lost) / injected


def equilibrium_pressure(res, fraction: float = 0.1) -> float:
    """Median fluid pressure (Pa) over the last ``fraction`` (default 10%) of the run's time."""
    history = fluid_history(res)
    t = history["t"].to_numpy(dtype=float)
    p = history["p"].to_numpy(dtype=float)
    t_cut = t[-1] - fraction * (t[-1] - t[0])
    return float(np.median(p[t >= t_cut]))


@dataclass(frozen=True)
class Stages:
    """The three stages of an injection run (Fig. 11).

    Stage I: [t_start, t_break] linear pressure rise until the first beam breaks.
    Stage II: [t_break, t_stable] cracking and pressure drop.
    Stage III: [t_stable, t_end] the pressure stays within ``tolerance`` (relative) of
    ``p_equilibrium`` (the median over the last 10% of the run) until the end.
    ``t_break`` is None if no beam broke; ``p_peak``/``t_peak`` is the maximum pressure.
    """

    t_start: float
    t_break: Optional[float]
    t_stable: float
    t_end: float
    p_peak: float
    t_peak: float
    p_equilibrium: float
    tolerance: float

    @property
    def boundaries(self) -> list[float]:
        """Times of the stage boundaries that exist (t_break, t_stable)."""
        return [b for b in (self.t_break, self.t_stable) if b is not None]


def _first_break_time(res, history: pd.DataFrame) -> Optional[float]:
    """Time of the first beam break in the fluid phase (events, else the n_broken column)."""
    events = getattr(res, "events", None)
    t0 = float(history["t"].iloc[0])
    if events is not None and len(events) and "time" in events.columns:
        times = events["time"].to_numpy(dtype=float)
        times = times[times > t0] if np.any(times > t0) else times
        return float(times.min())
    if "n_broken" in history.columns:
        broken = history["n_broken"].to_numpy()
        rises = np.nonzero(broken > broken[0])[0]
        if rises.size:
            return float(history["t"].iloc[rises[0]])
    return None


def stages(res, tolerance: float = 0.05, fraction: float = 0.1) -> Stages:
    """Split a run into the three stages of Fig. 11 (see :class:`Stages` for the definitions).

    ``t_stable`` is the earliest recorded time (not before the first break) after which every
    pressure stays within ``tolerance * |p_equilibrium|`` of ``p_equilibrium``.
    """
    history = fluid_history(res)
    t = history["t"].to_numpy(dtype=float)
    p = history["p"].to_numpy(dtype=float)
    p_eq = equilibrium_pressure(res, fraction)
    t_break = _first_break_time(res, history)
    outside = np.abs(p - p_eq) > tolerance * abs(p_eq)
    last_outside = np.nonzero(outside)[0]
    index = 0 if last_outside.size == 0 else min(last_outside[-1] + 1, len(t) - 1)
    t_stable = float(t[index])
    if t_break is not None and t_stable < t_break:
        t_stable = t_break
    peak = int(np.argmax(p))
    return Stages(float(t[0]), t_break, t_stable, float(t[-1]), float(p[peak]), float(t[peak]),
                  p_eq, tolerance)


# --------------------------------------------------------------------------- sweep measures
def breakdown_time(res) -> float:
    """Fluid time (s) of the first beam break during the fluid phase; NaN if none broke.

    Breaks while settling under the tectonic stress (before the fluid clock starts, stamped
    t = 0) do not count: an event belongs to the fluid phase when its step is after the step
    of the first fluid-phase history row (without steps: when its time is > 0).
    """
    events = getattr(res, "events", None)
    if events is None or not len(events) or "time" not in events.columns:
        return float("nan")
    times = events["time"].to_numpy(dtype=float)
    in_fluid_phase = times > 0
    history = getattr(res, "history", None)
    if "step" in events.columns and history is not None and len(history) and "step" in history:
        first_fluid_step = float(fluid_history(res)["step"].iloc[0])
        in_fluid_phase = events["step"].to_numpy(dtype=float) > first_fluid_step
    return float(times[in_fluid_phase].min()) if in_fluid_phase.any() else float("nan")


def anisotropy(res, source: str = "broken") -> float:
    """Extent of the final fracture along x divided by its extent along y (-).

    The extent along an axis is max - min of the fracture's points' coordinate on it; the
    points are, for ``source="broken"`` (default), the end points of the broken beams' shared
    sides in the last snapshot (``snapshot.broken``; without snapshots, the break positions
    in ``res.events``), and for ``source="fluid"`` the vertices of the final fluid boundary
    (``snapshot.boundary``, the loop that holds the hole, hole included). 1 for a fracture
    as wide as it is tall, > 1 for one elongated along x (as under sigma_x > sigma_y,
    Fig. 8). NaN when there are no such points or their extent along y is 0.
    """
    if source not in ("broken", "fluid"):
        raise ValueError(f"source: must be 'broken' or 'fluid', got {source!r}")
    snapshots = list(getattr(res, "snapshots", None) or [])
    points = np.zeros((0, 2))
    if snapshots:
        last = snapshots[-1]
        if source == "broken":
            points = np.asarray(last.broken, dtype=float).reshape(-1, 2)
        else:
            points = np.asarray(last.boundary, dtype=float).reshape(-1, 2)
    elif source == "broken":
        events = getattr(res, "events", None)
        if events is not None and len(events) and {"x", "y"} <= set(events.columns):
            points = events[["x", "y"]].to_numpy(dtype=float)
    if len(points) == 0:
        return float("nan")
    extent_x, extent_y = np.ptp(points, axis=0)
    return float(extent_x / extent_y) if extent_y > 0 else float("nan")
