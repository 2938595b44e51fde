"""Quasi-static loading: what a user records or where a run call ends cannot change the result.

The quasi-static clock lands on the multiples of ``quasi_static_sync_every`` and on ``t_end``
alone (docs/MODEL.md §11); records, snapshots and the ``until`` of a run call are taken at the
first step at or after their time. The run is fig11-cal scaled down (6x6, the injection and its
fatigue 50x faster): the clock speeds up during the ramp and 12 beams break after it, so the breaking (the
part most sensitive to the step sequence) is compared too.
"""
import numpy as np
import pytest

import hydrofrac as hf
from conftest import faster_injection


def _final(sim: hf.Simulation) -> tuple:
    core = sim._sim
    return (core.time, core.step_count, core.pressure, core.n_broken, core.positions.tobytes(),
            core.velocities.tobytes())


def _config(**over) -> hf.Config:
    # The landings do not depend on the clock's force tolerance: 1e-3 (fig11-cal's until the
    # whole sides' outline, 3e-4 now) keeps the module's many runs at a fraction of the steps.
    return faster_injection(50, nx=6, ny=6, t_end=24.0, leakoff_spacing=2.0, quasi_static_sync_every=0.1,
                            quasi_static_force_tolerance=1e-3, record_every=0.1, **over)


@pytest.fixture(scope="module")
def reference() -> tuple[hf.Simulation, hf.Result]:
    """Recorded every 0.1 s, the same as its sync interval."""
    sim = hf.Simulation(_config())
    res = sim.run(snapshot_every=None, checkpoint_every=None)
    return sim, res


def test_the_reference_breaks_and_records_on_its_landings(reference):
    sim, res = reference
    cfg = sim.config
    assert cfg.loading == "quasi_static" and cfg.record_every == cfg.quasi_static_sync_every
    assert sim.n_broken >= 5
    # The clock did speed up: far fewer steps than 24 s / dt.
    assert sim._sim.step_count < 0.5 * cfg.t_end / cfg.dt
    t = res.history["t"].to_numpy()
    ticks = t / cfg.quasi_static_sync_every
    assert np.allclose(ticks, np.round(ticks), rtol=0, atol=1e-9)
    assert t[-1] == pytest.approx(cfg.t_end, abs=1e-12)


def test_odd_record_and_snapshot_intervals_change_no_bit(reference):
    sim, _ = reference
    odd = hf.Simulation(_config())
    res = odd.run(record_every=0.013, snapshot_every=0.037, checkpoint_every=None)
    assert _final(odd) == _final(sim)
    # The rows are taken at the first step at or after each 0.013 s, not on it.
    t = res.history["t"].to_numpy()
    assert len(t) > 10 and np.all(np.diff(t) > 0)
    assert not np.allclose(t / 0.013, np.round(t / 0.013), rtol=0, atol=1e-9)


def test_a_run_stopped_and_continued_at_odd_times_changes_no_bit(reference):
    sim, _ = reference
    split = hf.Simulation(_config())
    for until in (3.17, 10.493, 20.0001, None):
        split.run(until=until, snapshot_every=None, checkpoint_every=None)
    assert _final(split) == _final(sim)


def test_the_sync_interval_is_a_parameter_of_the_run(reference):
    """A sync interval below the clock's longest step (1000 dt = 0.1 s) makes the clock land
    more often, in more steps: another step sequence (the key is not ignored). (Coarser than the
    reference's 0.1 s it may change nothing: the clock's steps of 0.1 s land on its multiples.)"""
    sim, _ = reference
    fine = hf.Simulation(_config().replace(quasi_static_sync_every=0.03))
    fine.run(snapshot_every=None, checkpoint_every=None)
    assert fine._sim.step_count > sim._sim.step_count
    assert fine._sim.time == pytest.approx(sim.config.t_end, abs=1e-12)


def test_bad_sync_interval_names_the_field():
    with pytest.raises(hf.ConfigError, match=r"^quasi_static_sync_every: "):
        hf.scenario("quick").replace(quasi_static_sync_every=0.0)


@pytest.mark.parametrize("p0, breaks", [(34e6, False), (47e6, True)])
def test_column_law_mechanics_are_the_dynamic_ones_step_for_step(p0, breaks):
    """Under the column law (Eq. 9) the pressure depends on the opened volume alone, so the
    fluid time drives nothing but the stop rules and the records: a quasi-static run is the
    dynamic run step for step, its clock only runs ahead while the rock is quiet (docs/MODEL.md
    §11). fig7-cal at 12x12: from 34 MPa nothing breaks and the clock runs ~4x ahead; from 47 MPa
    the crack breaks through. (At 30x30, where it arrests, both loadings break the same beams in
    the same steps: docs/PERFORMANCE.md.)"""
    # The column law as written (no pump: at 34 MPa the pump would start instead of the stop).
    cfg = hf.scenario("fig7-cal").replace(nx=12, ny=12, seed=1, p0=p0, equilibrium_window=2.0, vtk=False,
                                          column_pump_rate=0.0)
    quasi = hf.Simulation(cfg)
    res = quasi.run(snapshot_every=None, checkpoint_every=None)
    steps = quasi._sim.step_count
    assert res.stop_reason == ("breakthrough" if breaks else "equilibrium")
    assert (quasi.n_broken > 10) == breaks
    dynamic = hf.Simulation(cfg.replace(loading="dynamic", stop_at_equilibrium=False, t_end=1e9))
    dynamic._sim.step(steps)
    assert dynamic._sim.step_count == steps
    if not breaks:  # the clock ran ahead of the mechanical time
        assert quasi._sim.time > 3 * dynamic._sim.time
    assert _final(quasi)[1:] == _final(dynamic)[1:]  # steps, pressure, breaks, positions, velocities


def test_the_quasi_static_equilibrium_waits_for_the_creep_to_end():
    """In quasi-static loading the equilibrium window is fluid time, which the clock runs up to
    1000x ahead of the mechanics; the settled, confined rock of Figs. 8-9 is still creeping
    then, and the rule also waits for the largest beam criticality to be steady (docs/MODEL.md
    §11). fig8b-cal at 16x16 from 95 MPa (4 beams break, the crack does not leave the hole): 20,000
    more steps after the stop break nothing and move the criticality by less than the tolerance
    (measured 3e-4; with pressure and breaks alone the rule stopped 6,300 steps earlier, 7.3e-3
    below the relaxed value)."""
    # The rule itself, so the column is not pumped when it fires (docs/MODEL.md §9a).
    cfg = hf.scenario("fig8b-cal").replace(nx=16, ny=16, seed=1, p0=95e6, vtk=False, column_pump_rate=0.0)
    sim = hf.Simulation(cfg)
    res = sim.run(snapshot_every=None, checkpoint_every=None)
    assert res.stop_reason == "equilibrium"
    at_stop, broken = sim._sim.rest_measures()["criticality"], sim.n_broken
    assert 0.5 < at_stop < 1.0
    sim.update_config(stop_at_equilibrium=False, t_end=1e9)
    assert sim._sim.step(20000) == 20000
    assert sim.n_broken == broken
    assert abs(sim._sim.rest_measures()["criticality"] - at_stop) < cfg.equilibrium_tolerance
