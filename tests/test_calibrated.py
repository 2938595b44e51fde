"""The calibrated scenarios (`*-cal`, docs/CALIBRATION.md): one rock for every figure, the
quasi-static loading against the dynamic reference, and the paper's qualitative process at
reduced size."""
from __future__ import annotations

import functools

import numpy as np
import pytest

import hydrofrac as hf
from conftest import faster_injection

CALIBRATED = ["fig4-cal", "fig7-cal", "fig8a-cal", "fig8b-cal", "fig8c-cal", "fig9-cal", "fig11-cal"]
FATIGUE_KEYS = ["fatigue_time", "fatigue_exponent", "fatigue_onset"]
ROCK_KEYS = ["young_modulus", "shear_modulus", "granular_modulus", "damping", "threshold_tensile",
             "threshold_shear", "threshold_angle", "threshold_distribution", "bond_rest_state",
             "density", "thickness", "cell", "contact_law", "contact_friction", "contact_shear_ratio", "loading",
             *FATIGUE_KEYS]


def test_every_calibrated_scenario_uses_one_rock():
    """One rock strength for every figure; one compliance for Figs. 4-9 and Table I's for Figs.
    11-12, whose efficiency a compliant rock cannot have (docs/CALIBRATION.md "Figs. 11-12: a rock
    that stores little")."""
    rocks = {name: {k: getattr(hf.scenario(name), k) for k in ROCK_KEYS} for name in CALIBRATED}
    compliant = [name for name in CALIBRATED if name != "fig11-cal"]
    first = rocks[compliant[0]]
    for name in compliant:
        assert rocks[name] == first, name
    table_i = hf.Config()
    # The injection's rock: Table I's E, G and Y with the same strength E t in every mode, the
    # same damping ratio (C ~ sqrt(E)) and everything else the same.
    stiff = rocks["fig11-cal"]
    for key in ["young_modulus", "shear_modulus", "granular_modulus"]:
        assert stiff[key] == getattr(table_i, key), key
    # Static fatigue in the injection only (in Fig. 7 the same law lets the arrested crack creep
    # to 7.4 MPa, docs/CALIBRATION.md "Fig. 11: static fatigue for the cracking stage"). Its
    # instantaneous strength is the others' times Charles' factor for a breakdown at 860 s on a
    # linear ramp, (t_b / (tau0 (n + 1)))^(1/n): the ramp breaks it at the others' strength.
    assert all(first[key] == getattr(table_i, key) for key in FATIGUE_KEYS) and first["fatigue_time"] == 0.0
    tau0, n = stiff["fatigue_time"], stiff["fatigue_exponent"]
    assert tau0 > 0 and 10 <= n <= 60 and 0 < stiff["fatigue_onset"] < 1  # rock's stress-corrosion indices
    charles = (860.0 / (tau0 * (n + 1))) ** (1 / n)
    for mode in ["threshold_tensile", "threshold_shear", "threshold_angle"]:
        assert stiff["young_modulus"] * stiff[mode] == pytest.approx(
            charles * first["young_modulus"] * first[mode], rel=1e-3), mode
    assert stiff["damping"] / np.sqrt(stiff["young_modulus"]) == pytest.approx(
        first["damping"] / np.sqrt(first["young_modulus"]), rel=1e-3)
    # Frictionless, as Table I: with mu = 0.6 the sealed well's breakdown moves from 827 s to
    # 1264 s (seed 1), outside Fig. 11's 860 +- 150 s (docs/CALIBRATION.md "The chosen set").
    assert stiff["contact_friction"] == 0.0
    same = [k for k in ROCK_KEYS if k not in ("young_modulus", "shear_modulus", "granular_modulus", "damping",
                                              "threshold_tensile", "threshold_shear", "threshold_angle",
                                              "contact_friction", *FATIGUE_KEYS)]
    assert {k: stiff[k] for k in same} == {k: first[k] for k in same}
    # The faithful scenarios keep Table I.
    for name in ["fig4", "fig7", "fig8a", "fig8b", "fig8c", "fig9", "fig11"]:
        cfg = hf.scenario(name)
        assert (cfg.young_modulus, cfg.damping, cfg.threshold_tensile) == (
            table_i.young_modulus, table_i.damping, table_i.threshold_tensile), name
    # The calibrated rock keeps Table I's ratio E : G; its grains are softer than Table I's
    # (Y = 0.75 E, not 2 E) and rub with Byerlee's friction (docs/CALIBRATION.md "The chosen set").
    assert first["shear_modulus"] / first["young_modulus"] == pytest.approx(13.8 / 34.5)
    assert first["granular_modulus"] / first["young_modulus"] == pytest.approx(0.75, rel=1e-3)
    assert first["contact_friction"] == 0.6 and table_i.contact_friction == 0.0


@functools.lru_cache(maxsize=None)
def _scaled_injection(loading: str):
    """fig11-cal scaled down: 10x10, injection 50x faster (breakdown after ~15 s instead of
    ~860 s), coarser leak-off grid; run once per loading for the tests that share it."""
    cfg = faster_injection(50, nx=10, ny=10, t_end=24.0, leakoff_spacing=2.0, loading=loading,
                            quasi_static_sync_every=0.1)
    sim = hf.Simulation(cfg)
    res = sim.run(record_every=0.1, snapshot_every=None, checkpoint_every=None)
    return cfg, sim, res


def _injection(loading: str) -> tuple[float, float, int, float, int]:
    """Breakdown time, peak pressure, broken beams, final area and steps of :func:`_scaled_injection`."""
    _, sim, res = _scaled_injection(loading)
    h = res.history
    breakdown = float(res.events["time"].min())
    return breakdown, float(h["p"].max()), sim.n_broken, float(h["area"].iloc[-1]), sim._sim.step_count


def test_quasi_static_reproduces_the_dynamic_injection():
    """The quasi-static loading against the dynamic reference on the same rock and injection:
    breakdown time and peak pressure within 3 %, final fracture area and broken beams within
    10 % (measured on this rock, fig11-cal's, with its static fatigue, tolerance 3e-4 and the
    damping 0.1 C near rest, the whole sides' outline, the sealed well and the steady
    leak-off: +0.016 %, +0.001 %, 41 vs 41 beams, -0.0005 %; with the damping C throughout
    +0.03 %, +0.002 %, 41, -0.0008 %; at 5e-4 37 beams; without the fatigue 5e-4
    broke 44 of 44 and 8e-4 and 1e-3 50; at 12x12 and the paper's rate x 2, and at full size,
    docs/PERFORMANCE.md)."""
    dyn = _injection("dynamic")
    qs = _injection("quasi_static")
    assert dyn[2] >= 5, "the reference must fracture"
    assert qs[0] == pytest.approx(dyn[0], rel=0.03)
    assert qs[1] == pytest.approx(dyn[1], rel=0.03)
    assert qs[2] == pytest.approx(dyn[2], rel=0.10, abs=1)
    assert qs[3] == pytest.approx(dyn[3], rel=0.10)
    # A ramp 50x the paper's leaves little quiet time: the gain in steps is smaller here (4.8x:
    # 49,878 vs 240,000 steps; 1.5x with the damping C throughout); at the paper's rate x 2 it
    # is far larger (12x12, docs/PERFORMANCE.md).
    assert qs[4] < 0.5 * dyn[4]


def test_quasi_static_reproduces_the_dynamic_faithful_injection():
    """The faithful fig11 (Table I) runs in quasi-static loading: at 8x8 over its first 30 s it
    gives the dynamic run's pressure and lost volume within 1e-4 and its fracture volume (the
    hole's elastic opening, ~1e-4 m^3, which lags by a little while the clock runs ahead) within
    5 %, in a fraction of the steps (measured: 2.4e-5, 1.1e-5, 1.9 %; 18,358 vs 300,000 steps;
    at full size to 2600 s, docs/PERFORMANCE.md)."""
    base = hf.scenario("fig11")
    assert base.loading == "quasi_static"
    runs = {}
    for loading in ("dynamic", "quasi_static"):
        cfg = base.replace(nx=8, ny=8, t_end=30.0, leakoff_spacing=2.0, loading=loading)
        sim = hf.Simulation(cfg)
        res = sim.run(record_every=1.0, snapshot_every=None, checkpoint_every=None)
        assert sim.n_broken == 0  # Table I's 2 % thresholds: nothing breaks
        runs[loading] = (res.history.set_index("t"), sim.step_count)
    (dyn, dyn_steps), (qs, qs_steps) = runs["dynamic"], runs["quasi_static"]
    late = dyn.index[dyn.index >= 5.0]
    assert len(late) >= 25 and set(late) <= set(qs.index)
    for column, rel in (("p", 1e-4), ("V_lost", 1e-4), ("V", 0.05)):
        np.testing.assert_allclose(qs.loc[late, column], dyn.loc[late, column], rtol=rel, err_msg=column)
    assert dyn.loc[late, "p"].iloc[-1] > 3e5 and dyn.loc[late, "V_lost"].iloc[-1] < 0  # a ramp, leak-in
    assert qs_steps < 0.2 * dyn_steps

def test_injection_efficiency_is_the_stored_volume():
    """Eq. (15) from the lost volume equals the volume stored in the well (Eq. 14: S p / (rho_f
    g)) and in the fracture over the volume injected, at every record of a run that breaks and
    leaks off: the identity behind the efficiency floor of docs/MODEL.md §12."""
    from hydrofrac import analysis

    cfg, sim, res = _scaled_injection("quasi_static")
    h = res.history
    assert sim.n_broken >= 5 and h["V_lost"].iloc[-1] > 0, "the run must break and leak off"
    stored = h["V"] + cfg.column_section * h["p"] / (cfg.fluid_density * cfg.gravity)
    injected = cfg.injection_rate * h["t"]
    live = h["t"] > 0
    eta = analysis.efficiency_series(res)
    np.testing.assert_allclose(eta.to_numpy()[live.to_numpy()], (stored / injected)[live], rtol=1e-9)
    assert analysis.efficiency(res) == pytest.approx(float(stored.iloc[-1] / injected.iloc[-1]), rel=1e-9)


def test_injection_has_the_three_stages_of_fig_11():
    """fig11-cal at 10x10 with the injection and the fatigue 4x faster (t_end 650 s for the
    paper's 2600 s): stage 1 a linear, lossless ramp (slope rho_f g q / S of the sealed well,
    Eq. 14), stage 2 the cracking, in steps, stage 3 a pressure that stays within 5 % of its
    final level, without a break, over the last 15 % of the run or more, with the lost rate at
    q (measured: breakdown 214.1 s, i.e. 856 s at the paper's rate; 62 beams in 31 of the 2.5-s
    bins, none with more than 7; the last at 399 s; stable from 534 s; 108,798 steps, 329,834
    with the damping C near rest too; without the fatigue, at the thresholds that break at the
    same pressure, 36 beams in 6 bins, 18 in one)."""
    from hydrofrac import analysis

    cfg = faster_injection(4, nx=10, ny=10, t_end=650.0, leakoff_spacing=2.0, quasi_static_sync_every=1.25)
    res = hf.Simulation(cfg).run(record_every=1.25, snapshot_every=None, checkpoint_every=None)
    st, h = analysis.stages(res), analysis.fluid_history(res)
    t, p = h["t"].to_numpy(), h["p"].to_numpy()
    ramp = (t > 0) & (t < st.t_break)
    slope, _ = np.polyfit(t[ramp], p[ramp], 1)
    assert slope == pytest.approx(cfg.fluid_density * cfg.gravity * cfg.injection_rate / cfg.column_section, rel=0.01)
    assert h["V_lost"][ramp].max() == 0.0  # the sealed well loses nothing before the fracture
    breaks = res.events["time"].to_numpy()
    assert len(breaks) >= 10 and st.t_break < breaks.max() <= st.t_stable  # stage 2: the cracking
    # In steps, not one burst: breaks in many 2.5-s bins (10 s at the paper's rate), none with a
    # quarter of the beams.
    _, per_bin = np.unique(np.floor(breaks / 2.5), return_counts=True)
    assert len(per_bin) >= 15 and per_bin.max() < 0.25 * len(breaks)
    assert st.t_stable <= 0.85 * st.t_end and st.p_peak > 1.2 * st.p_equilibrium
    assert h["q_lost"].iloc[-1] == pytest.approx(cfg.injection_rate, rel=0.1)


def test_column_law_fracture_grows_in_steps_from_47_mpa():
    """fig7-cal at 12x12: breaking starts below 47 MPa and the pressure falls in drops at the
    breaks, more slowly between them, while the area grows."""
    cfg = hf.scenario("fig7-cal").replace(nx=12, ny=12, seed=1)
    sim = hf.Simulation(cfg)
    res = sim.run(record_every=0.01, snapshot_every=None, checkpoint_every=None)
    h = res.history
    p = h["p"].to_numpy() / 1e6
    assert p[0] == pytest.approx(47.0)
    assert sim.n_broken >= 15
    assert p[-1] < 40.0
    # Steps: the broken-beam count rises in at least 5 separate jumps, and between the first and
    # the last break the pressure falls faster in the records with a break than in those without.
    jumps = np.flatnonzero(np.diff(h["n_broken"].to_numpy()) > 0)
    assert len(jumps) >= 5
    assert _drop_with_breaks_over_drop_without(h) > 1.3
    volume = h["V"].to_numpy()
    assert volume[-1] > 3.0 and np.all(np.diff(volume) > -0.05 * volume[-1])
    # Area and perimeter grow in steps (Fig. 7): the perimeter jumps (> 0.5 m) only in record
    # intervals with a break and stays flat (< 0.5 m) in those without; the area jumps too.
    breaks = np.diff(h["n_broken"].to_numpy()) > 0
    perimeter_step, area_step = np.diff(h["perimeter"].to_numpy()), np.diff(h["area"].to_numpy())
    assert np.sum(perimeter_step > 0.5) >= 5 and np.all(breaks[perimeter_step > 0.5])
    assert np.max(np.abs(perimeter_step[~breaks])) < 0.5
    assert np.sum(area_step > 0.5) >= 5 and h["perimeter"].iloc[-1] > 3 * h["perimeter"].iloc[0]
    assert res.stop_reason in ("breakthrough", "equilibrium")


def _drop_with_breaks_over_drop_without(history) -> float:
    """Mean pressure drop per record interval with a break over that without one, between the
    first and the last break: 1 for a pressure that falls smoothly, large for a staircase."""
    drop = -np.diff(history["p"].to_numpy())
    broke = np.diff(history["n_broken"].to_numpy()) > 0
    first, last = np.flatnonzero(broke)[[0, -1]]
    drop, broke = drop[first:last + 1], broke[first:last + 1]
    assert (~broke).any(), "no record without a break between the first and the last"
    return drop[broke].mean() / drop[~broke].mean()


def _fluid_extent_ratio(sigma_x: float, sigma_y: float) -> float:
    # At the paper's 25x25 (the bundled 45x45 takes ~5 min a run): the cracks reach the edge
    # there, but their direction is already the stress's (seed 1: x/y 3.28, swapped 0.52;
    # docs/CALIBRATION.md "Figs. 4-9: friction and Y = 0.75 E").
    cfg = hf.scenario("fig8c-cal").replace(sigma_x=sigma_x, sigma_y=sigma_y, seed=1, nx=25, ny=25,
                                           quasi_static_sync_every=0.1)
    res = hf.Simulation(cfg).run(record_every=0.1, snapshot_every=None, checkpoint_every=None)
    return hf.analysis.anisotropy(res, source="fluid")


def test_fracture_runs_normal_to_the_least_stress_and_the_swap_swaps_it():
    """fig8c-cal at 25x25 (sigma_x = 3 sigma_y, bonds cemented in the settled, frictional
    packing, elastic far field): the fluid-filled fracture is longer along x than along y; with the stresses
    swapped, along y."""
    along_x = _fluid_extent_ratio(103.5e6, 34.5e6)
    along_y = _fluid_extent_ratio(34.5e6, 103.5e6)
    assert along_x > 1.5, along_x
    assert along_y < 1 / 1.5, along_y


def test_fig7_cal_arrests_inside_its_elastic_far_field():
    """The bundled fig7-cal (40x40 in the elastic far field, docs/CALIBRATION.md): the crack
    started at 47 MPa grows in steps and arrests inside the domain — the equilibrium rule fires,
    not breakthrough — at a pressure far below the onset (measured: 9.73 MPa and 78 beams for
    seed 1, 9.55-15.18 MPa over seeds 1-20; free sides break through, walls arrested the 2.25 %
    rock at 23.5-36.4 MPa). The floor stands below the crack that runs on past the paper's
    13 MPa (5.4-6 MPa after ~50 beams in the first probes of this rock)."""
    sim = hf.Simulation(hf.scenario("fig7-cal").replace(seed=1, record_every=0.05, quasi_static_sync_every=0.05))
    res = sim.run(snapshot_every=None, checkpoint_every=None)
    assert res.stop_reason == "equilibrium"
    assert sim.n_broken >= 30
    assert 8e6 < sim.pressure < 25e6
    jumps = np.flatnonzero(np.diff(res.history["n_broken"].to_numpy()) > 0)
    assert len(jumps) >= 5
    # In steps: measured 10.7x faster at the breaks (seed 1, records every 0.05 s; 2.8x at 30x30).
    assert _drop_with_breaks_over_drop_without(res.history) > 2.0


def _pumped_fig7(rate: float):
    """fig7-cal at 12x12 from 34 MPa, which this rock keeps (tests/test_loading_sync.py), with
    the column pump at `rate`."""
    cfg = hf.scenario("fig7-cal").replace(nx=12, ny=12, seed=1, p0=34e6, column_pump_rate=rate)
    sim = hf.Simulation(cfg)
    res = sim.run(record_every=0.01, snapshot_every=None, checkpoint_every=None)
    return cfg, sim, res


def test_a_rock_that_keeps_p0_is_pumped_to_breakdown_and_then_fractures():
    """docs/MODEL.md §9a: the rock comes to rest at 34 MPa with no break; the pump then raises the
    column at rho_f g q / S until the breakdown (the fracture holding as much as the hole, or the
    fluid at the edge), at a pressure below the 47 MPa that breaks this rock at once; the shut-in
    column then holds what was pumped. The breakdown pressure is the rock's, not the pump's:
    halving the rate moves it by < 0.5 %."""
    cfg, sim, res = _pumped_fig7(0.0069)
    h = res.history
    t0, (t_breakdown, p_breakdown) = sim.pump_start_time, sim.breakdown
    assert t0 is not None and 0 < t0 < t_breakdown
    assert (res.info["pump_start_time"], res.info["breakdown_time"], res.info["breakdown_pressure"]) == (t0, t_breakdown, p_breakdown)
    before = h[h["t"] <= t0]
    assert before["n_broken"].iloc[-1] == 0 and before["p"].iloc[-1] < cfg.p0
    pumping = h[(h["t"] > t0) & (h["t"] < t_breakdown)]
    k = cfg.fluid_density * cfg.gravity / cfg.column_section
    law = cfg.p0 + k * (pumping["V_injected"] - pumping["V"])
    assert np.allclose(pumping["p"], law, rtol=1e-9, atol=0)
    assert np.allclose(pumping["V_injected"], cfg.column_pump_rate * (pumping["t"] - t0), rtol=1e-9)
    # The column rises at rho_f g q / S less what the opening takes (~2 % here).
    slope = np.polyfit(pumping["t"], pumping["p"], 1)[0]
    assert 0.9 * k * cfg.column_pump_rate < slope < k * cfg.column_pump_rate
    assert cfg.p0 < p_breakdown < 47e6
    after = h[h["t"] > t_breakdown]
    assert np.allclose(after["V_injected"], cfg.column_pump_rate * (t_breakdown - t0), rtol=1e-12, atol=0)
    assert sim.n_broken >= 10 and sim.pressure < 0.8 * p_breakdown
    _, slow, _ = _pumped_fig7(0.0069 / 2)
    assert slow.pump_start_time == t0
    assert slow.breakdown[1] == pytest.approx(p_breakdown, rel=5e-3)


def test_a_rock_that_p0_breaks_is_never_pumped_and_runs_bitwise_as_without_the_pump():
    """The pump starts only at an equilibrium reached before the breakdown (the fracture holding as much as the hole): from
    47 MPa this rock breaks at once, so the pumped run is the unpumped one to the bit."""
    runs = []
    for rate in (0.0, 0.0069):
        cfg = hf.scenario("fig7-cal").replace(nx=12, ny=12, seed=1, column_pump_rate=rate)
        sim = hf.Simulation(cfg)
        res = sim.run(record_every=0.05, snapshot_every=None, checkpoint_every=None)
        runs.append((sim, res))
    (plain, plain_res), (pumped, pumped_res) = runs
    assert pumped.pump_start_time is None and pumped.injected_volume == 0.0
    assert pumped.breakdown == plain.breakdown and 46e6 < plain.breakdown[1] <= 47e6
    assert pumped.step_count == plain.step_count and pumped.n_broken == plain.n_broken
    assert np.array_equal(pumped.positions, plain.positions)
    assert plain_res.history["p"].equals(pumped_res.history["p"])
