"""Tests of hydrofrac.plotting on a synthetic Result-like object (no compiled core needed)."""
from pathlib import Path
from types import SimpleNamespace

import numpy as np
import pandas as pd
import pytest
from matplotlib.figure import Figure

from hydrofrac import analysis, plotting

PNG_MAGIC = b"\x89PNG\r\n\x1a\n"
GIF_MAGIC = (b"GIF87a", b"GIF89a")
CELL, N = 10.0, 8  # an 8 x 8 grid of 10 m squares


def square(ix, iy, jiggle=0.0):
    x, y = ix * CELL + jiggle, iy * CELL
    return np.array([[x, y], [x + CELL, y], [x + CELL, y + CELL], [x, y + CELL]])


def make_snapshot(t, half_width, pore=True):
    """Squares around a central fluid rectangle growing along x; wet sides on its border."""
    c = N * CELL / 2
    x0, x1, y0, y1 = c - half_width, c + half_width, c - CELL / 2, c + CELL / 2
    corners = np.array([[x0, y0], [x1, y0], [x1, y1], [x0, y1], [x0, y0]])
    # a rough closed walk: the rectangle sampled every ~1 m with a small zigzag (no repeat)
    walk = np.vstack([np.linspace(a, b, int(np.hypot(*(b - a))) + 1)[:-1]
                      for a, b in zip(corners[:-1], corners[1:])])
    boundary = walk + 0.3 * np.sin(np.arange(len(walk)) * 2.1)[:, None]
    wet = np.array([[x0, y0, x1, y0], [x1, y0, x1, y1], [x1, y1, x0, y1], [x0, y1, x0, y0]])
    broken = np.array([[x1, y0, x1 + CELL, y0], [x0 - CELL, y1, x0, y1]])
    polygons = [square(i, j, 0.2 * np.sin(t + i)) for i in range(N) for j in range(N)]
    pore_pressure = extent = None
    if pore:
        gx, gy = np.meshgrid(np.linspace(0, N * CELL, 24), np.linspace(0, N * CELL, 20))
        pore_pressure = 6.9e6 + 30e6 * np.exp(-((gx - c) ** 2 / (2 * half_width**2) + (gy - c) ** 2 / 50))
        extent = (0.0, 0.0, N * CELL, N * CELL)
    return SimpleNamespace(t=t, polygons=polygons, boundary=boundary, wet_sides=wet, broken=broken,
                           pore_pressure=pore_pressure, pore_extent=extent)


def make_history(t_end=2600.0, q=0.0069):
    t = np.arange(0.0, t_end + 1, 5.0)
    p = np.where(t < 860, 60e6 * t / 860, 44.5e6 + 15.5e6 * np.exp(-np.clip(t - 860, 0, None) / 150))
    p = p + 0.2e6 * np.sin(t / 17.0)
    area = 50 + np.where(t > 860, 60 * (1 - np.exp(-(t - 860) / 500)), 0.0) + 0.02 * t
    volume = 0.3 * (area - area[0])
    v_lost = np.where(t > 860, 0.8 * q * np.clip(t - 860, 0, None) ** 1.05 / t_end**0.05, 0.0)
    q_lost = np.gradient(v_lost, t)
    n_broken = np.where(t > 860, (t - 860) // 20, 0).astype(int)
    return pd.DataFrame({"t": t, "step": (t / 1e-4).astype(int), "p": p, "area": area,
                         "perimeter": 30 + 2.0 * n_broken, "V": volume, "V_lost": v_lost,
                         "q_lost": q_lost, "V_injected": q * t, "n_broken": n_broken,
                         "kinetic_energy": 1e3 * np.exp(-t / 300), "elastic_energy": 1e6 + t,
                         "phase": "running"})


def make_result(fluid_model="injection", pore=True, snapshots=True):
    events = pd.DataFrame({"time": [861.0, 880.0, 1000.0], "step": [1, 2, 3], "beam": [4, 5, 6],
                           "i": [1, 2, 3], "j": [2, 3, 4], "mode": ["tension", "shear", "bending"],
                           "x": [40.0, 50.0, 30.0], "y": [40.0, 40.0, 40.0], "energy": [1.0, 2.0, 3.0]})
    snaps = [make_snapshot(t, w, pore) for t, w in [(0.0, 5.0), (1300.0, 15.0), (2600.0, 25.0)]]
    config = SimpleNamespace(name="synthetic", fluid_model=fluid_model, injection_rate=0.0069,
                             sigma_x=69e6, sigma_y=34.5e6)
    return SimpleNamespace(config=config, history=make_history(), events=events,
                           snapshots=snaps if snapshots else [], stop_reason="t_end")


def assert_png(path: Path):
    assert path.exists() and path.stat().st_size > 1000
    assert path.read_bytes()[:8] == PNG_MAGIC


@pytest.fixture(scope="module")
def result():
    return make_result()


@pytest.mark.parametrize("name", ["fracture_map", "fracture_alone", "histories", "pore_pressure_map",
                                  "injection_pressure", "leakoff_panels", "growth"])
def test_figure_functions_return_figures(result, name, tmp_path):
    fig = getattr(plotting, name)(result)
    assert isinstance(fig, Figure)
    axes = [ax for ax in fig.axes if ax.get_label() != "<colorbar>"]
    assert axes[-1].get_xlabel() and all(ax.get_ylabel() and "(" in ax.get_ylabel() for ax in axes)
    fig.savefig(tmp_path / f"{name}.png", dpi=plotting.DPI)
    assert_png(tmp_path / f"{name}.png")


def test_fracture_map_has_equal_aspect_and_snapshot_choice(result):
    fig = plotting.fracture_map(result, snapshot=0)
    ax = fig.axes[0]
    assert ax.get_aspect() == 1.0
    assert "t = 0 s" in ax.get_title()


def test_box_counting_plot(tmp_path):
    theta = np.linspace(0, 2 * np.pi, 500, endpoint=False)
    fit = analysis.box_counting_dimension(np.c_[np.cos(theta), np.sin(theta)], closed=True)
    fig = plotting.box_counting_plot(fit)
    assert f"{fit.dimension:.3f}" in fig.axes[0].get_legend().get_texts()[1].get_text()
    fig.savefig(tmp_path / "bc.png")
    assert_png(tmp_path / "bc.png")


def test_growth_window_spans_the_breaking():
    """The window ends a third of the breaking span after the last break, and at least 10 %
    past it; without breaks it is the whole history."""
    res = make_result(fluid_model="column")  # breaks at 861-1000 s of a 2600 s history
    assert plotting.growth_window(res) == pytest.approx((0.0, 1100.0))  # 10 % > 139 s / 3
    line = plotting.growth(res).axes[0].get_lines()[0]
    assert line.get_xdata().max() <= 1100.0
    res.events = res.events.assign(time=[100.0, 400.0, 1000.0])
    assert plotting.growth_window(res) == pytest.approx((0.0, 1300.0))  # 900 s / 3 > 10 %
    res.events = res.events.iloc[:0]
    assert plotting.growth_window(res) == (0.0, 2600.0)


def test_injection_pressure_marks_the_stages(result):
    ax = plotting.injection_pressure(result).axes[0]
    st = analysis.stages(result)
    vertical = [line.get_xdata()[0] for line in ax.get_lines() if line.get_linestyle() == "--"]
    assert vertical == pytest.approx(st.boundaries)
    assert st.t_break == pytest.approx(861.0)


def test_leakoff_fit_legend_uses_t0_1600(result):
    ax = plotting.leakoff_panels(result).axes[2]
    assert "1600" in ax.get_xlabel()
    assert any(text.get_text().startswith("fit n =") for text in ax.get_legend().get_texts())


def test_leakoff_panel_says_when_the_late_volume_does_not_grow(result):
    """A stiff rock's fracture volume can shrink after t0 (the pressure falls and nothing breaks):
    the log-log panel then says so instead of drawing an empty frame."""
    history = result.history.copy()
    late = history["t"] >= 1600
    history.loc[late, "V"] = history.loc[late, "V"].iloc[0] * np.exp(-(history.loc[late, "t"] - 1600) / 900)
    shrinking = SimpleNamespace(**{**vars(result), "history": history})
    ax = plotting.leakoff_panels(shrinking).axes[2]
    notes = [text.get_text() for text in ax.texts]
    assert any("does not grow" in note and "1600" in note for note in notes)
    assert ax.get_legend() is None


def test_fracture_gif(result, tmp_path):
    path = plotting.fracture_gif(result, tmp_path / "run.gif")
    assert path.read_bytes()[:6] in GIF_MAGIC
    assert not list(tmp_path.glob("*.tmp.*"))


def test_fracture_gif_spreads_at_most_max_frames_over_the_snapshots(tmp_path, monkeypatch):
    from PIL import Image

    times = np.linspace(0.0, 2600.0, 25)
    many = make_result()
    many.snapshots = [make_snapshot(t, 5.0 + t / 130.0, False) for t in times]
    drawn = []
    draw = plotting._draw_fracture_map

    def spy(ax, res, index, limits):
        drawn.append(index)
        return draw(ax, res, index, limits)

    monkeypatch.setattr(plotting, "_draw_fracture_map", spy)
    path = plotting.fracture_gif(many, tmp_path / "many.gif", max_frames=7)
    with Image.open(path) as gif:
        assert gif.n_frames <= 7
    frames = sorted(set(drawn))
    assert frames[0] == 0 and frames[-1] == 24 and len(frames) == 7
    assert max(np.diff(frames)) - min(np.diff(frames)) <= 1  # evenly spread
    with pytest.raises(ValueError, match="max_frames"):
        plotting.fracture_gif(many, tmp_path / "bad.gif", max_frames=1)


def test_plot_run_writes_everything(result, tmp_path):
    paths = plotting.plot_run(result, tmp_path)
    names = {p.name for p in paths}
    assert names == {"histories.png", "injection_pressure.png", "leakoff.png", "fracture_map.png",
                     "fracture_alone.png", "box_counting.png", "pore_pressure.png", "fracture.gif"}
    for path in paths:
        if path.suffix == ".png":
            assert_png(path)


def test_plot_run_skips_what_lacks_data(tmp_path):
    res = make_result(fluid_model="column", pore=False)
    names = {p.name for p in plotting.plot_run(res, tmp_path / "a")}
    assert "pore_pressure.png" not in names and "injection_pressure.png" not in names
    assert "growth.png" in names
    assert "leakoff.png" not in names and "fracture_map.png" in names
    names = {p.name for p in plotting.plot_run(make_result(snapshots=False), tmp_path / "b")}
    assert names == {"histories.png", "injection_pressure.png", "leakoff.png"}
    with pytest.raises(ValueError, match="no pore-pressure"):
        plotting.pore_pressure_map(res)


def test_plot_run_from_a_directory(monkeypatch, tmp_path):
    loaded = make_result()
    monkeypatch.setattr(plotting, "_load_result", lambda path: loaded)
    paths = plotting.plot_run(str(tmp_path))
    assert all(p.parent == tmp_path for p in paths) and len(paths) == 8
    with pytest.raises(ValueError, match="out_dir"):
        plotting.plot_run(loaded)
