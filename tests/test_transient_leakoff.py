"""Transient leak-off (`pore_storage > 0`): the compressible form of Eq. (10), docs/MODEL.md §9.

The solver itself is checked against the 1-D diffusion solution, its storage balance and the
steady limit in the Rust tests (`fluid/leakoff/tests_transient.rs`); here: the coupling to a
run — the loss from a fixed hole decays towards the steady rate, the state survives a
checkpoint, and bad values name the field.
"""
import numpy as np
import pytest

import hydrofrac as hf

P0, P_RES, H = 20e6, 6.9e6, 2.0


def _hole_run(**over):
    """A 10x10 rock with a pressurised hole that cannot break (constant pressure p0)."""
    cfg = hf.Config().replace(nx=10, ny=10, cell=4.8, fluid_model="constant", p0=P0, leakoff=True,
                              leakoff_spacing=H, leakoff_every=50, reservoir_pressure=P_RES,
                              threshold_tensile=1.0, threshold_shear=1.0, threshold_angle=1.0, **over)
    return hf.Simulation(cfg)


def test_the_loss_from_a_fixed_hole_decays_to_the_steady_rate():
    steady = _hole_run()
    steady.step(60)
    # Storage 1e-10 1/Pa with k = 5 mD: D = k / (mu S) = 0.049 m^2/s, so the 48 m rock reaches
    # its steady state only after ~ (24 m)^2 / D ~ 1e4 s. Pore steps of 5 ms = 50 steps of dt
    # (0.1 ms), two per 100 steps.
    transient = _hole_run(pore_storage=1e-10, pore_time_step=5e-3)
    rates = []
    for _ in range(8):
        transient.step(100)
        rates.append(transient.q_lost)
    assert transient.pressure == pytest.approx(P0)
    # Fresh rock next to the hole takes more than the steady rate, less and less as it fills.
    assert all(r > steady.q_lost for r in rates)
    assert all(b < a for a, b in zip(rates, rates[1:]))
    field, _ = transient.pore_pressure()
    field = np.asarray(field)
    assert np.all(field >= P_RES - 1e-6 * P0) and np.all(field <= P0 * (1 + 1e-9))
    assert np.allclose(np.r_[field[0], field[-1], field[:, 0], field[:, -1]], P_RES, rtol=0, atol=1e-6)


def test_the_transient_field_relaxes_to_the_steady_one_over_long_pore_steps():
    steady = _hole_run()
    steady.step(60)
    # Pore steps of one dt (0.1 ms), but a storage so small that h^2 / D = 8e-11 s: each step is
    # ~1e6 relaxation times of a grid cell, so the field is the steady one after the first.
    transient = _hole_run(pore_storage=1e-22, pore_time_step=1e-9)
    transient.step(60)
    assert transient.q_lost == pytest.approx(steady.q_lost, rel=1e-6)
    a, _ = transient.pore_pressure()
    b, _ = steady.pore_pressure()
    assert np.max(np.abs(np.asarray(a) - np.asarray(b))) < 1e-6 * P0


def test_transient_leakoff_survives_a_checkpoint():
    sim = _hole_run(pore_storage=1e-10, pore_time_step=5e-3)
    sim._sim.step(230)  # mid pore step (50 ticks each): 30 ticks pending
    back = hf._core.Simulation.from_checkpoint_bytes(bytes(sim._sim.checkpoint_bytes()))
    sim._sim.step(270)
    back.step(270)
    assert back.q_lost == sim._sim.q_lost and back.lost_volume == sim._sim.lost_volume
    assert np.array_equal(np.asarray(back.pore_pressure()[0]), np.asarray(sim._sim.pore_pressure()[0]))
    assert np.array_equal(back.positions, sim._sim.positions)


@pytest.mark.parametrize("key,value", [("pore_storage", -1e-10), ("pore_storage", float("nan")),
                                       ("pore_time_step", 0.0), ("pore_time_step", float("inf"))])
def test_bad_pore_values_name_the_field(key, value):
    with pytest.raises(hf.ConfigError) as err:
        hf.Config().replace(**{key: value})
    assert key in str(err.value) and "\n" not in str(err.value)
