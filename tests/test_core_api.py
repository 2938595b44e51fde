"""The compiled core seen from Python: input validation (ValueError naming the field,
no panic text), positions/velocities arrays, thread-count determinism across processes,
the restitution calibration, energies/counters and the polygons of an undeformed rock."""
from __future__ import annotations

import math
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

_core = pytest.importorskip("hydrofrac._core")
shapely = pytest.importorskip("shapely")

from shapely.geometry import Polygon, box  # noqa: E402

import hydrofrac as hf  # noqa: E402
from hydrofrac.config import ConfigError  # noqa: E402

SMALL = dict(nx=4, ny=3)
SQUARE = np.array([[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]])


def _params(**changes):
    p = hf.Config().replace(**SMALL).core_params()
    p.update(changes)
    return p


def _assert_names(err: BaseException, field: str, *words: str) -> None:
    msg = str(err)
    assert msg.startswith(field), msg
    assert "panicked" not in msg.lower() and "panic" not in msg.lower(), msg
    for w in words:
        assert w in msg.lower(), msg


# ------------------------------------------------------------------ bad input
BAD = [
    ("nx", 0, ()),
    ("ny", -1, ()),
    ("young_modulus", -34.5e9, ()),
    ("shear_modulus", -1.0, ()),
    ("granular_modulus", -1.0, ()),
    ("dt", float("nan"), ()),
    ("dt", -1e-4, ()),
    ("p0", float("inf"), ()),
    ("density", float("nan"), ()),
    ("fluid_model", "water", ()),
]


@pytest.mark.parametrize("field, value, words", BAD, ids=[f"{f}={v}" for f, v, _ in BAD])
def test_core_rejects_bad_field(field, value, words):
    with pytest.raises(ValueError) as info:
        _core.Simulation(_params(**{field: value}))
    _assert_names(info.value, field, *words)


@pytest.mark.parametrize("field, value, words", BAD, ids=[f"{f}={v}" for f, v, _ in BAD])
def test_config_rejects_bad_field(field, value, words):
    with pytest.raises(ConfigError) as info:
        hf.Config().replace(**{field: value})
    assert isinstance(info.value, ValueError)
    _assert_names(info.value, field, *words)
    # direct construction is plain pydantic: a ValidationError, itself a ValueError
    with pytest.raises(ValueError) as info2:
        hf.Config(**{field: value})
    assert field in str(info2.value) and "panic" not in str(info2.value).lower()


def test_unknown_key_rejected():
    with pytest.raises(ValueError) as info:
        _core.Simulation(_params(youngs_modulus=1e9))
    _assert_names(info.value, "youngs_modulus")
    with pytest.raises(ConfigError) as info:
        hf.Config().replace(youngs_modulus=1e9)
    _assert_names(info.value, "youngs_modulus")


def test_dt_above_critical_rejected_core_and_wrapper():
    p = _params()
    crit = _core.critical_dt(p)
    assert math.isfinite(crit) and crit > 0
    with pytest.raises(ValueError) as info:
        _core.Simulation(_params(dt=2.0 * crit))
    _assert_names(info.value, "dt", "critical")
    cfg = hf.Config().replace(**SMALL, dt=2.0 * crit)  # the config cannot know the estimate
    with pytest.raises(ConfigError) as info:
        hf.Simulation(cfg)
    _assert_names(info.value, "dt", "critical")
    # just below the estimate is accepted, and forcing accepts above it
    sim = _core.Simulation(_params(dt=0.9 * crit))
    assert sim.critical_dt == pytest.approx(crit, rel=1e-12)
    assert _core.Simulation(_params(dt=2.0 * crit, force_dt=True)).dt == 2.0 * crit


def test_table_one_dt_is_admissible_for_every_seed_of_the_bundled_rocks():
    """The estimate is decided by the smallest polygon of a tessellation; with the plain bound
    2 K / m, 4 of seeds 1-40 of the Table I rock (fig11, fig11-cal) were refused at Table I's
    dt = 1e-4 s (8.7e-5 s at seed 16). The mass-normalised bound (docs/MODEL.md §7) admits all."""
    for name in ("fig11-cal", "fig8c", "fig7-cal", "fig8c-cal"):
        cfg = hf.scenario(name)
        for seed in range(1, 41):
            crit = hf.Simulation(cfg.replace(seed=seed, force_dt=True)).critical_dt
            assert crit >= cfg.dt, (name, seed, crit)


def _kicked_kinetic_energies(cfg, steps: int) -> list[float]:
    """Settle 3000 steps, add random velocities of 1 mm/s, then the kinetic energy every 500 steps."""
    core = hf.Simulation(cfg).core
    core.step(3000)
    velocities = np.asarray(core.velocities)
    core.velocities = velocities + 1e-3 * np.random.default_rng(1).standard_normal(velocities.shape)
    energies = []
    for _ in range(steps // 500):
        core.step(500)
        energies.append(core.kinetic_energy)
    return energies


def test_the_estimate_is_stable_under_tectonic_compression_and_within_a_few_times_the_limit():
    """Table I's rock under sigma_x = 103.5, sigma_y = 34.5 MPa (fig8c; its face contacts engaged),
    seed 16, the smallest estimate of seeds 1-40: at dt = the estimate the rock settles and takes
    a kick without diverging (the guard stops a polygon that moves a tenth of its size in a step);
    at 3.5 x the estimate it diverges, so the estimate is conservative by less than that."""
    base = hf.scenario("fig8c").replace(seed=16, force_dt=True)
    crit = hf.Simulation(base).critical_dt
    energies = _kicked_kinetic_energies(base.replace(dt=crit), 9000)
    assert all(np.isfinite(energies)) and max(energies) < 1e3 * energies[0], energies
    with pytest.raises(_core.SimulationError, match="diverged"):
        _kicked_kinetic_energies(base.replace(dt=3.5 * crit), 9000)


def test_positions_and_velocities_reject_nan_and_wrong_shape():
    sim = _core.Simulation(_params())
    n = sim.n_polygons
    for name in ("positions", "velocities"):
        good = getattr(sim, name)
        bad = good.copy()
        bad[1, 0] = np.nan
        for value in (bad, np.full((n, 3), np.inf), np.zeros((n + 1, 3)), np.zeros((n, 2))):
            with pytest.raises(ValueError) as info:
                setattr(sim, name, value)
            _assert_names(info.value, name)
        assert np.array_equal(getattr(sim, name), good)  # unchanged after a refused assignment
    wrapped = hf.Simulation(hf.Config().replace(**SMALL))
    with pytest.raises(ValueError):
        wrapped.positions = np.full((n, 3), np.nan)


def test_positions_reject_one_dimensional_array_with_value_error():
    """A flat (3N,) array is a wrong shape too: ValueError naming the field, not a TypeError."""
    sim = _core.Simulation(_params())
    flat = sim.positions.ravel()
    for name in ("positions", "velocities"):
        with pytest.raises(ValueError) as info:
            setattr(sim, name, flat)
        _assert_names(info.value, name)


def test_bad_polygons_rejected():
    with pytest.raises(ValueError) as info:
        _core.Simulation(_params(), [SQUARE[::-1].copy()])  # clockwise
    assert "panic" not in str(info.value).lower()
    with pytest.raises(ValueError) as info:
        _core.Simulation(_params(), [np.array([[0.0, 0.0], [1.0, 0.0], [np.nan, 1.0]])])
    assert "panic" not in str(info.value).lower()


# ------------------------------------------------------------------ state arrays
def test_positions_velocities_are_n_by_3_and_assignable():
    sim = hf.Simulation(hf.Config().replace(damping=0.0), polygons=[SQUARE, SQUARE + [3.0, 0.0]])
    pos, vel = sim.positions, sim.velocities
    assert pos.shape == (2, 3) and vel.shape == (2, 3)
    assert pos.dtype == np.float64 and vel.dtype == np.float64
    assert np.allclose(pos, [[0.5, 0.5, 0.0], [3.5, 0.5, 0.0]])
    assert np.all(vel == 0.0)
    v = np.array([0.01, -0.02, 0.05])
    vel[0] = v
    sim.velocities = vel
    assert np.array_equal(sim.velocities[0], v)
    steps = sim.step(200)
    assert steps == 200
    t = steps * sim.dt
    moved = sim.positions - pos
    assert np.allclose(moved[0], v * t, rtol=1e-9, atol=1e-15)
    assert np.array_equal(moved[1], np.zeros(3))  # the other polygon did not move
    # the vertices followed the body (translation + rotation about the centroid)
    c, s = math.cos(moved[0, 2]), math.sin(moved[0, 2])
    expect = (SQUARE - 0.5) @ np.array([[c, s], [-s, c]]) + 0.5 + moved[0, :2]
    assert np.allclose(sim.polygon(0), expect, atol=1e-12)
    # assigning positions teleports
    new = sim.positions
    new[1, :2] += [1.0, 2.0]
    sim.positions = new
    assert np.allclose(sim.polygon(1), SQUARE + [4.0, 2.0], atol=1e-12)


# ------------------------------------------------------------------ thread-count determinism
_DET_SCRIPT = textwrap.dedent("""
    import sys
    import numpy as np
    import hydrofrac as hf
    out = sys.argv[1]
    cfg = hf.Config().replace(nx=30, ny=30, fluid_model="column", p0=60e6, threshold_tensile=1e-3,
                              threshold_shear=1e-3, threshold_angle=1e-3, stop_at_breakthrough=False,
                              boundary="elastic")
    sim = hf.Simulation(cfg).core
    done = sim.step(1500)
    ev = sim.events()
    np.save(out + "_pos.npy", sim.positions)
    np.save(out + "_vel.npy", sim.velocities)
    np.save(out + "_borders.npy", sim.border_state())
    for key in ("time", "step", "beam", "i", "j", "x", "y", "energy"):
        np.save(out + f"_ev_{key}.npy", np.asarray(ev[key]))
    np.save(out + "_ev_mode.npy", np.asarray(ev["mode"], dtype=str))
    np.save(out + "_scalars.npy", np.array([done, sim.n_broken, sim.kinetic_energy,
                                            sim.elastic_energy, sim.pressure, sim.fracture_area]))
""")


def test_bitwise_identical_for_one_and_two_threads(tmp_path):
    runs = {}
    for threads in (1, 2):
        env = dict(os.environ, RAYON_NUM_THREADS=str(threads))
        out = str(tmp_path / f"t{threads}")
        proc = subprocess.run([sys.executable, "-c", _DET_SCRIPT, out], env=env,
                              capture_output=True, text=True, timeout=300)
        assert proc.returncode == 0, proc.stderr[-2000:]
        runs[threads] = {p.name[len(f"t{threads}_"):-4]: np.load(p)
                         for p in tmp_path.glob(f"t{threads}_*.npy")}
    one, two = runs[1], runs[2]
    assert set(one) == set(two) and "pos" in one
    for key in one:
        assert one[key].shape == two[key].shape, key
        assert np.array_equal(one[key], two[key]), f"{key} differs between 1 and 2 threads"
    done, n_broken = one["scalars"][:2]
    assert done == 1500
    assert n_broken > 0 and n_broken == len(one["ev_beam"]) == len(two["ev_beam"])
    assert np.isfinite(one["pos"]).all()


# ------------------------------------------------------------------ restitution
def test_restitution_calibration():
    cs = [hf.calibrate.damping_for_restitution(0.8, v) for v in (0.0015, 0.0025)]
    for c, v in zip(cs, (0.0015, 0.0025)):
        assert c > 0 and math.isfinite(c)
        assert hf.calibrate.restitution(c, v) == pytest.approx(0.8, rel=0.01)
    assert abs(cs[0] - cs[1]) / max(cs) < 0.02
    assert abs(hf.calibrate.restitution(0.0, 0.002) - 1.0) < 1e-3
    e_paper = hf.calibrate.restitution(1.622e5, 0.002)
    print(f"\nC(e=0.8) = {cs[0]:.4e} / {cs[1]:.4e} N s/m at 0.0015 / 0.0025 m/s; "
          f"paper's C = 1.622e5 -> e = {e_paper:.4f}")
    assert 0.9 < e_paper < 1.0
    # more damping, less restitution
    es = [hf.calibrate.restitution(c, 0.002) for c in (0.0, 1e5, 1e6, cs[0], 2 * cs[0])]
    assert all(x > y for x, y in zip(es, es[1:]))


# ------------------------------------------------------------------ energies, counters, polygons
def test_energies_and_counters_finite_and_undeformed_polygons_tile_domain():
    nx, ny, cell = 7, 5, 4.8
    sim = hf.Simulation(hf.Config().replace(nx=nx, ny=ny, cell=cell))
    polys = sim.polygons()
    assert len(polys) == nx * ny == sim.n_polygons
    total = 0.0
    for p in polys:
        assert p.ndim == 2 and p.shape[1] == 2 and len(p) >= 3
        poly = Polygon(p)
        assert poly.is_valid and poly.exterior.is_ccw
        assert hf.geometry.polygon_area(p) > 0
        total += poly.area
    assert total == pytest.approx(nx * ny * cell**2, rel=1e-12)
    union = shapely.union_all([Polygon(p) for p in polys])
    assert union.symmetric_difference(box(0, 0, nx * cell, ny * cell)).area < 1e-9 * cell**2
    # the same cells as the tessellation of the same seed
    _, cells = hf.geometry.tessellate(nx, ny, cell, sim.config.seed)
    assert all(Polygon(a).symmetric_difference(Polygon(b)).area < 1e-12 * cell**2
               for a, b in zip(polys, cells))
    # undeformed: no energy, nothing broken
    assert sim.kinetic_energy == 0.0 and sim.elastic_energy == 0.0 and sim.n_broken == 0
    sim.step(50)
    names = ("time", "kinetic_energy", "elastic_energy", "beam_energy", "dissipated_energy",
             "pressure", "fracture_area", "fracture_perimeter", "fracture_volume", "lost_volume",
             "q_lost", "injected_volume", "critical_dt", "dt")
    for name in names:
        value = getattr(sim, name)
        assert isinstance(value, float) and math.isfinite(value), (name, value)
    for name in ("n_broken", "step_count", "n_polygons", "n_wet_sides"):
        value = getattr(sim, name)
        assert isinstance(value, int) and value >= 0, (name, value)
    assert sim.step_count == 50
    assert sim.kinetic_energy >= 0 and sim.elastic_energy >= 0
    assert np.isfinite(sim.positions).all() and np.isfinite(sim.velocities).all()
    assert sim.n_broken == 0  # free, unloaded rock at rest stays intact


def test_rest_measures_point_at_the_loaded_polygon_and_scale_with_its_load():
    """What the quasi-static clock judges on, read from outside: a load on one polygon of a rock
    at rest makes that polygon the worst, with an imbalance proportional to the load."""
    def measures(load: float) -> dict:
        sim = hf.Simulation(hf.Config().replace(nx=7, ny=5))
        sim.core.set_external_load(17, load, -0.5 * load, 0.0)
        sim.step(1)
        return sim.core.rest_measures()

    small, large = measures(1e5), measures(2e5)
    for m in (small, large):
        assert m["worst_polygon"] == 17
        assert m["imbalance"] == max(m["polygon_imbalance"], m["border_imbalance"])
        # The rock's weight by default: no beam near a threshold, so the lowest, 0.1.
        assert m["criticality"] < 0.1 and m["strain_lag"] == pytest.approx(0.1 * m["imbalance"])
        assert m["lagging_polygon"] == 17
        assert m["worst_border"] in (None, "left", "right", "bottom", "top")
    assert large["polygon_imbalance"] == pytest.approx(2 * small["polygon_imbalance"], rel=1e-3)


@pytest.mark.parametrize("local", [False, True])
def test_with_local_lag_the_clock_weighs_a_polygon_by_its_own_beams(local):
    """A polygon lagging far from any strained beam times no break: with
    ``quasi_static_local_lag`` the clock's lag is a polygon's imbalance times the criticality
    of the beams it and its neighbours hold (docs/MODEL.md §11); by default the rock's largest
    imbalance times the rock's criticality."""
    stretched, loaded = 17, 0

    def measures(shift: float, load: float) -> dict:
        sim = hf.Simulation(hf.Config().replace(nx=7, ny=5, quasi_static_local_lag=local))
        pos = sim.positions.copy()
        pos[stretched, 0] += shift  # strains the polygon's beams; they pull it back
        sim.positions = pos
        sim.core.set_external_load(loaded, load, 0.0, 0.0)
        sim.step(1)
        return sim.core.rest_measures()

    rock = hf.Config()
    shift = 0.4 * rock.threshold_tensile * rock.cell  # ~40 % of the tensile threshold
    alone = measures(shift, 0.0)
    assert alone["worst_polygon"] == alone["lagging_polygon"] == stretched
    assert 0.2 < alone["criticality"] < 1.0
    assert alone["strain_lag"] == pytest.approx(alone["polygon_imbalance"] * alone["criticality"])
    per_newton = measures(0.0, 1.0)["polygon_imbalance"]
    both = measures(shift, 3.0 * alone["polygon_imbalance"] / per_newton)
    assert both["worst_polygon"] == loaded
    assert both["polygon_imbalance"] == pytest.approx(3.0 * alone["polygon_imbalance"], rel=1e-3)
    if local:  # polygon 0 is two beams from the stretched one: its weight is the floor, 0.1
        assert both["lagging_polygon"] == stretched
        assert both["strain_lag"] == pytest.approx(alone["strain_lag"], rel=1e-3)
    else:
        assert both["lagging_polygon"] == loaded
        assert both["strain_lag"] == pytest.approx(both["imbalance"] * both["criticality"], rel=1e-12)
