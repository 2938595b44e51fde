"""The sides of the domain: free surfaces, a closed box of walls, and the elastic far field
(border elements on springs standing for the unbounded rock outside, docs/MODEL.md §6)."""
from __future__ import annotations

import math

import numpy as np
import pytest

import hydrofrac as hf


def _pressurised(boundary: str, **over) -> hf.Simulation:
    """An unbreakable stress-free 10x10 rock of the calibrated moduli with 20 MPa in its hole,
    run to rest (dynamic loading: the quasi-static clock lets an unbreakable rock lag)."""
    cfg = hf.scenario("fig7-cal").replace(
        nx=10, ny=10, boundary=boundary, fluid_model="constant", p0=20e6, column_pump_rate=0.0, threshold_tensile=1.0,
        threshold_shear=1.0, threshold_angle=1.0, stop_at_equilibrium=False,
        **{"loading": "dynamic", "t_end": 1.5, **over})
    sim = hf.Simulation(cfg)
    sim.run(record_every=5.0, snapshot_every=None, checkpoint_every=None)
    return sim


@pytest.fixture(scope="module")
def opened() -> dict[str, hf.Simulation]:
    return {b: _pressurised(b) for b in ("free", "walls", "elastic")}


def test_the_far_field_is_stiffer_than_free_sides_and_softer_than_walls(opened):
    volume = {b: sim.fracture_volume for b, sim in opened.items()}
    assert volume["free"] > volume["elastic"] > volume["walls"] > 0
    # Not a rounding-level difference: the far field carries a real part of the load.
    assert volume["free"] / volume["elastic"] > 1.02
    assert volume["elastic"] / volume["walls"] > 1.02


def test_a_rigid_far_field_is_the_closed_box(opened):
    rigid = _pressurised("elastic", far_field_shear_modulus=1e4 * 1.725e9)
    assert rigid.fracture_volume == pytest.approx(opened["walls"].fracture_volume, rel=0.01)


def test_the_far_field_pushes_back_by_lames_stiffness(opened):
    """At rest each element has moved outward by u, and the rock's push on it is balanced by the
    spring of Lamé's exterior solution, k = 2 G h L / R with R = sqrt(area / pi)."""
    sim = opened["elastic"]
    cfg = sim.config
    x0, y0, x1, y1 = sim._sim.domain
    width, height = x1 - x0, y1 - y0
    radius = math.sqrt(width * height / math.pi)
    shear = 0.48 * cfg.young_modulus  # the default far field, docs/MODEL.md §6
    state = sim._sim.border_state()
    for side, length in enumerate([height, height, width, width]):
        face, displacement, net_force = state[side]
        assert displacement < 0, "the pressurised rock pushes every element outward"
        spring = 2 * shear * cfg.thickness * length / radius * (-displacement)
        # The fluid load on a side (p x a fraction of its length) is what the spring carries.
        assert 0.01 * 20e6 * length * cfg.thickness < spring < 20e6 * length * cfg.thickness
        assert abs(net_force) < 1e-2 * spring


def test_elastic_sides_do_not_change_the_settling_under_stress():
    """With a stress on every side the far field acts only from t = 0: the settled packing is
    that of stress-controlled sides, bit for bit."""
    base = hf.scenario("fig8c-cal").replace(nx=8, ny=8)
    settled = []
    for boundary in ("free", "elastic"):
        sim = hf.Simulation(base.replace(boundary=boundary))._sim
        while sim.phase == "settling":
            sim.step(100)
        settled.append(sim)
    free, elastic = settled
    assert free.step_count == elastic.step_count
    assert np.array_equal(free.positions, elastic.positions)


def test_an_unknown_boundary_names_the_field_and_the_choices():
    with pytest.raises(hf.ConfigError) as err:
        hf.scenario("quick").replace(boundary="springs")
    assert "boundary" in str(err.value) and "elastic" in str(err.value)
    with pytest.raises(hf.ConfigError) as err:
        hf.scenario("quick").replace(far_field_shear_modulus=-1.0)
    assert "far_field_shear_modulus" in str(err.value)


def test_an_elastic_box_survives_a_checkpoint():
    cfg = hf.scenario("fig7-cal").replace(nx=8, ny=8, boundary="elastic", loading="dynamic")
    sim = hf.Simulation(cfg)
    sim._sim.step(300)
    back = hf._core.Simulation.from_checkpoint_bytes(bytes(sim._sim.checkpoint_bytes()))
    sim._sim.step(200)
    back.step(200)
    assert np.array_equal(back.positions, sim._sim.positions)
    assert np.array_equal(back.border_state(), sim._sim.border_state())
