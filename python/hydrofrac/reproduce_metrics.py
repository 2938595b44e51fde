"""The metrics of ``hydrofrac reproduce``: each turns the runs of a table row into its cell.

A metric takes the list of Results of the row's scenarios (in the order of
``reproduction_notes.toml``), or for the Fig. 6 ensemble a dict {(N, seed): Result or a
failed-run marker}, and returns one line of text; expected conditions (no beam broke, a
boundary too coarse to fit) are part of the text, not errors.
"""
from __future__ import annotations

from typing import Any, Callable

__all__ = ["METRICS", "common_box_sizes", "ensemble_dimensions", "finest_window_sizes", "fracture_dimension"]


def _one_line(text: Any) -> str:
    return " ".join(str(text).split())


def _mpa(p: float) -> str:
    """A pressure for the table: 0.1 MPa resolution, small ones in kPa."""
    return f"{p / 1e6:.1f} MPa" if abs(p) >= 0.1e6 else f"{p / 1e3:.3g} kPa"


def _extent_ratio(res: Any) -> float:
    """x extent over y extent of the fluid-filled fracture at the end (analysis.anisotropy;
    dry beams broken far from the fluid are not part of the hydraulic fracture)."""
    from .analysis import anisotropy

    return anisotropy(res, source="fluid")


def _n_broken(res: Any) -> int:
    return int(res.info.get("n_broken", len(res.events)))


def _t_last(res: Any) -> float:
    return float(res.history["t"].iloc[-1])


def _no_break(res: Any) -> str:
    p = res.history["p"].to_numpy(dtype=float)
    return f"no beam broke by t = {_t_last(res):.4g} s (p {_mpa(p.min())} .. {_mpa(p.max())})"


def metric_shape(results: list) -> str:
    res = results[0]
    if _n_broken(res) == 0:
        return _no_break(res)
    return (f"x/y extent of the fluid-filled fracture {_extent_ratio(res):.2f}; {_n_broken(res)} broken "
            f"beams; stopped at {_t_last(res):.4g} s ({res.stop_reason or 'end of run'})")


def fracture_dimension(res: Any, sizes: Any = None) -> Any:
    """The box-counting Fit of the final fluid boundary, or the reason there is none (str).
    ``sizes``: the box sizes (m), default the analysis' own window."""
    import numpy as np

    from .analysis import box_counting_dimension

    if _n_broken(res) == 0:
        return "no fracture (no beam broke)"
    boundary = np.asarray(res.snapshots[-1].boundary).reshape(-1, 2)
    try:
        return box_counting_dimension(boundary, sizes=sizes, closed=True)
    except ValueError as err:
        return f"no fit: {_one_line(err)}"


def finest_window_sizes(fits: dict, n_sizes: int = 12) -> Any:
    """Fig. 6 over one set of box sizes for every array: the finest array's scaling window,
    from the median over its seeds of its own window's smallest size to the median of its
    largest, for {N: [Fit over each run's own window]}; None without any fit. Every N is then
    counted over the same lengths in metres: each array's own window starts at its own side
    and gives a flat d, while over the common one the coarse arrays' straight sides fill its
    lower part and d rises with N (docs/CALIBRATION.md, "Fig. 6: the box sizes")."""
    import numpy as np

    fitted = {n: f for n, f in fits.items() if f}
    if not fitted:
        return None
    finest = fitted[max(fitted)]
    low = float(np.median([f.sizes.min() for f in finest]))
    high = float(np.median([f.sizes.max() for f in finest]))
    return np.geomspace(low, high, n_sizes)


def _own_fits(runs: dict) -> tuple[dict, int]:
    """({N: [(Result, Fit over its own window)]} of the fractured runs, every N that ran a key;
    the number of failed runs)."""
    fits: dict[int, list] = {}
    failed = 0
    for (n, _seed), res in sorted(runs.items()):
        if not hasattr(res, "history"):  # a failed run
            failed += 1
            continue
        fit = fracture_dimension(res)
        pairs = fits.setdefault(n, [])
        if not isinstance(fit, str):  # no fracture: no d over any window
            pairs.append((res, fit))
    return fits, failed


def common_box_sizes(runs: dict, n_sizes: int = 12) -> Any:
    """:func:`finest_window_sizes` of the runs of a Fig. 6 ensemble ({(N, seed): Result})."""
    fits, _ = _own_fits(runs)
    return finest_window_sizes({n: [f for _, f in pairs] for n, pairs in fits.items()}, n_sizes)


def metric_fractal_dimension(results: list) -> str:
    fit = fracture_dimension(results[0])
    if isinstance(fit, str):
        return fit
    return (f"d = {fit.dimension:.3f} ± {fit.stderr:.3f}, r² = {fit.r2:.4f}, "
            f"s = {fit.sizes.min():.3g}-{fit.sizes.max():.3g} m")


def _dimension_series(by_size: dict) -> tuple[str, list[float]]:
    """"N = 10: mean ± std (k runs); ..." and the means, for {N: [d, ...]}, with the range and
    whether d rises with N (every step up, and the whole rise above the seed-to-seed spread)."""
    import numpy as np

    parts, means, spreads = [], [], []
    for n, dims in by_size.items():
        if dims:
            means.append(float(np.mean(dims)))
            spreads.append(float(np.std(dims)))
            spread = f" ± {spreads[-1]:.3f}" if len(dims) > 1 else ""
            parts.append(f"N = {n}: {means[-1]:.3f}{spread} ({len(dims)} runs)")
        else:
            parts.append(f"N = {n}: no fracture")
    if not means:
        return "", means
    trend = ""
    if len(means) > 1:
        rising = all(np.diff(means) > 0) and means[-1] - means[0] > max(spreads)
        trend = "; rising with N" if rising else "; no clear trend with N"
    return "; ".join(parts) + f" (range {min(means):.3f}-{max(means):.3f}{trend})", means


def ensemble_dimensions(runs: dict) -> tuple[dict, dict, Any, int]:
    """d of every fractured run of a Fig. 6 ensemble ({(N, seed): Result or failed marker}):
    ({N: [d over each run's own window]}, {N: [d over :func:`common_box_sizes`]}, those box
    sizes, the number of failed runs). Every N that ran is a key, with an empty list when
    none of its runs fractured."""
    fits, failed = _own_fits(runs)
    sizes = finest_window_sizes({n: [f for _, f in pairs] for n, pairs in fits.items()})
    own = {n: [f.dimension for _, f in pairs] for n, pairs in fits.items()}
    common: dict[int, list[float]] = {}
    for n, pairs in fits.items():
        over_common = [fracture_dimension(res, sizes=sizes) for res, _ in pairs]
        common[n] = [f.dimension for f in over_common if not isinstance(f, str)]
    return own, common, sizes, failed


def metric_fractal_ensemble(runs: dict) -> str:
    own, common, sizes, failed = ensemble_dimensions(runs)
    tail = f"; {failed} run(s) failed" if failed else ""
    text, means = _dimension_series(own)
    if not means:
        return f"no fracture in any of {len(runs) - failed} runs" + tail
    common_text, _ = _dimension_series(common)
    return (text + f"; over the finest array's box sizes for every N (s = {sizes[0]:.3g}-{sizes[-1]:.3g} m): "
            + common_text + tail)


def metric_equilibrium(results: list) -> str:
    from .analysis import equilibrium_pressure, stages

    res = results[0]
    st = stages(res)
    return (f"{_mpa(equilibrium_pressure(res))}, within 5 % of it from t = {st.t_stable:.4g} s; "
            f"stopped at {_t_last(res):.4g} s ({res.stop_reason or 'end of run'}); "
            f"{_n_broken(res)} broken beams")


def metric_orientation(results: list) -> str:
    parts = []
    for res in results:
        cfg = res.config
        ratio = f"{cfg.sigma_x / cfg.sigma_y:g}" if cfg.sigma_y > 0 else "-"
        if _n_broken(res) == 0:
            parts.append(f"σx/σy = {ratio}: no beam broke")
        else:
            parts.append(f"σx/σy = {ratio}: x/y {_extent_ratio(res):.2f} ({_n_broken(res)} broken)")
    return "; ".join(parts)


def metric_equilibrium_area(results: list) -> str:
    from .analysis import equilibrium_pressure

    res = results[0]
    last = res.history.iloc[-1]
    area = float(last["area"])
    return (f"{_mpa(equilibrium_pressure(res))}, A = {area:.3g} m², h A = "
            f"{res.config.thickness * area:.3g} m³ (V = h (A - A0) = {float(last['V']):.3g} m³); "
            f"{_n_broken(res)} broken beams")


def metric_pore_pressure(results: list) -> str:
    import numpy as np

    res = results[0]
    fields = [s.pore_pressure for s in res.snapshots if s.pore_pressure is not None]
    if not fields:
        return "no pore-pressure field (leak-off off)"
    pore = np.asarray(fields[-1], dtype=float)
    return (f"{_mpa(np.nanmin(pore))} .. {_mpa(np.nanmax(pore))} at t = {res.snapshots[-1].t:.4g} s "
            f"(fluid p {_mpa(float(res.history['p'].iloc[-1]))})")


def metric_stages(results: list) -> str:
    from .analysis import stages

    res = results[0]
    st = stages(res)
    if st.t_break is None:
        return _no_break(res)
    return (f"breakdown {st.t_break:.4g} s (peak {_mpa(st.p_peak)} at {st.t_peak:.4g} s), "
            f"pressure stable from {st.t_stable:.4g} s, stage 3 to {st.t_end:.4g} s")


def metric_volume_power_law(results: list) -> str:
    from .analysis import power_law_fit, stages

    res = results[0]
    st = stages(res)
    if st.t_break is None:
        return "no stage 3: " + _no_break(res)
    history = res.history
    late = history[history["t"] >= st.t_stable]
    v_start, v_end = float(late["V"].iloc[0]), float(late["V"].iloc[-1])
    if not v_end > v_start:
        # Nothing grows to fit: say what V does instead of the fit's complaint.
        return (f"no growth to fit: V {'falls' if v_end < v_start else 'stays'} in stage 3, "
                f"{v_start:.3g} m³ at t0 = {st.t_stable:.4g} s -> {v_end:.3g} m³ at "
                f"{float(late['t'].iloc[-1]):.4g} s")
    try:
        fit = power_law_fit(late["t"], late["V"], t0=st.t_stable)
    except ValueError as err:
        return f"no fit from t0 = {st.t_stable:.4g} s: {_one_line(err)}"
    return (f"n = {fit.exponent:.3f} ± {fit.stderr:.3f}, r² = {fit.r2:.4f} "
            f"(t0 = {st.t_stable:.4g} s, {fit.n_points} points)")


def metric_efficiency(results: list) -> str:
    from .analysis import efficiency

    res = results[0]
    try:
        eta = efficiency(res)
    except ValueError as err:
        return f"no efficiency: {_one_line(err)}"
    lost_rate = float(res.history["q_lost"].iloc[-1]) / res.config.injection_rate
    # Two significant digits for a small rate (negative: the reservoir flows into the fracture).
    rate = f"{lost_rate:.2f}" if abs(lost_rate) >= 0.1 else f"{lost_rate:.2g}"
    return f"{100 * eta:.1f} % at t = {_t_last(res):.4g} s (lost rate {rate} q)"


METRICS: dict[str, Callable[[Any], str]] = {
    "shape": metric_shape, "fractal_dimension": metric_fractal_dimension,
    "fractal_ensemble": metric_fractal_ensemble, "equilibrium": metric_equilibrium,
    "orientation": metric_orientation, "equilibrium_area": metric_equilibrium_area,
    "pore_pressure": metric_pore_pressure, "stages": metric_stages,
    "volume_power_law": metric_volume_power_law, "efficiency": metric_efficiency,
}
