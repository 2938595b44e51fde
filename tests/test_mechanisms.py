"""The mechanisms beyond the paper's literal model: per-beam threshold distributions, static
fatigue, bonds formed in the settled packing, and the quasi-static fluid clock (docs/MODEL.md
§2a, §3, §3a, §11)."""
from __future__ import annotations

import functools
import math

import numpy as np
import pytest
from scipy import stats

import hydrofrac as hf
from conftest import faster_injection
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


def test_core_takes_threshold_seed_none_as_the_rocks_seed():
    """The core's schema marks threshold_seed optional: None means the rock's seed, exactly as
    leaving the key out does (whichever order the keys come in)."""
    params = _rock(threshold_distribution="weibull", seed=7).core_params()
    assert "threshold_seed" not in params
    omitted = hf._core.Simulation(params).beams()["threshold_factor"]
    for ordered in ({"threshold_seed": None, **params}, {**params, "threshold_seed": None}):
        assert np.array_equal(hf._core.Simulation(ordered).beams()["threshold_factor"], omitted)
    given = hf._core.Simulation({**params, "threshold_seed": 7}).beams()["threshold_factor"]
    assert np.array_equal(given, omitted)
    assert not np.array_equal(hf._core.Simulation({**params, "threshold_seed": 8}).beams()["threshold_factor"], omitted)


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


# ------------------------------------------------------------------ static fatigue
def _held_hole(**over) -> hf.Config:
    """An 8x8 rock of Table I's stiffness with a hole held at 16 MPa, thresholds 1e-3: at rest its
    most critical beam sits at ~0.77 of Eq. (4), so nothing breaks without fatigue."""
    held = dict(nx=8, ny=8, fluid_model="constant", p0=16e6, damping=5e6, threshold_tensile=1e-3,
                threshold_shear=1e-3, threshold_angle=1e-3, loading="quasi_static", quasi_static_sync_every=0.05)
    return table_i(hf.scenario("quick")).replace(**{**held, **over})


def _largest_criticality(sim: hf.Simulation) -> float:
    """Eq. (4)'s largest strain over its threshold among the intact beams, from the beams' strains."""
    cfg, b = sim.config, sim._sim.beams()
    ratios = np.maximum.reduce([b["strain_tensile"] / cfg.threshold_tensile, b["strain_shear"] / cfg.threshold_shear,
                                b["end_rotation"] / cfg.threshold_angle]) / b["threshold_factor"]
    return float(ratios[b["intact"] & ~b["removed"]].max())


@functools.lru_cache(maxsize=None)
def _held_criticality() -> float:
    """The held hole's largest criticality at rest (t = 1 s), without fatigue."""
    calm = hf.Simulation(_held_hole(t_end=1.0))
    calm._sim.step(10**6, until=1.0)
    return _largest_criticality(calm)


def _fatigue(charles_time: float, n: float = 30.0) -> dict:
    """Fatigue keys under which the held hole's most critical beam breaks after `charles_time` s."""
    return dict(fatigue_time=charles_time * _held_criticality()**n, fatigue_exponent=n, fatigue_onset=0.5)


def test_static_fatigue_breaks_a_held_beam_after_the_charles_time():
    """Held below Eq. (4), a beam at criticality c breaks by fatigue after tau0 c^-n (Charles' law,
    docs/MODEL.md §3a): the first break of the held hole comes at the time predicted from the
    criticality measured at rest without fatigue, for two tau0 (the load's rise at t = 0, when
    the beams accumulate less, makes it a little later)."""
    calm = hf.Simulation(_held_hole(t_end=6.0))
    calm._sim.step(10**6, until=1.0)
    c = _largest_criticality(calm)
    assert 0.6 < c < 0.95
    calm.run(snapshot_every=None, checkpoint_every=None)
    assert calm.n_broken == 0, "the held rock breaks without fatigue"
    n = 30.0
    for charles_time in (2.0, 4.0):
        sim = hf.Simulation(_held_hole(t_end=charles_time + 1.0, fatigue_time=charles_time * c**n,
                                       fatigue_exponent=n, fatigue_onset=0.5))
        res = sim.run(record_every=0.1, snapshot_every=None, checkpoint_every=None)
        first = float(res.events["time"].min())
        assert charles_time <= first < 1.05 * charles_time, (charles_time, first)
        damage = sim._sim.beams()["fatigue_damage"]
        assert damage.max() >= 1.0 and np.all(damage >= 0.0)
    assert np.all(calm._sim.beams()["fatigue_damage"] == 0.0)


def test_equilibrium_waits_for_a_fatigue_break_due_before_the_end():
    """With fatigue a steady window is no equilibrium while a fatigue break falls due before
    t_end (docs/MODEL.md §3a): the held hole, whose pressure never changes, stops by the
    equilibrium rule after one window without fatigue, only after its first fatigue break with
    a Charles time inside the run, and after one window again when that time lies past t_end."""
    charles_time = 3.0
    fatigue = _fatigue(charles_time)
    steady = dict(stop_at_equilibrium=True, equilibrium_window=0.5, record_every=0.1)

    def run(**over):
        sim = hf.Simulation(_held_hole(**steady, **over))
        res = sim.run(snapshot_every=None, checkpoint_every=None)
        return sim, res

    plain, _ = run(t_end=10.0)
    assert plain.stop_reason == "equilibrium" and plain.time < 1.0 and plain.n_broken == 0
    creeping, res = run(t_end=10.0, **fatigue)
    first = float(res.events["time"].min())
    assert charles_time <= first < 1.05 * charles_time
    # Not stopped by the equilibrium rule: the crack the break starts runs to this small rock's edge.
    assert creeping.stop_reason == "breakthrough" and creeping.time > first
    # Due only after the end: nothing to wait for.
    short, _ = run(t_end=0.8 * charles_time, **fatigue)
    assert short.stop_reason == "equilibrium" and short.time < 1.0 and short.n_broken == 0


def test_the_column_pump_waits_for_a_fatigue_break_due():
    """The column pump starts on the equilibrium rule (docs/MODEL.md §9a), so it too waits for a
    fatigue break due in the run: the held hole as a column pumps after one window without
    fatigue, and with a Charles time inside the run breaks by fatigue before any pumping."""
    charles_time = 3.0
    column = dict(fluid_model="column", column_pump_rate=1e-4, stop_at_equilibrium=True, equilibrium_window=0.5,
                  record_every=0.1, t_end=10.0)
    plain = hf.Simulation(_held_hole(**column))
    plain.run(snapshot_every=None, checkpoint_every=None)
    assert plain.pump_start_time is not None and plain.pump_start_time < 1.0
    creeping = hf.Simulation(_held_hole(**column, **_fatigue(charles_time)))
    res = creeping.run(snapshot_every=None, checkpoint_every=None)
    # The column's pressure sags a little as the hole opens: the break comes near, not at, 3 s.
    first = float(res.events["time"].min())
    assert charles_time <= first < 1.2 * charles_time
    assert creeping.pump_start_time is None or creeping.pump_start_time > first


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


def _settle(n: int, **over) -> tuple[np.ndarray, np.ndarray, hf.Simulation]:
    """The bond-free packing of fig8c-cal's rock (frictional unless `over` says otherwise) settled under its border elements, no fluid:
    (centre offsets of the polygons as built, their displacements, the simulation)."""
    cfg = hf.scenario("fig8c-cal").replace(nx=n, ny=n, fluid_model="none", column_pump_rate=0.0, t_end=0.01, **over)
    sim = hf.Simulation(cfg)
    built = np.asarray(sim.positions)[:, :2].copy()
    while sim.phase == "settling":
        sim.step(100)
    return built - 0.5 * n * cfg.cell, np.asarray(sim.positions)[:, :2] - built, sim


def _strain(offset: np.ndarray, displacement: np.ndarray, half_width: float) -> np.ndarray:
    """(exx, eyy): least-squares displacement gradient of the polygons within half_width of the centre."""
    near = np.abs(offset).max(axis=1) < half_width
    design = np.column_stack([offset[near], np.ones(near.sum())])
    gx = np.linalg.lstsq(design, displacement[near, 0], rcond=None)[0]
    gy = np.linalg.lstsq(design, displacement[near, 1], rcond=None)[0]
    return np.array([gx[0], gy[1]])


def test_settle_remap_compresses_the_rock_as_a_whole():
    """At the end of the 0.5 s stress ramp (isotropic 69 MPa, 16x16 of 4.8 m): without the remap
    the compression has only diffused part of the way in against the damping (docs/MODEL.md §6);
    with it the centre is compressed as the whole rock is."""
    side = 16 * 4.8
    plain = _settle(16, sigma_x=69e6, sigma_y=69e6, settle_max_time=0.0)
    remap = _settle(16, sigma_x=69e6, sigma_y=69e6, settle_max_time=0.0, settle_remap=True)
    centre, inner = _strain(*remap[:2], 0.15 * side), _strain(*remap[:2], 0.4 * side)
    assert np.all(centre < 0) and np.allclose(centre, inner, rtol=0.1), (centre, inner)
    lagging = _strain(*plain[:2], 0.15 * side)
    assert np.all(np.abs(lagging) < 0.6 * np.abs(centre)), (lagging, centre)


def test_the_bond_free_packing_settles_under_equal_stresses_only():
    """Frictionless polygons without bonds hold an isotropic stress (settled by the rule, every
    element balanced to 1e-3 of its load) but not sigma_x = 3 sigma_y: they keep flowing, and
    settling ends only at settle_max_time with the elements out of balance by percents
    (docs/CALIBRATION.md, "Figs. 8-9: the rock at t = 0")."""
    def load(sim, sigma):
        return np.asarray(sim.core.border_state())[:, 2] / (sigma * 10 * 4.8 * 0.3)
    frictionless = dict(contact_friction=0.0, settle_remap=True)
    *_, equal = _settle(10, sigma_x=69e6, sigma_y=69e6, settle_max_time=4.0, **frictionless)
    assert equal.core.settle_time < 2.0  # by the rule, before settle_max_time
    offset, moved_2, _ = _settle(10, settle_max_time=2.0, **frictionless)
    _, moved_4, unequal = _settle(10, settle_max_time=4.0, **frictionless)
    assert unequal.core.settle_time == pytest.approx(4.5)
    assert np.max(np.abs(load(unequal, np.array([103.5e6, 103.5e6, 34.5e6, 34.5e6])))) > 5e-3
    # Still flowing: compressed along x and stretched along y by more at 4 s than at 2 s.
    e2, e4 = _strain(offset, moved_2, 20.0), _strain(offset, moved_4, 20.0)
    assert e4[0] < e2[0] < 0 and e4[1] > e2[1], (e2, e4)


def test_with_contact_friction_the_bond_free_packing_holds_three_to_one():
    """The same packing as above with Coulomb friction mu = 0.6 between the polygons
    (docs/MODEL.md §13): under sigma_x = 3 sigma_y it settles by the rule soon after the 0.5 s
    ramp, every element balanced to 1e-3 of its load, and is compressed along both axes instead
    of flowing out along y."""
    offset, moved, sim = _settle(10, settle_max_time=4.0, contact_friction=0.6)
    assert sim.core.settle_time < 1.5
    load = np.asarray(sim.core.border_state())[:, 2] / (np.array([103.5e6, 103.5e6, 34.5e6, 34.5e6]) * 10 * 4.8 * 0.3)
    assert np.max(np.abs(load)) < 1e-3, load
    exx, eyy = _strain(offset, moved, 20.0)
    assert exx < eyy < 0, (exx, eyy)


def test_cemented_under_the_mean_stress_the_calibrated_rock_cannot_carry_the_deviator():
    """bond_rest_state = "mean_stress": settled and cemented under (sigma_x + sigma_y) / 2, then
    the deviator (+-34.5 MPa at 3:1) ramps up on the bonded rock. The calibrated strength
    (E t = 34.5 MPa) does not hold it when the polygons are frictionless (as measured then, Y = 2 E):
    most beams break while settling. Without a deviator (sigma_x = sigma_y) none does
    (docs/CALIBRATION.md, "Figs. 8-9: the rock at t = 0")."""
    before = dict(bond_rest_state="mean_stress", settle_remap=True, contact_friction=0.0, granular_modulus=3.45e9)
    *_, deviator = _settle(10, **before)
    *_, equal = _settle(10, sigma_x=69e6, sigma_y=69e6, **before)
    assert equal.n_broken == 0
    assert deviator.n_broken > 0.5 * deviator.core.n_beams, (deviator.n_broken, deviator.core.n_beams)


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


def _stiff_ramp(loading: str, t_end: float = 20.0, **over) -> hf.Simulation:
    """fig11-cal's rock (Table I's stiffness, damped by the paper's C, which overdamps the
    lattice's slow modes) made unbreakable, 8x8, under its ramp 50x faster: only the load."""
    cfg = faster_injection(50, nx=8, ny=8, threshold_tensile=1.0, threshold_shear=1.0, threshold_angle=1.0,
                           leakoff=False, loading=loading, t_end=t_end, quasi_static_sync_every=0.05, **over)
    sim = hf.Simulation(cfg)
    sim.run(record_every=1.0, snapshot_every=None, checkpoint_every=None)
    return sim


def test_the_damping_near_rest_changes_the_steps_not_the_rock():
    """quasi_static_damping_factor damps the rock less while it is near rest: the rock follows
    the ramp as the dynamic reference does, in fewer steps, because the slow modes that lag
    relax faster (docs/MODEL.md §11). Measured: 49,644 steps at the paper's damping, 12,011 at
    0.1 of it (dynamic: 200,000); V within 0.49 % and 0.46 % of the dynamic run's final opening
    at every record, p within 2e-5."""
    dyn = _stiff_ramp("dynamic").result().history
    paper = _stiff_ramp("quasi_static", quasi_static_damping_factor=1.0)
    fast = _stiff_ramp("quasi_static", quasi_static_damping_factor=0.1)
    for sim in (paper, fast):
        h = sim.result().history
        assert np.array_equal(h["t"].to_numpy(), dyn["t"].to_numpy())
        assert np.allclose(h["p"], dyn["p"], rtol=1e-3, atol=1e3)
        assert np.allclose(h["V"], dyn["V"], rtol=0, atol=0.02 * dyn["V"].max())
    assert fast._sim.step_count < 0.5 * paper._sim.step_count, (fast._sim.step_count, paper._sim.step_count)


def test_the_damping_factor_leaves_dynamic_loading_bitwise():
    """The factor acts only in quasi-static loading: dynamic loading never uses it."""
    a, b = (_stiff_ramp("dynamic", t_end=1.0, quasi_static_damping_factor=f)._sim for f in (1.0, 0.1))
    assert a.step_count == b.step_count
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.velocities, b.velocities)


@pytest.mark.parametrize("damping_factor", [1.0, 0.1])
def test_quasi_static_is_deterministic_across_a_restart(damping_factor):
    """With the damping near rest too (the clock's near-rest flag is checkpointed)."""
    cfg = table_i(hf.scenario("quick")).replace(nx=8, ny=8, fluid_model="injection", loading="quasi_static",
                                       threshold_tensile=1.0, threshold_shear=1.0, threshold_angle=1.0,
                                       t_end=5.0, quasi_static_damping_factor=damping_factor)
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
