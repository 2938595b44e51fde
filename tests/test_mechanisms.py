"""The mechanisms beyond the paper's literal model: per-beam threshold distributions, bonds
formed in the settled packing, and the quasi-static fluid clock (docs/MODEL.md §2a, §3, §11)."""
from __future__ import annotations

import math

import numpy as np
import pytest
from scipy import stats

import hydrofrac as hf
from conftest import table_i


def _rock(**over) -> hf.Config:
    base = dict(nx=20, ny=20, fluid_model="none", t_end=0.01)
    base.update(over)
    return hf.scenario("quick").replace(**base)


# ------------------------------------------------------------------ threshold distributions
def _factors(**over) -> np.ndarray:
    return np.asarray(hf.Simulation(_rock(**over))._sim.beams()["threshold_factor"])


def test_uniform_distribution_is_the_paper_every_factor_one():
    f = _factors()
    assert len(f) > 1000 and np.all(f == 1.0)


@pytest.mark.parametrize("r", [-0.7, -0.4, 1.5])
def test_power_law_factors_follow_their_cdf(r):
    f = _factors(threshold_distribution="power_law", threshold_exponent=r)
    assert np.all((f > 0) & (f <= 1))
    # Exact CDF of the density (r + 1) f^r on (0, 1]: F(f) = f^(r + 1).
    ks = stats.kstest(f, lambda x: np.clip(x, 0, 1) ** (r + 1))
    assert ks.pvalue > 1e-3, ks
    # The mean (r + 1) / (r + 2) to three standard errors.
    mean, var = (r + 1) / (r + 2), (r + 1) / (r + 3) - ((r + 1) / (r + 2)) ** 2
    assert abs(f.mean() - mean) < 3 * math.sqrt(var / len(f))


def test_weibull_factors_follow_their_cdf():
    m = 2.5
    f = _factors(threshold_distribution="weibull", threshold_weibull_modulus=m)
    ks = stats.kstest(f, lambda x: 1 - np.exp(-np.clip(x, 0, None) ** m))
    assert ks.pvalue > 1e-3, ks


def test_factors_are_seeded_and_reproducible():
    a = _factors(threshold_distribution="weibull")
    assert np.array_equal(a, _factors(threshold_distribution="weibull"))
    # threshold_seed apart from the rock's seed changes the factors, not the rock.
    b = _factors(threshold_distribution="weibull", threshold_seed=99)
    assert not np.array_equal(a, b)
    rock_a = hf.Simulation(_rock(threshold_distribution="weibull")).positions
    rock_b = hf.Simulation(_rock(threshold_distribution="weibull", threshold_seed=99)).positions
    assert np.array_equal(rock_a, rock_b)


def test_bad_distribution_values_name_the_field():
    with pytest.raises(ValueError, match="threshold_distribution"):
        _rock(threshold_distribution="gauss")
    with pytest.raises(ValueError, match="threshold_exponent"):
        _rock(threshold_distribution="power_law", threshold_exponent=-1.0)
    with pytest.raises(ValueError, match="threshold_distribution"):
        hf._core.Simulation({**_rock().core_params(), "threshold_distribution": "gauss"})


def test_weak_beams_break_first_under_the_same_load():
    """With a power law, the beams that break under a pressurised hole are the weak ones: their
    mean factor is well below the mean over all beams (the load does not know the factors)."""
    cfg = table_i(hf.scenario("quick")).replace(nx=12, ny=12, fluid_model="constant", p0=47e6,
                                       threshold_tensile=2e-3, threshold_shear=2e-3, threshold_angle=2e-3,
                                       threshold_distribution="power_law", threshold_exponent=1.0,
                                       t_end=0.02, stop_at_breakthrough=True)
    sim = hf.Simulation(cfg)
    sim.run(record_every=0.01, snapshot_every=None, checkpoint_every=None)
    b = sim._sim.beams()
    broken = ~b["intact"] & ~b["removed"]
    assert broken.sum() >= 5
    f = b["threshold_factor"]
    assert f[broken].mean() < f[~b["removed"]].mean() - 0.1


# ------------------------------------------------------------------ bonds formed when settled
def _stressed(bond_rest_state: str, **over) -> hf.Simulation:
    cfg = hf.scenario("fig8c").replace(
        nx=10, ny=10, bond_rest_state=bond_rest_state, stress_ramp_time=0.05, settle_max_time=0.3,
        threshold_tensile=2e-3, threshold_shear=2e-3, threshold_angle=2e-3, p0=0.0, t_end=0.001, **over)
    sim = hf.Simulation(cfg)
    while sim.phase == "settling":
        sim._sim.step(100_000, until=0.0)
    return sim


def test_settled_bonds_carry_no_tectonic_load_and_survive_settling():
    faithful = _stressed("tessellation")
    cemented = _stressed("settled")
    # The faithful rock's beams carry sigma_x = 3 sigma_y: low thresholds crush it while settling.
    assert faithful.n_broken > 20
    # Bonds formed in the settled packing: nothing broke, and at t = 0 they hold no energy
    # while the contacts carry the whole load.
    assert cemented.n_broken == 0
    assert cemented._sim.beam_energy == 0.0
    assert cemented._sim.elastic_energy > 1e3
    # Their rest lengths are the settled (compressed) centroid distances, shorter than built.
    built = hf.Simulation(cemented.config)._sim.beams()["rest_length"]
    settled = cemented._sim.beams()["rest_length"]
    assert np.median(settled / built) < 1.0


def test_settled_bonds_survive_a_checkpoint():
    sim = _stressed("settled")
    data = bytes(sim._sim.checkpoint_bytes())
    back = hf._core.Simulation.from_checkpoint_bytes(data)
    assert np.array_equal(back.beams()["rest_length"], sim._sim.beams()["rest_length"])
    sim._sim.step(50)
    back.step(50)
    assert np.array_equal(back.positions, sim._sim.positions)


# ------------------------------------------------------------------ quasi-static fluid clock
def _ramp(loading: str, **over) -> hf.Simulation:
    """An unbreakable stress-free rock under an injection ramp: nothing happens but the load.
    Damped near critically (as the calibrated rock), so that the rock follows the load."""
    cfg = table_i(hf.scenario("quick")).replace(nx=8, ny=8, fluid_model="injection", injection_rate=0.0069, damping=5e6,
                                       threshold_tensile=1.0, threshold_shear=1.0, threshold_angle=1.0,
                                       loading=loading, t_end=20.0, quasi_static_sync_every=0.05, **over)
    sim = hf.Simulation(cfg)
    sim.run(record_every=1.0, snapshot_every=None, checkpoint_every=None)
    return sim


def test_quasi_static_follows_the_dynamic_ramp_in_far_fewer_steps():
    dyn = _ramp("dynamic").result().history
    qs_sim = _ramp("quasi_static")
    qs = qs_sim.result().history
    # Records land on the same fluid times (the clock lands every 0.05 s, the records are every 1 s).
    assert np.array_equal(dyn["t"].to_numpy(), qs["t"].to_numpy())
    # Eq. (14) with the rock at rest: p = rho_f g (q t - V) / S in both, to 1e-3 of p.
    assert np.allclose(qs["p"], dyn["p"], rtol=1e-3, atol=1e3)
    # The opening follows the load with a lag bounded by the force tolerance (5e-3 of the load
    # scale) times 1 / MIN_CRITICALITY = 10: this rock never nears a threshold, so the clock may
    # let it lag more than one about to break (docs/MODEL.md §11). Measured 9 % of the final
    # opening here (3 % with the unweighted tolerance); asserted within 12 % at every record.
    assert np.allclose(qs["V"], dyn["V"], rtol=0, atol=0.12 * dyn["V"].max())
    # The point of it: 20 s of fluid time in a small fraction of the steps.
    assert qs_sim._sim.step_count < 0.05 * dyn["step"].iloc[-1]


def test_quasi_static_is_deterministic_across_a_restart():
    cfg = table_i(hf.scenario("quick")).replace(nx=8, ny=8, fluid_model="injection", loading="quasi_static",
                                       threshold_tensile=1.0, threshold_shear=1.0, threshold_angle=1.0,
                                       t_end=5.0)
    a = hf.Simulation(cfg)
    a._sim.step(10**6, until=2.0)
    data = bytes(a._sim.checkpoint_bytes())
    b = hf._core.Simulation.from_checkpoint_bytes(data)
    for core in (a._sim, b):
        core.step(10**6, until=5.0)
    assert a._sim.time == b.time == 5.0
    assert a._sim.step_count == b.step_count
    assert np.array_equal(a._sim.positions, b.positions)


def test_profile_table_lists_every_stage_in_step_order():
    from hydrofrac.cli import profile_table

    sim = hf.Simulation(hf.scenario("quick").replace(t_end=0.05))
    sim.run(record_every=0.01, snapshot_every=None, checkpoint_every=None)
    table = profile_table(sim).splitlines()
    names = [line.split()[0] for line in table[2:-1]]
    assert names == list(sim._sim.stage_times().keys())
    assert names[:2] == ["drift", "neighbors"] and names[-1] == "stop_rules"
    seconds = [float(line.split()[1]) for line in table[2:-1]]
    assert all(s >= 0 for s in seconds) and sum(seconds) > 0
    # Printed to 1 ms: the rounded rows and the rounded total differ by at most half a ms each.
    assert float(table[-1].split()[1]) == pytest.approx(sum(seconds), abs=5e-4 * (len(seconds) + 1))


def test_leakoff_factorizations_are_counted_and_a_new_fluid_cell_costs_one():
    from hydrofrac.cli import profile_table

    cfg = hf.scenario("fig11-cal").replace(nx=10, ny=10, loading="dynamic", t_end=0.05)
    sim = hf.Simulation(cfg)
    core = sim._sim
    core.step(20)
    first = core.leakoff_factorizations  # 0: the sealed well has no open fluid node yet
    core.step(20)
    assert core.leakoff_factorizations == first  # nothing broke: the factor is kept
    x0, y0, x1, y1 = core.domain
    assert core.cut(0.5 * (x0 + x1), 0.5 * (y0 + y1), 0.5 * (x0 + x1) + 10.0, 0.5 * (y0 + y1) + 0.3) > 0
    core.step(1)
    assert core.leakoff_factorizations == first + 1
    assert profile_table(sim).splitlines()[-1] == f"  leak-off factorizations: {first + 1}"
    no_leakoff = hf.Simulation(hf.scenario("quick").replace(t_end=0.01))._sim
    assert no_leakoff.leakoff_factorizations == 0


def test_force_stages_report_their_energies_by_name():
    """The force stages (beams, overlaps, border elements, fluid pressure) each keep their own
    energy; the read-outs are their sums."""
    sim = hf.Simulation(hf.scenario("fig8c-cal").replace(nx=6, ny=6))
    sim.step(3000)
    energies = sim.stage_energies()
    assert list(energies) == ["beam_forces", "overlap_contacts", "border_elements", "fluid_pressure"]
    assert energies["border_elements"] > 0 and energies["overlap_contacts"] > 0  # confined rock
    assert energies["fluid_pressure"] == 0.0
    assert energies["beam_forces"] == sim.beam_energy
    assert sum(energies.values()) == pytest.approx(sim.elastic_energy, rel=1e-12)
    times = list(sim.stage_times())
    assert times[2:6] == list(energies) and times[6] == "kick"
