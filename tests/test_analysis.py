"""Tests of hydrofrac.analysis against independent truth (exact dimensions, scipy)."""
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from scipy import stats

from hydrofrac import analysis


def koch_curve(level: int) -> np.ndarray:
    """Vertices of the Koch curve on [0, 1] (4**level segments)."""
    points = np.array([[0.0, 0.0], [1.0, 0.0]])
    rotate60 = np.array([[0.5, -np.sqrt(3) / 2], [np.sqrt(3) / 2, 0.5]])
    for _ in range(level):
        a, b = points[:-1], points[1:]
        third = (b - a) / 3
        p1, p3 = a + third, a + 2 * third
        p2 = p1 + third @ rotate60.T
        points = np.vstack([np.stack([a, p1, p2, p3], axis=1).reshape(-1, 2), points[-1:]])
    return points


def hilbert_curve(order: int) -> np.ndarray:
    """Vertices of the Hilbert curve of the given order in the unit square (cell centres)."""
    n = 2**order
    out = np.empty((n * n, 2))
    for d in range(n * n):
        x = y = 0
        t, s = d, 1
        while s < n:
            rx = 1 & (t // 2)
            ry = 1 & (t ^ rx)
            if ry == 0:
                if rx == 1:
                    x, y = s - 1 - x, s - 1 - y
                x, y = y, x
            x, y, t, s = x + s * rx, y + s * ry, t // 4, s * 2
        out[d] = x, y
    return (out + 0.5) / n


LOG4_LOG3 = np.log(4) / np.log(3)


def straight_line():
    return np.c_[np.linspace(0, 10, 300), np.linspace(0, 3, 300)]


def circle(n=2000):
    theta = np.linspace(0, 2 * np.pi, n, endpoint=False)
    return np.c_[5 * np.cos(theta), 5 * np.sin(theta)]


def rotated_and_shifted(xy, seed):
    rng = np.random.default_rng(seed)
    angle = rng.uniform(0, 2 * np.pi)
    rotation = np.array([[np.cos(angle), -np.sin(angle)], [np.sin(angle), np.cos(angle)]])
    return xy @ rotation.T + rng.uniform(-50, 50, size=2)


def test_straight_segment_has_dimension_one():
    fit = analysis.box_counting_dimension(straight_line())
    assert fit.dimension == pytest.approx(1.0, abs=0.02)
    assert fit.r2 > 0.999
    assert len(fit.sizes) == len(fit.counts) >= 5


def test_circle_has_dimension_one():
    fit = analysis.box_counting_dimension(circle(), closed=True)
    assert fit.dimension == pytest.approx(1.0, abs=0.02)
    assert fit.r2 > 0.999


@pytest.mark.parametrize("level", [5, 6])
def test_koch_curve_dimension(level):
    fit = analysis.box_counting_dimension(koch_curve(level))
    assert fit.dimension == pytest.approx(LOG4_LOG3, abs=0.02)
    assert 0.99 < fit.r2 <= 1.0
    assert fit.stderr < 0.02


@pytest.mark.parametrize("name, exact", [("line", 1.0), ("circle", 1.0), ("koch", LOG4_LOG3)])
@pytest.mark.parametrize("seed", [1, 2, 3])
def test_box_counting_is_rotation_invariant(name, exact, seed):
    xy, closed = {"line": (straight_line(), False), "circle": (circle(), True),
                  "koch": (koch_curve(5), False)}[name]
    upright = analysis.box_counting_dimension(xy, closed=closed)
    turned = analysis.box_counting_dimension(rotated_and_shifted(xy, seed), closed=closed)
    assert turned.dimension == pytest.approx(upright.dimension, abs=0.02)
    assert turned.dimension == pytest.approx(exact, abs=0.02)


def test_box_counts_of_a_segment_match_the_crossing_formula():
    """Averaged over grid positions a segment touches 1 + (|dx| + |dy|) / s boxes; a regular
    n x n set of offsets gets within 1/n per axis of that mean."""
    dx, dy = 7.3, 2.9
    xy = np.c_[np.linspace(0, dx, 2), np.linspace(0, dy, 2)]
    sizes = np.array([0.37, 0.8, 1.7])
    fit = analysis.box_counting_dimension(xy, sizes=sizes, n_offsets=8)
    np.testing.assert_allclose(fit.counts, 1 + (dx + dy) / sizes, atol=2 / 8)
    assert fit.end_boxes == 1.0
    np.testing.assert_allclose(fit.predict(sizes), fit.counts, rtol=0.02)


def test_closed_flag_counts_the_closing_segment():
    square = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])
    sizes = [0.1, 0.2, 0.25]
    open_fit = analysis.box_counting_dimension(square, sizes=sizes)
    loop_fit = analysis.box_counting_dimension(square, sizes=sizes, closed=True)
    assert loop_fit.end_boxes == 0.0
    # a closed axis-aligned square of side 1 touches 4/s boxes on average (corners shared)
    np.testing.assert_allclose(loop_fit.counts, 4 / np.array(sizes), atol=0.5)
    assert np.all(loop_fit.counts > open_fit.counts)


def test_coarse_polygon_walk_uses_the_wide_window():
    """A fracture-like walk of ~40 sides of ~3 m: the preferred window is empty, so the fit
    runs from one side length to a quarter of the extent and is still about 1 for a
    polygonal loop that is smooth at its own scale."""
    loop = circle(40) * 4.0
    fit = analysis.box_counting_dimension(loop, closed=True)
    side = np.hypot(*(loop[1] - loop[0]))
    assert fit.sizes.min() == pytest.approx(side, rel=1e-6)
    assert fit.sizes.max() == pytest.approx(40.0 / 4, rel=1e-3)
    assert fit.dimension == pytest.approx(1.0, abs=0.05)


def test_box_counting_is_scale_and_translation_invariant():
    xy = koch_curve(5)
    a = analysis.box_counting_dimension(xy)
    b = analysis.box_counting_dimension(37.0 * xy + [100.0, -5.0])
    assert b.dimension == pytest.approx(a.dimension, abs=1e-9)


def test_box_counting_explicit_sizes_and_errors():
    xy = koch_curve(4)
    fit = analysis.box_counting_dimension(xy, sizes=[0.02, 0.05, 0.1, 0.2])
    np.testing.assert_allclose(fit.sizes, [0.02, 0.05, 0.1, 0.2])
    np.testing.assert_allclose(fit.predict(fit.sizes),
                               fit.end_boxes + np.exp(fit.intercept) * fit.sizes ** -fit.dimension)
    with pytest.raises(ValueError, match="xy"):
        analysis.box_counting_dimension(np.zeros((5, 3)))
    with pytest.raises(ValueError, match="at least 3"):
        analysis.box_counting_dimension(np.array([[0.0, 0.0], [1.0, 0.0], [2.0, 0.0]]))


def test_power_law_fit_recovers_exponent_and_matches_linregress():
    rng = np.random.default_rng(0)
    t = np.linspace(10, 1000, 200)
    y = 3.2 * t**0.587 * np.exp(rng.normal(0, 0.01, t.size))
    fit = analysis.power_law_fit(t, y)
    assert fit.exponent == pytest.approx(0.587, abs=0.01)
    assert fit.r2 > 0.99
    assert fit.prefactor == pytest.approx(3.2, rel=0.05)
    ref = stats.linregress(np.log(t), np.log(y))
    assert fit.exponent == pytest.approx(ref.slope, rel=1e-12)
    assert fit.stderr == pytest.approx(ref.stderr, rel=1e-9)
    assert fit.r2 == pytest.approx(ref.rvalue**2, rel=1e-9)


def test_power_law_fit_with_origin_like_fig12():
    t = np.linspace(0, 2600, 521)
    t0, v0 = 1600.0, 40.0
    y = np.where(t > t0, v0 + 0.7 * np.clip(t - t0, 0, None) ** 0.6, v0 - 0.01 * (t0 - t))
    fit = analysis.power_law_fit(t, y, t0=t0)
    assert fit.y0 == pytest.approx(v0)
    assert fit.exponent == pytest.approx(0.6, abs=1e-9)
    assert fit.prefactor == pytest.approx(0.7, rel=1e-9)
    np.testing.assert_allclose(fit.predict([t0 + 100]), v0 + 0.7 * 100**0.6)


def test_power_law_fit_needs_three_positive_points():
    with pytest.raises(ValueError, match="need at least 3"):
        analysis.power_law_fit([1, 2, 3, 4], [1, -1, 0, 2])


def synthetic_injection_result(q=0.0069, t_end=2600.0):
    """History of a fake injection run: linear rise to 860 s, drop to 1400 s, then flat."""
    t = np.arange(0.0, t_end + 1, 10.0)
    p = np.where(t < 860, 60e6 * t / 860, 0.0)
    drop = (t >= 860) & (t < 1400)
    p[drop] = 60e6 - (60e6 - 44.5e6) * (t[drop] - 860) / 540
    p[t >= 1400] = 44.5e6 + 0.3e6 * np.sin(t[t >= 1400] / 30)
    v_lost = np.where(t > 860, 0.81 * q * (t - 860) * (t / t_end), 0.0)
    history = pd.DataFrame({"t": t, "p": p, "V_injected": q * t, "V_lost": v_lost,
                            "n_broken": (t > 860).astype(int) * (t / 100).astype(int),
                            "phase": "running"})
    settling = pd.DataFrame({"t": [0.0, 0.0], "p": [0.0, 0.0], "V_injected": [0.0, 0.0],
                             "V_lost": [0.0, 0.0], "n_broken": [0, 0], "phase": "settling"})
    events = pd.DataFrame({"time": [0.0, 861.0, 900.0], "mode": ["tension"] * 3})
    return SimpleNamespace(history=pd.concat([settling, history], ignore_index=True), events=events)


def test_efficiency_equation_15():
    res = synthetic_injection_result()
    q, t_end = 0.0069, 2600.0
    injected, lost = q * t_end, 0.81 * q * (t_end - 860)
    assert analysis.efficiency(res) == pytest.approx((injected - lost) / injected, rel=1e-12)
    series = analysis.efficiency_series(res)
    assert np.isnan(series.iloc[0]) and series.iloc[-1] == pytest.approx(analysis.efficiency(res))
    assert series.loc[500.0] == pytest.approx(1.0)


def test_efficiency_rejects_runs_without_injection():
    res = SimpleNamespace(history=pd.DataFrame({"t": [0.0, 1.0], "p": [1.0, 1.0],
                                                "V_injected": [0.0, 0.0], "V_lost": [0.0, 0.0]}))
    with pytest.raises(ValueError, match="not an injection run"):
        analysis.efficiency(res)


def test_efficiency_is_refused_for_a_pumped_column():
    """A pumped column (docs/MODEL.md §9a) injects too, but Eq. (15) is the injection law's."""
    history = pd.DataFrame({"t": [0.0, 1.0], "p": [1.0, 1.0], "V_injected": [0.0, 0.5], "V_lost": [0.0, 0.1]})
    res = SimpleNamespace(history=history, config=SimpleNamespace(fluid_model="column"))
    for f in (analysis.efficiency, analysis.efficiency_series):
        with pytest.raises(ValueError, match="needs fluid_model = 'injection', this run has 'column'"):
            f(res)
    res.config.fluid_model = "injection"
    assert analysis.efficiency(res) == pytest.approx(0.8)


def test_stages_and_equilibrium_pressure():
    res = synthetic_injection_result()
    p_eq = analysis.equilibrium_pressure(res)
    assert p_eq == pytest.approx(44.5e6, rel=0.01)
    st = analysis.stages(res)
    assert st.t_break == pytest.approx(861.0)  # the settling-time break at t = 0 is ignored
    # the drop enters the 5% band at p = 1.05 p_eq, i.e. t = 860 + 540 (60 - 46.7)/15.5
    expected = 860 + 540 * (60e6 - 1.05 * p_eq) / (60e6 - 44.5e6)
    assert st.t_stable == pytest.approx(expected, abs=10.0)
    assert st.t_peak == pytest.approx(860.0) and st.p_peak == pytest.approx(60e6)
    assert st.t_end == 2600.0 and st.boundaries == [st.t_break, st.t_stable]
