"""The sealed well's wall (`well_wall = "sealed"`, docs/MODEL.md §9): a cased or mud-caked well
loses nothing through its own wall; only the faces that breaking (or a cut) opened leak.

The solver's seal is checked against an independent relaxation, for conservation and with the
transient problem in the Rust tests (`fluid/leakoff/tests_sealed.rs`); here: the coupling to a
run, for the steady and the transient leak-off, across a checkpoint, and the bad value.
"""
import numpy as np
import pytest

import hydrofrac as hf

P0, P_RES = 20e6, 6.9e6


def _hole_run(**over):
    """A 12x12 rock with a pressurised hole that cannot break (constant pressure p0)."""
    cfg = hf.Config().replace(nx=12, ny=12, cell=4.8, fluid_model="constant", p0=P0, leakoff=True,
                              leakoff_spacing=1.0, leakoff_every=50, reservoir_pressure=P_RES,
                              threshold_tensile=1.0, threshold_shear=1.0, threshold_angle=1.0, **over)
    return hf.Simulation(cfg)


@pytest.mark.parametrize("storage", [0.0, 1e-10])
def test_a_sealed_well_without_a_crack_loses_nothing(storage):
    transient = dict(pore_storage=storage, pore_time_step=5e-3) if storage else {}
    sealed = _hole_run(well_wall="sealed", **transient)
    open_ = _hole_run(**transient)
    for sim in (sealed, open_):
        sim.step(200)
    assert sealed.q_lost == 0.0 and sealed._sim.lost_volume == 0.0
    assert open_.q_lost > 0.0
    # No fluid entered the rock: every node is at the reservoir pressure, except the well and
    # its sealed wall, which report the well's pressure.
    field = np.asarray(sealed.pore_pressure()[0])
    at_well = field == P0
    assert np.allclose(field[~at_well], P_RES, rtol=0, atol=1e-6)
    assert at_well.sum() > np.asarray(open_.pore_pressure()[0] == P0).sum()


@pytest.mark.parametrize("storage", [0.0, 1e-10])
def test_a_crack_from_a_sealed_well_leaks_less_than_from_an_open_one(storage):
    transient = dict(pore_storage=storage, pore_time_step=5e-3) if storage else {}
    rates = {}
    for wall in ("sealed", "open"):
        sim = _hole_run(well_wall=wall, **transient)
        sim.step(10)
        c = 0.5 * 12 * 4.8
        assert sim.cut(c, c, c + 20.0, c + 3.0) > 0
        sim.step(200)
        rates[wall] = sim.q_lost
    # The crack's faces leak; the well's own wall does not.
    assert 0.0 < rates["sealed"] < rates["open"]


def test_a_sealed_well_survives_a_checkpoint():
    sim = _hole_run(well_wall="sealed", pore_storage=1e-10, pore_time_step=5e-3)
    sim.step(10)
    c = 0.5 * 12 * 4.8
    sim.cut(c, c, c + 20.0, c + 3.0)
    sim._sim.step(230)
    back = hf._core.Simulation.from_checkpoint_bytes(bytes(sim._sim.checkpoint_bytes()))
    sim._sim.step(270)
    back.step(270)
    assert back.q_lost == sim._sim.q_lost and back.lost_volume == sim._sim.lost_volume
    assert np.array_equal(np.asarray(back.pore_pressure()[0]), np.asarray(sim._sim.pore_pressure()[0]))


def test_a_bad_well_wall_names_the_field():
    with pytest.raises(hf.ConfigError) as err:
        hf.Config().replace(well_wall="cased")
    assert "well_wall" in str(err.value) and "open" in str(err.value) and "\n" not in str(err.value)
