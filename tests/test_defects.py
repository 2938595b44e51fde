"""Regression tests of defects, one or more per defect: what a user did, and what must happen instead."""
from __future__ import annotations

import os
import signal
import stat
import subprocess
import sys
import time

import numpy as np
import pytest

import hydrofrac as hf
from conftest import cli_env

shapely = pytest.importorskip("shapely")
from shapely.geometry import Polygon, box  # noqa: E402
from shapely.ops import unary_union  # noqa: E402


def _stressed(**kw):
    base = dict(nx=5, ny=5, sigma_x=20e6, sigma_y=10e6, stress_ramp_time=0.01, settle_max_time=0.01,
                fluid_model="column", p0=30e6, snapshot_every=None, checkpoint_every=None,
                record_every=0.001)
    base.update(kw)
    return hf.Config().replace(**base)


# ---------------------------------------------------------------- checkpoint while settling
def test_checkpoint_taken_while_settling_restores_and_continues_bitwise(real_core, tmp_path):
    sim = hf.Simulation(_stressed())
    sim.step(20)
    assert sim.phase == "settling"
    sim.checkpoint(tmp_path / "ck.h5")
    back = hf.Simulation.restore(tmp_path / "ck.h5")
    while sim.phase == "settling":
        sim.step(50)
    sim.step(25)
    back.step(sim.step_count - back.step_count)
    assert back.phase == "running"
    np.testing.assert_array_equal(back.positions, sim.positions)
    assert back.fracture_area == sim.fracture_area


# ---------------------------------------------------------------- the fluid area
def _clusters(n, beams, keep_together):
    """Union-find of the polygons over the beams in ``keep_together``."""
    parent = list(range(n))

    def find(a):
        while parent[a] != a:
            parent[a] = parent[parent[a]]
            a = parent[a]
        return a

    for i, j, k in zip(beams["i"], beams["j"], keep_together):
        if k:
            parent[find(int(i))] = find(int(j))
    return [find(a) for a in range(n)]


def _wet_beams(sim, beams):
    wet = {tuple(np.round(np.r_[s[:2] + s[2:]] / 2, 9)) for s in np.asarray(sim.wet_sides()).reshape(-1, 4)}
    sides = np.asarray(beams["side"]).reshape(-1, 4)
    mids = np.round((sides[:, :2] + sides[:, 2:]) / 2, 9)
    return np.array([tuple(m) in wet for m in mids])


@pytest.mark.parametrize("outline", ["side_starts", "whole_sides"])
@pytest.mark.parametrize("seed", range(18))
def test_fluid_area_matches_the_void_of_the_rock_for_random_broken_sets(real_core, seed, outline):
    """Random cuts (fragments and islands included), then every rock cluster (polygons joined
    by intact or dry beams) moved rigidly at random — gaps and overlaps across the cracks. The
    walk's area must equal shapely's: domain minus the union of the present polygons, with
    either outline (within a cluster the corners meet, so both are exact)."""
    rng = np.random.default_rng(seed)
    cfg = hf.Config().replace(nx=9, ny=9, fluid_model="constant", p0=1e6, snapshot_every=None,
                              checkpoint_every=None, seed=seed + 1, fluid_outline=outline)
    sim = hf.Simulation(cfg)
    x1, y1 = cfg.domain[2], cfg.domain[3]
    c = np.array([x1, y1]) / 2
    for _ in range(rng.integers(3, 12)):
        a = c + rng.normal(0, 0.25 * x1, 2)
        sim.cut(*a, *(a + rng.normal(0, 0.2 * x1, 2)))
    # A ring around a random polygon: an island floating in the fluid.
    ring = c + rng.normal(0, 3, 2)
    pts = [ring + 6 * np.array([np.cos(t), np.sin(t)]) for t in np.linspace(0, 2 * np.pi, 9)]
    for p, q in zip(pts[:-1], pts[1:]):
        sim.cut(*p, *q)
    sim.cut(*c, *ring)
    if sim.core.breakthrough:
        pytest.skip("fluid reached the domain edge (treated like a crack tip there)")
    beams = sim.beams()
    intact = np.asarray(beams["intact"], dtype=bool)
    wet = _wet_beams(sim, beams)
    active = np.asarray(sim.active, dtype=bool)
    owner = _clusters(sim.n_polygons, beams, intact | ~wet)
    pos = np.array(sim.positions)
    on_border = set()
    for i in range(sim.n_polygons):
        p = np.asarray(sim.polygon(i))
        if np.any(np.isclose(p, 0.0)) or np.any(np.isclose(p[:, 0], x1)) or np.any(np.isclose(p[:, 1], y1)):
            on_border.add(owner[i])
    for root in set(owner) - on_border:  # the border clusters stay: no gap at the domain edge
        members = [i for i in range(sim.n_polygons) if owner[i] == root and active[i]]
        if not members:
            continue
        centre = pos[members, :2].mean(axis=0)
        # small moves, and moves that push fragments well into their neighbours and the wall
        theta, shift = rng.normal(0, 0.01), rng.normal(0, [0.05, 0.5, 1.5][seed % 3], 2)
        rot = np.array([[np.cos(theta), -np.sin(theta)], [np.sin(theta), np.cos(theta)]])
        for i in members:
            pos[i, :2] = centre + rot @ (pos[i, :2] - centre) + shift
            pos[i, 2] += theta
    sim.positions = pos
    sim.cut(-1e3, -1e3, -1e3, -1e3)  # cuts nothing; re-measures the fluid region
    assert sim.core.open_fluid_loops == 0
    polys = [Polygon(np.asarray(p)) for p in sim.polygons()]
    void = box(*cfg.domain).difference(unary_union(polys)).area
    overlap = sum(p.area for p in polys) - unary_union(polys).area
    assert sim.fracture_area == pytest.approx(void, rel=1e-6, abs=1e-6), (overlap, sim.fracture_area, void)
    assert sim.fracture_area > 0
    if seed % 3 == 2:
        assert overlap > 0.1  # the case the plain shoelace sum got wrong is exercised


# ---------------------------------------------------------------- damaged checkpoints
def _checkpoint_file(tmp_path):
    sim = hf.Simulation(_stressed(record_every=0.002))
    sim.run(until=0.005)
    return sim.checkpoint(tmp_path / "good.h5")


def test_damaged_checkpoint_files_give_a_clear_error(real_core, tmp_path):
    """1000 flips and cuts of a real checkpoint: each is refused with one-line ValueError, or
    (a byte HDF5 does not use: padding, free space) restores exactly the undamaged state;
    never a crash, another exception type or a silently different state."""
    good = _checkpoint_file(tmp_path).read_bytes()
    reference = hf.Simulation.restore(tmp_path / "good.h5")
    good_core, good_rows = bytes(reference.core.checkpoint_bytes()), reference._state.rows
    rng = np.random.default_rng(5)
    bad = tmp_path / "bad.h5"
    refused = 0
    for case in range(1000):
        data = bytearray(good)
        if case % 4 == 0:
            data = data[: int(rng.integers(0, len(data)))]
        else:
            at = int(rng.integers(0, len(data)))
            data[at] ^= 1 << int(rng.integers(0, 8))
        bad.write_bytes(bytes(data))
        try:
            back = hf.Simulation.restore(bad)
        except ValueError as err:
            assert "\n" not in str(err) and str(bad) in str(err)
            refused += 1
            continue
        assert bytes(back.core.checkpoint_bytes()) == good_core and back._state.rows == good_rows, case
    assert refused > 500, refused


@pytest.mark.parametrize("size", [0, 1000])
def test_truncated_checkpoint_on_resume_is_one_line(real_core, tmp_path, size):
    run = tmp_path / "d"
    assert subprocess.run([sys.executable, "-m", "hydrofrac.cli", "run", "quick", "--out", str(run),
                           "--quiet", "--set", "t_end=0.02"], env=cli_env(), capture_output=True).returncode == 0
    with open(run / "checkpoint.h5", "r+b") as f:
        f.truncate(size)
    proc = subprocess.run([sys.executable, "-m", "hydrofrac.cli", "run", "--resume", str(run), "--quiet"],
                          env=cli_env(), capture_output=True, text=True)
    assert proc.returncode == 2
    assert proc.stderr.count("\n") == 1 and "checkpoint" in proc.stderr and "Traceback" not in proc.stderr


# ---------------------------------------------------------------- output directories
@pytest.mark.parametrize("args", [("run", "quick", "--out", "/dev/null/x"), ("plot", "RUN", "--out", "/dev/null/x")])
def test_unwritable_out_is_one_line_exit_2(real_core, cli, tmp_path, args):
    run = tmp_path / "run"
    assert cli("run", "quick", "--out", run, "--quiet", "--set", "t_end=0.02", "--set", "vtk=false")[0] == 0
    code, _, err = cli(*[str(run) if a == "RUN" else a for a in args])
    assert code == 2 and err.count("\n") == 1 and "/dev/null/x" in err


def test_plot_of_a_directory_without_history_is_an_error(cli, tmp_path):
    (tmp_path / "config.toml").write_text(hf.Config().to_toml())
    code, _, err = cli("plot", tmp_path)
    assert code == 2 and "history" in err


def test_a_foreign_non_empty_out_directory_is_refused_unless_forced(real_core, cli, tmp_path):
    (tmp_path / "thesis.tex").write_text("mine")
    code, _, err = cli("run", "quick", "--out", tmp_path, "--quiet", "--set", "t_end=0.02")
    assert code == 2 and str(tmp_path) in err and "--force" in err
    assert cli("run", "quick", "--out", tmp_path, "--quiet", "--set", "t_end=0.02", "--force")[0] == 0
    assert (tmp_path / "thesis.tex").read_text() == "mine"


# ---------------------------------------------------------------- sizes
def test_a_single_polygon_is_refused_naming_nx(cli):
    code, _, err = cli("validate", "quick", "--set", "nx=1", "--set", "ny=1")
    assert code == 2 and err.startswith("hydrofrac: error: nx:") and ">= 2" in err


def test_too_many_polygons_for_the_memory_are_refused_up_front(cli, monkeypatch):
    import hydrofrac.simulation as simulation

    monkeypatch.setattr(simulation, "_available_memory", lambda: 8 * 2**30)
    code, _, err = cli("validate", "quick", "--set", "nx=2000", "--set", "ny=2000")
    assert code == 2 and "nx/ny" in err and "GiB" in err and "8.0 GiB is available" in err
    assert simulation.estimate_memory(hf.Config().replace(nx=25, ny=25)) < 2**30


# ---------------------------------------------------------------- SIGTERM
def test_sigterm_writes_a_checkpoint_and_the_history(real_core, tmp_path):
    out = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "hydrofrac.cli", "run", "quick", "--out", str(out),
                             "--quiet", "--set", "t_end=1e6", "--set", "stop_at_breakthrough=false", "--set", "loading=\"dynamic\"",
                             "--set", "checkpoint_every=1e5"],
                            env=cli_env(), stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        hist = out / "history.csv"
        if hist.is_file() and len(hist.read_text().splitlines()) > 3:
            break
        time.sleep(0.1)
    rows_while_running = len((out / "history.csv").read_text().splitlines()) - 1
    assert rows_while_running >= 3  # flushed as the run goes
    proc.send_signal(signal.SIGTERM)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 143, err
    assert "terminated" in err and "--resume" in err
    sim = hf.Simulation.restore(out / "checkpoint.h5")
    assert sim.time > 0
    history = hf.load_result(out).history
    assert len(history) >= rows_while_running and history["step"].is_unique


# ---------------------------------------------------------------- progress bar
def test_progress_shows_significant_digits_and_starts_where_a_resume_stands(real_core, capsys, monkeypatch):
    from hydrofrac.simulation import _Progress

    monkeypatch.setenv("COLUMNS", "64")
    sim = hf.Simulation(hf.Config().replace(nx=4, ny=4, fluid_model="column", t_end=0.0008,
                                            record_every=0.0002, snapshot_every=None))
    sim.run(progress=True)
    err = capsys.readouterr().err
    assert "0.0008/0.0008 s" in err and "0.0/0.0008" not in err
    lines = [line for line in err.replace("\r", "\n").splitlines() if line.strip()]
    assert lines and max(len(line) for line in lines) <= 64  # never wraps (a wrapped line shows twice)
    bar = _Progress(sim.core, 0.0016)
    assert bar.bar.n == pytest.approx(sim.time)
    bar.close()


# ---------------------------------------------------------------- permissions
def test_result_files_honour_the_umask(real_core, tmp_path):
    old = os.umask(0o027)
    try:
        sim = hf.Simulation(hf.Config().replace(nx=4, ny=4, fluid_model="column", t_end=0.001,
                                                record_every=0.0005, snapshot_every=None, vtk=False))
        sim.run(out_dir=tmp_path, checkpoint_every=0.001)
    finally:
        os.umask(old)
    for name in ("config.toml", "history.csv", "summary.json", "checkpoint.h5", "snapshots.h5"):
        assert stat.S_IMODE((tmp_path / name).stat().st_mode) == 0o640, name


# ---------------------------------------------------------------- resume changes
def test_resume_extends_a_finished_run_and_refuses_fixed_keys(real_core, cli, tmp_path):
    run = tmp_path / "run"
    assert cli("run", "quick", "--out", run, "--quiet", "--set", "t_end=0.02", "--set", "vtk=false")[0] == 0
    code, _, err = cli("run", "--resume", run, "--quiet", "--set", "p0=1e6")
    assert code == 2 and "p0" in err and "t_end" in err
    code, out, _ = cli("run", "--resume", run, "--quiet", "--set", "t_end=0.04")
    assert code == 0 and "t_end" in out
    history = hf.load_result(run).history
    assert history["t"].iloc[-1] == pytest.approx(0.04) and history["step"].is_unique
    assert hf.Simulation.restore(run / "checkpoint.h5").config.t_end == 0.04
    text = (run / "config.toml").read_text().replace("seed = 1", "seed = 7")
    (run / "config.toml").write_text(text)
    code, _, err = cli("run", "--resume", run, "--quiet", "--set", "t_end=0.05")
    assert code == 2 and "seed" in err and "config.toml" in err
    assert "seed = 7" in (run / "config.toml").read_text()  # not overwritten


# ---------------------------------------------------------------- TOML tables, endless runs
def test_a_run_with_no_stop_rule_is_warned_about(cli):
    code, _, err = cli("validate", "quick", "--set", "t_end=inf")
    assert code == 0 and "warning: t_end" in err


# ---------------------------------------------------------------- the run loop
@pytest.mark.parametrize("value", [0, -1, -0.5, float("nan")])
def test_record_every_must_be_positive(real_core, value):
    sim = hf.Simulation(hf.Config().replace(nx=4, ny=4, fluid_model="column", t_end=0.001))
    with pytest.raises(ValueError) as info:
        sim.run(record_every=value)
    assert getattr(info.value, "field", None) == "record_every"


def test_resume_with_another_record_interval_keeps_its_place(real_core, tmp_path):
    cfg = hf.Config().replace(nx=4, ny=4, fluid_model="column", t_end=0.004, record_every=0.001,
                              snapshot_every=None)
    sim = hf.Simulation(cfg)
    sim.run(until=0.002)
    sim.checkpoint(tmp_path / "ck.h5")
    back = hf.Simulation.restore(tmp_path / "ck.h5")
    res = back.run(record_every=0.0005)
    t = res.history["t"].to_numpy()
    assert res.history["step"].is_unique
    # the record due at 0.003 (old interval) stays due; the new interval applies after it
    np.testing.assert_allclose(t, [0, 0.001, 0.002, 0.003, 0.0035, 0.004], atol=1e-9)


# ---------------------------------------------------------------- poisoned handle
def test_a_failed_handle_refuses_checkpoint_cut_and_setters(real_core):
    sim = hf.Simulation(hf.Config().replace(nx=4, ny=4, fluid_model="column", t_end=1.0))
    vel = np.array(sim.velocities)
    vel[0, 0] = 1e9  # moves far more than a polygon per step: divergence
    sim.velocities = vel
    with pytest.raises(real_core.SimulationError):
        sim.step(5)
    for action in (lambda: sim.core.checkpoint_bytes(), lambda: sim.cut(0, 0, 1, 1),
                   lambda: sim.set_fixed(0), lambda: sim.set_external_load(0, 1, 1),
                   lambda: setattr(sim, "positions", np.asarray(sim.positions))):
        with pytest.raises(real_core.SimulationError, match="previous step failed"):
            action()


# ---------------------------------------------------------------- property tests
hypothesis = pytest.importorskip("hypothesis")
from hypothesis import HealthCheck, assume, given, settings, strategies as st  # noqa: E402


@st.composite
def _convex(draw):
    n = draw(st.integers(3, 8))
    cx, cy = draw(st.floats(-5, 5)), draw(st.floats(-5, 5))
    r = draw(st.floats(0.2, 3))
    angles = np.sort(np.array(draw(st.lists(st.floats(0, 2 * np.pi - 1e-3), min_size=n, max_size=n, unique=True))))
    # Distinct angles a few 1e-16 apart give vertices whose turn is reflex by rounding, which the
    # core rightly refuses as not convex: keep the vertices 1e-3 rad apart, the wrap included.
    assume(np.diff(np.r_[angles, angles[0] + 2 * np.pi]).min() > 1e-3)
    return np.c_[cx + r * np.cos(angles), cy + r * np.sin(angles)]


@settings(max_examples=200, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(_convex(), _convex())
def test_overlap_of_convex_pairs_is_symmetric_and_bounded(real_core, a, b):
    pa, pb = Polygon(a), Polygon(b)
    if not (pa.is_valid and pb.is_valid) or pa.area < 1e-6 or pb.area < 1e-6:
        return
    ab, ba = hf.geometry.overlap(a, b), hf.geometry.overlap(b, a)
    area_ab = ab.area if ab is not None else 0.0
    area_ba = ba.area if ba is not None else 0.0
    assert area_ab == pytest.approx(area_ba, rel=1e-9, abs=1e-12)
    assert area_ab <= min(pa.area, pb.area) * (1 + 1e-9)
    assert area_ab == pytest.approx(pa.intersection(pb).area, rel=1e-6, abs=1e-9)


def test_overlap_refuses_a_vertex_pair_that_rounds_to_a_reflex_turn(real_core):
    """Two adjacent angles 9e-16 apart (the case a property example once drew): the vertices
    share x and differ by 9e-16 in y, so the turn at them is reflex by rounding. The core refuses
    the polygon with an error that names the argument (no panic), and takes it without the
    duplicate."""
    a = np.array([[1.0, 0.0], [0.54030231, 0.84147098], [-0.41614684, 0.90929743]])
    last = 2 * np.pi - 1e-3
    angles = np.array([0.0, 1.0, np.nextafter(last, 0.0), last])
    b = np.c_[np.cos(angles), np.sin(angles)]
    with pytest.raises(ValueError, match=r"^b: must be a convex counter-clockwise polygon"):
        hf.geometry.overlap(a, b)
    assert hf.geometry.overlap(a, b[[0, 1, 3]]) is not None


_FIELDS = st.fixed_dictionaries({
    "nx": st.integers(-1, 5), "ny": st.integers(-1, 5), "jitter": st.floats(-0.5, 1.5),
    "damping": st.floats(-1e5, 1e9), "threshold_tensile": st.floats(-0.1, 1.2),
    "sigma_x": st.floats(-1e6, 5e7), "p0": st.floats(-1e6, 1e8),
    "fluid_model": st.sampled_from(["none", "constant", "column", "injection", "bogus"]),
    "dt": st.floats(1e-7, 2e-4), "stress_ramp_time": st.floats(0, 0.005), "settle_max_time": st.floats(0, 0.005),
})


@settings(max_examples=25, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(_FIELDS)
def test_random_configs_are_refused_by_field_or_run_finite(real_core, fields):
    try:
        cfg = hf.Config().replace(snapshot_every=None, checkpoint_every=None, **fields)
        sim = hf.Simulation(cfg)
    except ValueError as err:
        assert getattr(err, "field", None) in set(fields) | {"dt"}, err
        assert "\n" not in str(err)
        return
    try:
        sim.step(200)
    except real_core.SimulationError as err:  # a divergence is reported, never NaN carried on
        assert "diverged" in str(err)
        return
    assert np.isfinite(sim.positions).all() and np.isfinite(sim.pressure) and np.isfinite(sim.fracture_area)


# ---------------------------------------------------------------- pressure ticks
def test_pressure_axes_show_plain_mpa_without_an_offset():
    """A column run near p0 = 103.4 MPa with tiny changes: the ticks read 103.4x, not '+1.034e2'."""
    import pandas as pd
    from types import SimpleNamespace

    from hydrofrac import plotting

    t = np.linspace(0, 10, 50)
    p = 103.4e6 + 2e3 * np.sin(t)
    history = pd.DataFrame({"t": t, "step": np.arange(50), "p": p, "area": 20 + 1e-4 * t, "perimeter": 30 + 0 * t,
                            "V": 0 * t, "V_lost": 0 * t, "q_lost": 0 * t, "V_injected": 0 * t,
                            "n_broken": np.zeros(50, int), "kinetic_energy": 0 * t, "elastic_energy": 0 * t,
                            "phase": "running"})
    res = SimpleNamespace(config=SimpleNamespace(name="c", fluid_model="column", sigma_x=0.0, sigma_y=0.0),
                          history=history, events=pd.DataFrame(), snapshots=[], stop_reason="t_end")
    fig = plotting.histories(res)
    fig.canvas.draw()
    for ax in fig.axes:
        assert ax.yaxis.get_offset_text().get_text() == "", ax.get_ylabel()
    labels = [lab.get_text() for lab in fig.axes[0].get_yticklabels() if lab.get_text()]
    assert labels and all(float(lab.replace("\u2212", "-")) > 100 for lab in labels), labels


# ---------------------------------------------------------------- the fake core follows _core.pyi
def test_the_fake_core_only_offers_what_the_real_core_declares():
    """tests/conftest.py's FakeSimulation stands in for the run loop's use of the core: every
    member it has must exist in _core.pyi (so a renamed or removed core method breaks here)."""
    import ast
    from pathlib import Path

    import conftest

    pyi = ast.parse((Path(hf.__file__).parent / "_core.pyi").read_text())
    declared = {n.name for c in pyi.body if isinstance(c, ast.ClassDef) and c.name == "Simulation"
                for n in c.body if isinstance(n, ast.FunctionDef)}
    fake = {name for name in vars(conftest.FakeSimulation) if not name.startswith("_")} - {"controls"}
    assert fake and fake <= declared, sorted(fake - declared)


# ---------------------------------------------------------------- a hole open to the outside
@pytest.mark.parametrize("changes, field", [({"nx": 2, "ny": 2}, "nx"), ({"hole": (0.5, 0.5)}, "hole")])
def test_a_hole_on_the_domain_edge_is_refused_by_field(real_core, changes, field):
    """The polygon removed at t = 0 must not have a side on the domain edge: the fluid would leave
    the domain at once and its boundary walk cannot close (no fracture area)."""
    cfg = hf.Config().replace(**{"nx": 6, "ny": 6, "fluid_model": "constant", "p0": 1e6, **changes})
    with pytest.raises(hf.ConfigError) as err:
        hf.Simulation(cfg)
    assert err.value.field == field and "domain edge" in str(err.value)
    hf.Simulation(cfg.replace(fluid_model="none")).step(10)  # the rock alone is fine
    hf.Simulation(cfg.replace(nx=6, ny=6, hole=(14.0, 14.0))).step(10)  # and a hole inside too
