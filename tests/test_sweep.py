"""Sweeps on Dask: a LocalCluster sweep equals the same runs done directly (bitwise), a bad
point and a killed worker are isolated, a rerun skips finished points and retries failed ones,
submission to a real `dask scheduler` + `dask worker` pair, the CLI, the bundled sweeps, and
the sweep measures (anisotropy, breakdown time) on hand-made results."""
from __future__ import annotations

import math
import os
import socket
import subprocess
import sys
import types
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

import hydrofrac as hf
from conftest import PYTHON_SRC, cli_env, run_cli_subprocess

distributed = pytest.importorskip("distributed")
pytest.importorskip("pyarrow")

from hydrofrac.sweep import RESULT_COLUMNS, load_sweep, parse_sweep, run_point  # noqa: E402

# quick (8x8, column from 47 MPa) with thresholds low enough that beams break within 0.1 s; the
# hole at (20, 20) m is inside the 8 and 10 cell wide rocks and on the edge of the 3 cell wide
# one, which the config accepts and only the run refuses: those points fail
SWEEP_TOML = """
scenario = "quick"
seeds = [1, 2, 3]
[set]
t_end = 0.1
threshold_tensile = 0.003
threshold_shear = 0.003
threshold_angle = 0.003
vtk = false
hole = [20.0, 20.0]
[grid]
nx = [8, 10, 3]
[plot]
x = "nx"
y = "n_broken"
"""
KILLED = {"nx": 10, "seed": 3}  # the point whose worker dies on the first sweep


def _dying_runner(base, overrides, run_name, point_dir, *args):
    """run_point, except that the worker running the KILLED point dies (as if OOM-killed);
    notes the worker's RAYON_NUM_THREADS beside the point."""
    if all(overrides.get(k) == v for k, v in KILLED.items()):
        os._exit(3)
    record = run_point(base, overrides, run_name, point_dir, *args)
    (Path(point_dir) / "rayon.txt").write_text(os.environ.get("RAYON_NUM_THREADS", "unset"))
    return record


def _read_history(point_dir: Path) -> pd.DataFrame:
    # pandas 3 reads floats round-trip by default (and deprecates the option)
    exact = {} if int(pd.__version__.split(".")[0]) >= 3 else {"float_precision": "round_trip"}
    return pd.read_csv(point_dir / "history.csv", **exact)


@pytest.fixture(scope="module")
def first_sweep(tmp_path_factory):
    """The test sweep on a 2-process LocalCluster; a task dying with its worker counts as
    failed at once (allowed-failures 0; one task per worker so no bystander dies with it)."""
    import cloudpickle
    import dask

    pytest.importorskip("hydrofrac._core")
    root = tmp_path_factory.mktemp("sweep")
    (root / "s.toml").write_text(SWEEP_TOML)
    spec = load_sweep(root / "s.toml")
    cloudpickle.register_pickle_by_value(sys.modules[__name__])  # workers can't import tests/
    old_path = os.environ.get("PYTHONPATH")
    os.environ["PYTHONPATH"] = os.pathsep.join(p for p in (str(PYTHON_SRC), old_path) if p)
    try:
        with dask.config.set({"distributed.scheduler.allowed-failures": 0,
                              "distributed.scheduler.worker-saturation": 1.0}):
            result = hf.sweep(spec, root / "out", workers=2, progress=False, runner=_dying_runner)
    finally:
        cloudpickle.unregister_pickle_by_value(sys.modules[__name__])
        if old_path is None:
            os.environ.pop("PYTHONPATH", None)
        else:
            os.environ["PYTHONPATH"] = old_path
    return spec, result


def _rows(summary: pd.DataFrame, **where) -> pd.DataFrame:
    mask = np.ones(len(summary), dtype=bool)
    for key, value in where.items():
        mask &= summary[key].to_numpy() == value
    return summary[mask]


def test_local_cluster_equals_direct_runs_bitwise(first_sweep):
    spec, result = first_sweep
    assert len(result.summary) == 9 and result.n_run == 9 and result.n_skipped == 0
    checked = 0
    for point in spec.points():
        if point.values["nx"] not in (8, 10) or point.seed not in (1, 2):
            continue
        row = _rows(result.summary, point_id=point.id).iloc[0]
        assert row["status"] == "ok", row["error"]
        sim = hf.Simulation(spec.base.replace(**point.overrides))
        direct = sim.run()
        saved = _read_history(result.out_dir / "points" / point.id)
        for column in direct.history.columns.drop("phase"):
            assert np.array_equal(saved[column].to_numpy(dtype=float),
                                  direct.history[column].to_numpy(dtype=float)), (point.id, column)
        assert row["n_broken"] == sim.n_broken
        assert row["fracture_area"] == sim.fracture_volume / spec.base.thickness
        assert row["peak_pressure"] == direct.history["p"].max()
        times = direct.events["time"].to_numpy(dtype=float)
        expected_break = times.min() if len(times) else math.nan
        assert row["breakdown_time"] == expected_break or (math.isnan(row["breakdown_time"])
                                                           and math.isnan(expected_break))
        assert math.isnan(row["efficiency"])  # a column run, not an injection
        checked += 1
    assert checked == 4
    cores = os.cpu_count() or 1  # 2 worker processes x cores // 2 rayon threads
    rayon = {(p / "rayon.txt").read_text() for p in (result.out_dir / "points").iterdir()
             if (p / "rayon.txt").exists()}
    assert rayon == {str(max(1, cores // 2))}
    assert (result.summary["n_broken"].fillna(0) > 0).any(), "no point broke: the test shows little"


def test_bad_value_and_killed_worker_are_isolated(first_sweep):
    spec, result = first_sweep
    summary = result.summary
    bad = _rows(summary, nx=3)
    assert len(bad) == 3 and (bad["status"] == "failed").all()
    assert all(e.startswith("hole:") and "domain edge" in e for e in bad["error"])
    killed = _rows(summary, **KILLED)
    assert killed["status"].tolist() == ["failed"] and "KilledWorker" in killed["error"].iloc[0]
    ok = summary[summary["status"] == "ok"]
    assert len(ok) == 5 and (ok["error"].fillna("") == "").all()
    assert np.isfinite(ok["wall_time_s"]).all() and np.isfinite(ok["peak_pressure"]).all()
    assert result.n_failed == 4 and not result.ok
    on_disk = pd.read_csv(result.out_dir / "summary.csv")
    parquet = pd.read_parquet(result.out_dir / "summary.parquet")
    for frame in (on_disk, parquet):
        assert list(frame.columns) == ["point_id", "seed", "nx", "status", "error", *RESULT_COLUMNS]
        assert frame["status"].tolist() == summary["status"].tolist()
    figure = result.plot()
    assert figure is not None and figure.stat().st_size > 0


# ------------------------------------------------------------------ a real scheduler + worker
def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def dask_pair():
    """``dask scheduler`` and one ``dask worker`` (1 thread, RAYON_NUM_THREADS=1) on free
    localhost ports, as subprocesses; always torn down."""
    port = _free_port()
    address = f"tcp://127.0.0.1:{port}"
    env = {**cli_env(), "RAYON_NUM_THREADS": "1"}
    dask_cli = [sys.executable, "-m", "dask"]
    procs = []
    try:
        procs.append(subprocess.Popen(
            [*dask_cli, "scheduler", "--host", "127.0.0.1", "--port", str(port), "--no-dashboard"],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        procs.append(subprocess.Popen(
            [*dask_cli, "worker", address, "--nthreads", "1", "--nworkers", "1", "--host",
             "127.0.0.1", "--no-dashboard", "--worker-port", str(_free_port()),
             "--nanny-port", str(_free_port())],
            env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL))
        with distributed.Client(address, timeout="60s") as client:
            client.wait_for_workers(1, timeout=90)
        yield address
    finally:
        for proc in reversed(procs):
            proc.terminate()
        for proc in reversed(procs):
            try:
                proc.wait(timeout=20)
            except subprocess.TimeoutExpired:
                proc.kill()
                proc.wait()


def test_rerun_skips_finished_points_and_retries_failed_ones(first_sweep, dask_pair):
    spec, first = first_sweep
    points = first.out_dir / "points"
    ok_ids = first.summary.loc[first.summary["status"] == "ok", "point_id"].tolist()
    stamps = {(pid, name): (points / pid / name).stat().st_mtime_ns
              for pid in ok_ids for name in ("point.json", "history.csv", "snapshots.h5")}
    again = hf.sweep(spec, first.out_dir, scheduler=dask_pair, progress=False)
    assert again.n_skipped == 5 and again.n_run == 4
    assert {k: (points / k[0] / k[1]).stat().st_mtime_ns for k in stamps} == stamps  # not rerun
    killed = _rows(again.summary, **KILLED).iloc[0]
    assert killed["status"] == "ok"  # retried, and this time its worker lived
    assert hf.sweep.read_record(points / killed["point_id"])["attempts"] == 2
    for pid in _rows(again.summary, nx=3)["point_id"]:
        assert hf.sweep.read_record(points / pid)["attempts"] == 2  # retried, failed again
    kept = again.summary.set_index("point_id").loc[ok_ids]
    pd.testing.assert_frame_equal(kept, first.summary.set_index("point_id").loc[ok_ids])


def test_cli_sweep_by_scheduler_address(real_core, tmp_path, dask_pair):
    # one good point, one step the rock refuses (above its critical one), one run that
    # diverges (the same step forced)
    (tmp_path / "s.toml").write_text('scenario = "quick"\nseeds = [4]\n[set]\nt_end = 0.05\n'
                                     'vtk = false\n[grid.step]\ndt = [1e-4, 5e-3, 5e-3]\n'
                                     'force_dt = [false, false, true]\n')
    proc = run_cli_subprocess("sweep", tmp_path / "s.toml", "--out", tmp_path / "out",
                              "--scheduler", dask_pair, "--quiet", timeout=180)
    assert proc.returncode == 1, proc.stderr
    assert "Traceback" not in proc.stderr
    summary = pd.read_csv(tmp_path / "out" / "summary.csv")
    assert summary["status"].tolist() == ["ok", "failed", "failed"]
    assert summary["error"].iloc[1].startswith("dt:") and "critical time step" in summary["error"].iloc[1]
    assert summary["error"].iloc[2].startswith("SimulationError: simulation diverged")
    history = _read_history(tmp_path / "out" / "points" / summary["point_id"].iloc[0])
    assert history["t"].iloc[-1] == pytest.approx(0.05)
    assert "failed" in proc.stderr and summary["point_id"].iloc[1] in proc.stderr


# ------------------------------------------------------------------ bad sweep files (exit 2)
BAD_SWEEPS = {
    "unknown_top_key": ('scenario = "quick"\nseeds = [1]\nsedes = [2]\n', "sedes"),
    "missing_seeds": ('scenario = "quick"\n', "seeds"),
    "empty_seeds": ('scenario = "quick"\nseeds = []\n', "seeds"),
    "seeds_not_a_list": ('scenario = "quick"\nseeds = 3\n', "seeds"),
    "negative_seed": ('scenario = "quick"\nseeds = [1, -2]\n', "seeds"),
    "unknown_scenario": ('scenario = "fig99"\nseeds = [1]\n', "scenario"),
    "scenario_not_a_string": ('scenario = 5\nseeds = [1]\n', "scenario"),
    "unknown_set_key": ('scenario = "quick"\nseeds = [1]\n[set]\nyoung = 1e9\n', "set.young"),
    "bad_set_value": ('scenario = "quick"\nseeds = [1]\n[set]\nnx = 0\n', "set.nx"),
    "seed_in_set": ('scenario = "quick"\nseeds = [1]\n[set]\nseed = 4\n', "set.seed"),
    "unknown_grid_key": ('scenario = "quick"\nseeds = [1]\n[grid]\nsigma_z = [1.0]\n', "grid.sigma_z"),
    "empty_grid_list": ('scenario = "quick"\nseeds = [1]\n[grid]\nnx = []\n', "grid.nx"),
    "grid_not_a_list": ('scenario = "quick"\nseeds = [1]\n[grid]\nnx = 8\n', "grid.nx"),
    "grid_wrong_type": ('scenario = "quick"\nseeds = [1]\n[grid]\nleakoff = [true, "no"]\n', "grid.leakoff"),
    # refused by the config before any point runs (hours of good points must not go first)
    "grid_choice_typo": ('scenario = "quick"\nseeds = [1]\n[grid]\nloading = ["dynamic", "quasistatic"]\n',
                         "grid.loading[1]: input should be 'dynamic' or 'quasi_static'"),
    "grid_out_of_range": ('scenario = "quick"\nseeds = [1]\n[grid]\nnx = [8, -1]\n', "grid.nx[1]: must be >= 2, got -1"),
    "grid_nan": ('scenario = "quick"\nseeds = [1]\n[grid]\nt_end = [nan]\n', "grid.t_end[0]"),
    "linked_out_of_range": ('scenario = "quick"\nseeds = [1]\n[grid.size]\nnx = [8, 9]\nny = [8, 0]\n',
                            "grid.size.ny[1]"),
    "grid_repeated": ('scenario = "quick"\nseeds = [1]\n[grid]\nnx = [6, 8, 6]\n', "grid.nx[2]: repeats [0]"),
    "grid_and_set": ('scenario = "quick"\nseeds = [1]\n[set]\nnx = 8\n[grid]\nnx = [9]\n', "grid.nx"),
    "linked_lengths": ('scenario = "quick"\nseeds = [1]\n[grid.size]\nnx = [8, 9]\nny = [8]\n', "grid.size"),
    "plot_x_not_grid": ('scenario = "quick"\nseeds = [1]\n[grid]\nnx = [8]\n[plot]\nx = "ny"\n'
                        'y = "anisotropy"\n', "plot.x"),
    "malformed": ('scenario = = "quick"\n', "invalid TOML"),
}


@pytest.mark.parametrize("kind", sorted(BAD_SWEEPS))
def test_bad_sweep_file_exits_2_with_one_line(cli, tmp_path, kind):
    text, needle = BAD_SWEEPS[kind]
    (tmp_path / "bad.toml").write_text(text)
    code, out, err = cli("sweep", tmp_path / "bad.toml", "--out", tmp_path / "out")
    assert code == 2, (out, err)
    lines = err.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("hydrofrac: error: ") and needle in lines[0], err
    assert not (tmp_path / "out").exists()  # nothing started


def test_cli_rejects_bad_workers(cli, tmp_path):
    code, _, err = cli("sweep", "fig6", "--workers", "0")
    assert code == 2 and "--workers" in err


def test_any_config_key_can_be_a_grid_axis():
    spec = parse_sweep({"scenario": "quick", "seeds": [1, 2],
                        "grid": {"contact_law": ["energy_conserving", "paper"],
                                 "size": {"nx": [8, 12], "ny": [9, 13]}}})
    points = spec.points()
    assert len(points) == 2 * 2 * 2
    assert {(p.values["nx"], p.values["ny"]) for p in points} == {(8, 9), (12, 13)}
    assert len({p.id for p in points}) == len(points)
    assert [p.id for p in points] == [p.id for p in parse_sweep(
        {"scenario": "quick", "seeds": [1, 2], "grid": {"contact_law": ["energy_conserving", "paper"],
                                                        "size": {"nx": [8, 12], "ny": [9, 13]}}}).points()]
    cfg = spec.base.replace(**points[-1].overrides)
    assert (cfg.contact_law, cfg.nx, cfg.ny, cfg.seed) == ("paper", 12, 13, 2)
    changed = parse_sweep({"scenario": "quick", "seeds": [1, 2], "set": {"p0": 40e6},
                           "grid": {"contact_law": ["energy_conserving", "paper"],
                                    "size": {"nx": [8, 12], "ny": [9, 13]}}})
    assert not {p.id for p in points} & {p.id for p in changed.points()}  # no stale reuse


# ------------------------------------------------------------------ bundled sweeps
def test_bundled_sweeps_are_the_papers_figures(real_core, cli):
    from hydrofrac.config import tomllib
    from importlib import resources

    raw = {n: tomllib.loads(resources.files("hydrofrac").joinpath(f"sweeps/{n}.toml").read_text())
           for n in ("fig6", "fig8")}
    assert raw["fig6"]["scenario"] == "fig4-cal" and raw["fig8"]["scenario"] == "fig8c-cal"
    have = set(hf.scenarios.scenario_names())
    fig6 = load_sweep("fig6", scenario=None if "fig4-cal" in have else "fig4")
    fig8 = load_sweep("fig8", scenario=None if "fig8c-cal" in have else "fig8c")
    sizes = sorted({(p.values["nx"], p.values["ny"]) for p in fig6.points()})
    assert sizes == [(10, 10), (20, 20), (30, 30), (40, 40), (50, 50), (100, 100)]
    for p in fig6.points():  # every array models the same rock, with dt under the critical step
        cfg = fig6.base.replace(**p.overrides)
        assert cfg.nx * cfg.cell == pytest.approx(96.0)
        assert cfg.dt < real_core.critical_dt(cfg.core_params())
    ratios = sorted({p.values["sigma_x"] / fig8.base.sigma_y for p in fig8.points()})
    assert ratios == pytest.approx([1.0, 2.0, 3.0]) and fig8.base.sigma_y == 34.5e6
    assert len(fig6.seeds) >= 5 and len(fig8.seeds) >= 5
    swap = load_sweep("fig8-swap", scenario=None if "fig8c-cal" in have else "fig8c")
    # Fig. 8's 3:1 turned by 90 degrees: the stresses exchanged, nothing else.
    assert (swap.base.sigma_x, swap.base.sigma_y) == (fig8.base.sigma_y, 3 * fig8.base.sigma_y)
    assert raw["fig8"]["scenario"] == tomllib.loads(
        resources.files("hydrofrac").joinpath("sweeps/fig8-swap.toml").read_text())["scenario"]
    assert len(swap.seeds) >= 5
    if "fig4-cal" not in have:  # the name resolves to the bundled file, which names fig4-cal
        code, _, err = cli("sweep", "fig6")
        assert code == 2 and "fig4-cal" in err


# ------------------------------------------------------------------ measures on hand-made results
def _result(broken=(), boundary=(), events=None, history=None):
    snap = types.SimpleNamespace(broken=np.asarray(broken, dtype=float).reshape(-1, 4),
                                 boundary=np.asarray(boundary, dtype=float).reshape(-1, 2))
    return types.SimpleNamespace(snapshots=[snap], events=events, history=history)


def test_anisotropy_is_extent_x_over_extent_y():
    # two broken sides spanning x in [0, 10], y in [1, 3]: extent 10 / 2
    res = _result(broken=[[0, 1, 4, 2], [6, 3, 10, 2.5]], boundary=[[0, 0], [2, 0], [2, 8], [0, 8]])
    assert hf.analysis.anisotropy(res) == pytest.approx(5.0)
    assert hf.analysis.anisotropy(res, source="fluid") == pytest.approx(2.0 / 8.0)
    assert math.isnan(hf.analysis.anisotropy(_result()))
    assert math.isnan(hf.analysis.anisotropy(_result(broken=[[0, 1, 4, 1]])))  # no y extent
    events = pd.DataFrame({"x": [0.0, 3.0, 1.0], "y": [0.0, 1.0, 2.0]})
    no_snapshots = types.SimpleNamespace(snapshots=[], events=events, history=None)
    assert hf.analysis.anisotropy(no_snapshots) == pytest.approx(1.5)
    with pytest.raises(ValueError, match="source"):
        hf.analysis.anisotropy(res, source="wet")


def test_breakdown_time_ignores_breaks_while_settling():
    history = pd.DataFrame({"t": [0.0, 1.0, 2.0], "step": [500, 600, 700], "p": [1.0, 2.0, 3.0],
                            "phase": ["running"] * 3})
    events = pd.DataFrame({"time": [0.0, 0.0, 1.25, 0.75], "step": [120, 500, 625, 575]})
    res = _result(events=events, history=history)
    assert hf.analysis.breakdown_time(res) == 0.75
    settling_only = _result(events=events.iloc[:2], history=history)
    assert math.isnan(hf.analysis.breakdown_time(settling_only))
    assert math.isnan(hf.analysis.breakdown_time(_result(events=events.iloc[:0], history=history)))


def test_seed_statistics_mean_and_standard_error():
    from hydrofrac.sweep_plots import seed_statistics

    summary = pd.DataFrame({"nx": [10, 10, 10, 20, 20, 20], "status": ["ok"] * 5 + ["failed"],
                            "fractal_dimension": [1.0, 1.2, 1.4, 1.1, float("nan"), 9.0]})
    stats = seed_statistics(summary, "nx", "fractal_dimension")
    assert stats["nx"].tolist() == [10, 20] and stats["n"].tolist() == [3, 1]
    assert stats["mean"].tolist() == pytest.approx([1.2, 1.1])
    assert stats["stderr"].iloc[0] == pytest.approx(0.2 / math.sqrt(3))  # sample std 0.2
    assert math.isnan(stats["stderr"].iloc[1])


def test_seed_statistics_per_series():
    from hydrofrac.sweep_plots import seed_statistics

    summary = pd.DataFrame({"status": ["ok"] * 6, "nx": [10, 10, 20, 20, 10, 10],
                            "dist": ["a", "a", "a", "a", "b", "b"],
                            "fractal_dimension": [1.0, 1.2, 1.3, 1.5, 2.0, 2.0]})
    stats = seed_statistics(summary, "nx", "fractal_dimension", ["dist"])
    assert stats[["dist", "nx"]].values.tolist() == [["a", 10], ["a", 20], ["b", 10]]
    assert stats["mean"].tolist() == pytest.approx([1.1, 1.4, 2.0])
    assert stats["stderr"].iloc[0] == pytest.approx(np.std([1.0, 1.2], ddof=1) / np.sqrt(2))
    assert stats["n"].tolist() == [2, 2, 2]


def test_statistics_lines_count_the_points_without_a_value():
    from hydrofrac.sweep_plots import statistics_lines

    summary = pd.DataFrame({"nx": [40, 40, 40, 50, 50], "status": ["ok", "ok", "ok", "ok", "failed"],
                            "fractal_dimension": [1.2, float("nan"), 1.4, 1.25, float("nan")]})
    lines = statistics_lines(summary, "nx", "fractal_dimension")
    assert lines[0].startswith("fractal_dimension by nx")
    assert lines[1] == "  nx 40: 1.30 +- 0.10 (n = 2; 1 of 3 without a value)"  # sample std of 1.2, 1.4: sqrt(0.02)
    assert lines[2] == "  nx 50: 1.25 (n = 1)"  # a failed point is not "without a value"
