"""The chord of an overlap whose boundaries cross more than twice (docs/MODEL.md §4), against
shapely's intersection area: with ``contact_chord = "area_gradient"`` the chord's length times
its normal is minus the gradient of the overlap area under a translation of ``b``, and the
contact point lies on the line the area's rotational gradient gives — also where a corner of
one polygon grazes a side of the other, the case in which the farthest pair of crossings jumps
(measured in a settled Fig. 8 rock: one such contact held the quasi-static clock)."""
from __future__ import annotations

import numpy as np
import pytest

shapely = pytest.importorskip("shapely")
pytest.importorskip("hydrofrac._core")

from shapely import affinity  # noqa: E402
from shapely.geometry import Polygon  # noqa: E402

import hydrofrac as hf  # noqa: E402
from test_geometry_oracles import _random_pairs  # noqa: E402

# A polygon pair taken from a settled fig8c-cal rock (seed 1, 45x45, polygons 1890 and 1935,
# shifted by (-6, -205)): the sliver's short side (0.015 m) lets its corner graze b's side.
SLIVER = np.array([[-1.7341, 4.5161], [-1.9257, -3.8788], [2.0844, -3.1239], [2.4010, -2.5295],
                   [-1.7191, 4.5143]])
NEIGHBOUR = np.array([[5.6708, 0.7539], [3.0737, 4.0276], [1.6494, 5.0624], [-1.9886, 4.4750],
                      [2.2723, -2.4845]])


def _area(a: np.ndarray, b) -> float:
    return Polygon(a).intersection(b).area


def _crossings(a: np.ndarray, b: np.ndarray) -> int:
    """Distinct points where the boundaries cross; -1 where they share a segment."""
    x = Polygon(a).boundary.intersection(Polygon(b).boundary)
    parts = getattr(x, "geoms", [x])
    if any(p.geom_type != "Point" for p in parts):
        return -1
    return len({(round(p.x, 12), round(p.y, 12)) for p in parts})


def _area_gradient(a: np.ndarray, b: np.ndarray, h: float) -> tuple[np.ndarray, float]:
    """Central differences of shapely's overlap area: d/d(translation of b), d/d(turn of b
    about its centroid)."""
    pb = Polygon(b)
    c = pb.centroid
    dx = (_area(a, affinity.translate(pb, h, 0)) - _area(a, affinity.translate(pb, -h, 0))) / (2 * h)
    dy = (_area(a, affinity.translate(pb, 0, h)) - _area(a, affinity.translate(pb, 0, -h))) / (2 * h)
    turn = (_area(a, affinity.rotate(pb, h, origin=c, use_radians=True))
            - _area(a, affinity.rotate(pb, -h, origin=c, use_radians=True))) / (2 * h)
    return np.array([dx, dy]), turn


def _predicted(a: np.ndarray, b: np.ndarray, rule: str) -> tuple[np.ndarray, float]:
    """The gradient the core's chord implies: translation -L n, turn -L (p - c_b) x n."""
    o = hf.geometry.overlap(a, b, rule)
    q0, q1 = o.chord
    length = np.linalg.norm(q1 - q0)
    c = np.array(Polygon(b).centroid.coords[0])
    r = o.contact_point - c
    return -length * o.normal, -length * (r[0] * o.normal[1] - r[1] * o.normal[0])


def _gradient_errors(a, b, rule, h):
    a, b = a - a[0], b - a[0]  # near the origin, where shapely's differences keep their digits
    (g, turn), (pg, pturn) = _area_gradient(a, b, h), _predicted(a, b, rule)
    scale = np.linalg.norm(g)
    return np.linalg.norm(pg - g) / scale, abs(pturn - turn) / (scale * np.sqrt(Polygon(b).area))


def test_with_two_crossings_both_rules_give_the_same_bits():
    seen = 0
    for a, b, _ in _random_pairs(11, 600):
        o, g = hf.geometry.overlap(a, b), hf.geometry.overlap(a, b, "area_gradient")
        if o is None or _crossings(a, b) != 2:
            continue
        seen += 1
        assert o.area == g.area and np.array_equal(o.normal, g.normal)
        assert np.array_equal(o.contact_point, g.contact_point) and np.array_equal(o.chord, g.chord)
    assert seen > 100


def test_area_gradient_is_the_gradient_of_the_overlap_area_on_random_pairs():
    checked, farthest_worst = 0, 0.0
    for a, b, size in _random_pairs(5, 3000):
        if hf.geometry.overlap(a, b) is None or _crossings(a, b) <= 2:
            continue
        if Polygon(a).intersection(Polygon(b)).area < 1e-3 * size * size:
            continue  # slivers: the finite difference would need a step below shapely's rounding
        checked += 1
        translation, turn = _gradient_errors(a, b, "area_gradient", 1e-6 * size)
        assert translation < 1e-4 and turn < 1e-4, (translation, turn, a.tolist(), b.tolist())
        farthest_worst = max(farthest_worst, _gradient_errors(a, b, "farthest_pair", 1e-6 * size)[0])
    assert checked >= 30, checked
    # The check can fail: the farthest pair is not the gradient once there are more than two.
    assert farthest_worst > 0.05, farthest_worst


def test_where_a_corner_grazes_a_side_the_area_gradient_chord_is_continuous():
    # Move the neighbour along its side's normal so that the sliver's corner passes through it.
    side = NEIGHBOUR[4] - NEIGHBOUR[3]
    normal = np.array([side[1], -side[0]]) / np.linalg.norm(side)
    shifts = np.linspace(-4e-3, 4e-3, 81)
    rows = []
    for s in shifts:
        b = NEIGHBOUR + s * normal
        many = _crossings(SLIVER, b) > 2
        o, g = hf.geometry.overlap(SLIVER, b), hf.geometry.overlap(SLIVER, b, "area_gradient")
        if many:
            translation, turn = _gradient_errors(SLIVER, b, "area_gradient", 1e-7)
            assert translation < 1e-4 and turn < 1e-4, (s, translation, turn)
        rows.append((many, o.normal, g.normal, o.contact_point, g.contact_point))
    assert any(r[0] for r in rows) and not all(r[0] for r in rows), "the sweep crosses the graze"
    step = shifts[1] - shifts[0]
    turn_of = lambda k: [np.linalg.norm(rows[i + 1][k] - rows[i][k]) for i in range(len(rows) - 1)]
    # area gradient: the normal turns and the point moves by O(step) between neighbouring shifts;
    # the farthest pair jumps where the crossings change (measured: 0.030 rad, 0.22 m).
    assert max(turn_of(2)) < 5 * step and max(turn_of(4)) < 5 * step
    assert max(turn_of(1)) > 0.01 and max(turn_of(3)) > 0.1


def test_an_unknown_chord_rule_is_a_one_line_error_naming_the_choices():
    with pytest.raises(ValueError, match="chord: must be farthest_pair or area_gradient"):
        hf.geometry.overlap(SLIVER, NEIGHBOUR, "middle")
    with pytest.raises(Exception, match="contact_chord"):
        hf.Simulation(hf.scenario("quick").replace(contact_chord="middle"))
