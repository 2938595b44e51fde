"""Run directories (save/load), atomic writes, checkpoints, restart identity, Ctrl-C and
divergence handling. The run-loop tests use the fake core of conftest.py; the identity
tests at the end use the compiled core (skipped until it is built)."""
from __future__ import annotations

import sys
import os
import xml.etree.ElementTree as ET
from pathlib import Path

import h5py
import meshio
import numpy as np
import pandas as pd
import pytest

import hydrofrac as hf
from conftest import table_i
from hydrofrac.io import HISTORY_COLUMNS, Result, Snapshot, atomic_path, atomic_write_text, load_result

RUN_FILES = {"config.toml", "history.csv", "events.csv", "snapshots.h5", "summary.json", "fracture.pvd"}


def _synthetic_result(n_snap: int = 2) -> Result:
    cfg = hf.scenario("quick")
    history = pd.DataFrame({c: np.arange(4.0) for c in HISTORY_COLUMNS})
    history["step"] = np.arange(4)
    history["n_broken"] = [0, 1, 1, 3]
    history["phase"] = ["running"] * 3 + ["stopped"]
    events = pd.DataFrame({"time": [0.5], "step": [5], "beam": [2], "i": [1], "j": [3],
                           "mode": ["shear"], "x": [1.0], "y": [2.0], "energy": [3.5]})
    tri = np.array([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])
    pent = np.array([[2.0, 0.0], [3.0, 0.0], [3.5, 1.0], [2.5, 2.0], [1.8, 1.0]])
    snaps = [Snapshot(t=float(k), polygons=[tri + k, pent], boundary=np.ones((3, 2)) * k,
                      wet_sides=np.arange(8.0).reshape(2, 4), broken=np.zeros((0, 4)),
                      pore_pressure=np.full((2, 3), 6.9e6) if k else None,
                      pore_extent=(0.0, 0.0, 3.0, 2.0) if k else None,
                      polygon_ids=np.array([0, 2]), broken_count=np.array([1, 0]))
             for k in range(n_snap)]
    return Result(cfg, history, events, snaps, stop_reason="t_end", info={"steps": 4})


def test_result_round_trip(tmp_path):
    res = _synthetic_result()
    res.save(tmp_path / "run")
    assert RUN_FILES <= {p.name for p in (tmp_path / "run").iterdir()}
    back = load_result(tmp_path / "run")
    assert back.config == res.config and back.stop_reason == "t_end"
    pd.testing.assert_frame_equal(back.history, res.history, check_dtype=False)
    pd.testing.assert_frame_equal(back.events, res.events, check_dtype=False)
    assert len(back.snapshots) == 2
    for a, b in zip(res.snapshots, back.snapshots):
        assert a.t == b.t and len(a.polygons) == len(b.polygons)
        for pa, pb in zip(a.polygons, b.polygons):
            np.testing.assert_array_equal(pa, pb)
        np.testing.assert_array_equal(a.boundary, b.boundary)
        np.testing.assert_array_equal(a.wet_sides, b.wet_sides)
        assert a.pore_extent == b.pore_extent
        np.testing.assert_array_equal(a.broken_count, b.broken_count)
    assert back.snapshots[0].pore_pressure is None
    np.testing.assert_array_equal(back.snapshots[1].pore_pressure, res.snapshots[1].pore_pressure)


def test_vtk_series_is_readable(tmp_path):
    _synthetic_result(3).save(tmp_path)
    root = ET.parse(tmp_path / "fracture.pvd").getroot()
    sets = root.findall("./Collection/DataSet")
    assert [float(d.get("timestep")) for d in sets] == [0.0, 1.0, 2.0]
    mesh = meshio.read(tmp_path / sets[1].get("file"))
    assert sum(len(b.data) for b in mesh.cells) == 2
    ids = np.concatenate(mesh.cell_data["polygon_id"])
    assert sorted(ids) == [0, 2]
    assert "broken_beams" in mesh.cell_data


def test_atomic_write_keeps_old_file_on_failure(tmp_path):
    target = tmp_path / "f.txt"
    atomic_write_text(target, "good")
    with pytest.raises(RuntimeError):
        with atomic_path(target) as tmp:
            tmp.write_text("half")
            raise RuntimeError("killed")
    assert target.read_text() == "good"
    assert [p.name for p in tmp_path.iterdir()] == ["f.txt"]  # no temporary left behind


# ------------------------------------------------------------------ run loop (fake core)
def _cfg(**kw):
    return hf.scenario("quick").replace(dt=0.001, **kw)


def test_run_records_on_the_grid_and_writes_the_directory(fake_core, tmp_path):
    res = hf.Simulation(_cfg()).run(out_dir=tmp_path)
    assert list(res.history.columns) == HISTORY_COLUMNS
    np.testing.assert_allclose(res.history["t"], np.arange(21) * 0.01, atol=1e-9)
    assert res.stop_reason == "t_end" and len(res.snapshots) == 5
    assert RUN_FILES | {"checkpoint.h5"} <= {p.name for p in tmp_path.iterdir()}
    back = load_result(tmp_path)
    assert len(back.history) == 21 and len(back.events) == len(res.events) > 0


def test_checkpoint_holds_core_bytes_config_and_run_state(fake_core, tmp_path):
    sim = hf.Simulation(_cfg())
    sim.run(until=0.05)
    path = sim.checkpoint(tmp_path / "ck.h5")
    with h5py.File(path) as f:
        assert f["core"].dtype == np.uint8
        assert hf.config.parse_config_text(f.attrs["config"]) == sim.config
        assert f["run/history"].attrs["n_rows"] == 6
    again = hf.Simulation.restore(path)
    np.testing.assert_array_equal(again.positions, sim.positions)
    assert again.config == sim.config


def test_resumed_run_continues_the_history(fake_core, tmp_path):
    straight = hf.Simulation(_cfg()).run()
    sim = hf.Simulation(_cfg())
    sim.run(until=0.1)
    ck = sim.checkpoint(tmp_path / "ck.h5")
    resumed = hf.Simulation.restore(ck).run()
    pd.testing.assert_frame_equal(resumed.history, straight.history)
    assert [s.t for s in resumed.snapshots] == [s.t for s in straight.snapshots]


def test_ctrl_c_writes_a_checkpoint_and_carries_the_partial_result(fake_core, tmp_path):
    fake_core["interrupt_at"] = 120
    with pytest.raises(hf.RunInterrupted) as info:
        hf.Simulation(_cfg()).run(out_dir=tmp_path)
    stop = info.value
    assert stop.checkpoint == tmp_path / "checkpoint.h5" and stop.checkpoint.is_file()
    assert 0 < len(stop.result.history) < 21
    resumed = hf.Simulation.restore(stop.checkpoint).run(out_dir=tmp_path)
    straight = hf.Simulation(_cfg()).run()
    pd.testing.assert_frame_equal(resumed.history, straight.history)
    assert len(load_result(tmp_path).history) == 21


def test_a_ctrl_c_swallowed_by_a_callback_still_stops_the_run(fake_core, tmp_path, monkeypatch):
    """Python's KeyboardInterrupt is lost when the SIGINT handler runs inside a weakref
    callback ("Exception ignored in ..."): the run loop remembers the signal and stops anyway,
    and the lost exception's report is not printed (the user sees the one-line message only)."""
    import signal
    import weakref

    from conftest import FakeSimulation

    step = FakeSimulation.step

    class Garbage:
        pass

    refs = []

    def step_with_a_lost_interrupt(self, n, until=None):
        done = step(self, n, until)
        if self._steps >= 120 and not getattr(self, "_signalled", False):
            self._signalled = True
            # What the interpreter does when the handler runs in a GC callback: the raise inside
            # the weakref's callback goes to sys.unraisablehook, not to the run loop.
            garbage = Garbage()
            refs.append(weakref.ref(garbage, lambda _: signal.getsignal(signal.SIGINT)(signal.SIGINT, None)))
            del garbage
        return done

    monkeypatch.setattr(FakeSimulation, "step", step_with_a_lost_interrupt)
    # The run takes over SIGINT only from Python's default handler; start from it whatever an
    # earlier test in this process left (seen once in the full suite, not reproduced alone).
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    try:
        reported = []  # what would be printed as "Exception ignored in ..."
        monkeypatch.setattr(sys, "unraisablehook", reported.append)
        with pytest.raises(hf.RunInterrupted) as info:
            hf.Simulation(_cfg()).run(out_dir=tmp_path)
        assert info.value.checkpoint.is_file() and len(info.value.result.history) < 21
        assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # restored
        assert sys.unraisablehook == reported.append  # restored
        assert refs and not reported
    finally:
        signal.signal(signal.SIGINT, previous)


def test_divergence_keeps_the_last_good_checkpoint(fake_core, tmp_path):
    fake_core["fail_at"] = 150  # checkpoints every 0.1 s: the one at t = 0.1 (step 103) is good
    with pytest.raises(RuntimeError, match=r"diverged at step 150.*last good checkpoint: .*checkpoint\.h5") as info:
        hf.Simulation(_cfg()).run(out_dir=tmp_path)
    good = hf.Simulation.restore(tmp_path / "checkpoint.h5")
    assert good.step_count < 150 and good.time == pytest.approx(0.1)
    assert info.value.checkpoint == tmp_path / "checkpoint.h5"
    assert len(load_result(tmp_path).history) == len(info.value.result.history) > 0


def test_core_value_error_becomes_config_error(fake_core):
    with pytest.raises(hf.ConfigError, match="^dt:"):
        hf.Simulation(_cfg().model_copy(update={"dt": -1.0}))


# ------------------------------------------------------------------ compiled core
def _real_cfg():
    return hf.scenario("quick").replace(t_end=None, stop_at_breakthrough=False)


def test_restart_identity_bitwise(real_core, tmp_path):
    n = 400  # quick settles for 0.05 s = 500 steps: the second half runs the fluid phase
    straight = hf.Simulation(_real_cfg())
    straight.step(2 * n)
    first = hf.Simulation(_real_cfg())
    first.step(n)
    ck = first.checkpoint(tmp_path / "ck.h5")
    second = hf.Simulation.restore(ck)
    second.step(n)
    assert second.step_count == straight.step_count
    assert np.array_equal(second.positions, straight.positions)
    assert np.array_equal(second.velocities, straight.velocities)
    assert second.pressure == straight.pressure and second.n_broken == straight.n_broken


def test_real_run_round_trip(real_core, tmp_path):
    res = hf.Simulation(hf.scenario("quick")).run(out_dir=tmp_path / "run")
    assert res.stop_reason is not None
    back = load_result(tmp_path / "run")
    pd.testing.assert_frame_equal(back.history, res.history, check_dtype=False)
    assert len(back.snapshots) == len(res.snapshots) > 0
    assert os.path.isfile(tmp_path / "run" / "checkpoint.h5")


def test_real_divergence_names_the_last_good_checkpoint(real_core, tmp_path):
    cfg = table_i(hf.scenario("quick")).replace(dt=2e-3, force_dt=True, checkpoint_every=2e-3, t_end=1.0)
    with pytest.raises(real_core.SimulationError, match=r"diverged.*last good checkpoint") as info:
        hf.Simulation(cfg).run(out_dir=tmp_path)
    good = hf.Simulation.restore(info.value.checkpoint)
    assert np.isfinite(good.positions).all()


# ------------------------------------------------------------------ core wrappers
def test_geometry_wrappers(real_core):
    tess = hf.geometry.tessellate(6, 5, 2.0, seed=3)
    sites, cells = tess
    assert sites.shape == (30, 2) and len(cells) == 30
    assert tess.areas.sum() == pytest.approx(12.0 * 10.0, rel=1e-9)
    a = np.array([[0.0, 0.0], [2.0, 0.0], [2.0, 2.0], [0.0, 2.0]])
    ov = hf.geometry.overlap(a, a + [1.5, 0.0])
    assert ov.area == pytest.approx(1.0) and abs(abs(ov.normal[0]) - 1.0) < 1e-9
    assert hf.geometry.overlap(a, a + [5.0, 0.0]) is None


def test_leakoff_and_calibrate_wrappers(real_core):
    square = np.array([[45.0, 45.0], [55.0, 45.0], [55.0, 55.0], [45.0, 55.0]])
    sol = hf.leakoff.conductance(square, (0.0, 0.0, 100.0, 100.0), 1.0)
    assert sol.conductance > 0 and sol.field.shape == sol.mask.shape and sol.mask.any()
    assert sol.outer_flux == pytest.approx(sol.conductance, rel=0.05)
    c = hf.calibrate.damping_for_restitution(0.8, 0.002)
    assert hf.calibrate.restitution(c, 0.002) == pytest.approx(0.8, abs=1e-3)


