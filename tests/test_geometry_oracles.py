"""Independent oracles for the core's geometry: the convex overlap against shapely,
near-touching Voronoi neighbours (area ~ side x depth, no jump), and the tessellation against
scipy's Voronoi diagram of the same sites (mirrored across the domain edges)."""
from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

shapely = pytest.importorskip("shapely")
spatial = pytest.importorskip("scipy.spatial")
pytest.importorskip("hydrofrac._core")

from shapely.geometry import Polygon, box  # noqa: E402

import hydrofrac as hf  # noqa: E402

EPS = np.finfo(float).eps


# ------------------------------------------------------------------ helpers
def _hull(pts: np.ndarray) -> np.ndarray:
    """Andrew's monotone chain: CCW convex hull without collinear points."""
    p = sorted(map(tuple, pts.tolist()))

    def half(seq):
        out = []
        for q in seq:
            while len(out) >= 2 and ((out[-1][0] - out[-2][0]) * (q[1] - out[-2][1])
                                     - (out[-1][1] - out[-2][1]) * (q[0] - out[-2][0])) <= 0:
                out.pop()
            out.append(q)
        return out

    lower, upper = half(p), half(reversed(p))
    return np.array(lower[:-1] + upper[:-1])


def _convex_polygon(rng: np.random.Generator, center: np.ndarray, size: float) -> np.ndarray:
    """CCW convex hull of random points, 3..12 vertices, roughly ``size`` across."""
    while True:
        n = int(rng.integers(3, 13))
        if rng.random() < 0.5:  # points on a random rotated ellipse: all of them hull vertices
            ang = rng.uniform(0.0, 2 * np.pi, n)
            ax = size * rng.uniform(0.2, 0.5, 2)
            rot = rng.uniform(0, np.pi)
            pts = np.c_[ax[0] * np.cos(ang), ax[1] * np.sin(ang)]
            c, s = np.cos(rot), np.sin(rot)
            pts = pts @ np.array([[c, s], [-s, c]])
        else:  # random cloud: fewer hull vertices
            pts = rng.uniform(-0.5, 0.5, (n + 3, 2)) * size * rng.uniform(0.3, 1.0, 2)
        v = _hull(pts)
        if 3 <= len(v) <= 12 and hf.geometry.polygon_area(v) > 1e-6 * size * size:
            return v + center


def _random_pairs(seed: int, n: int):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        size = 10.0 ** rng.uniform(-2, 2)
        far = rng.random() < 0.4
        origin = rng.uniform(-1.0, 1.0, 2) * (1e3 if far else 10.0 * size)
        if far:
            origin += np.sign(origin) * 1e3  # |coordinates| ~ 1e3 .. 2e3
        a = _convex_polygon(rng, origin, size)
        shift = rng.normal(0.0, 0.25, 2) * size  # mostly overlapping, some apart
        b = _convex_polygon(rng, origin + shift, size * rng.uniform(0.3, 1.5))
        yield a, b, size


def _on_segment_distance(p, q0, q1) -> float:
    d = q1 - q0
    t = np.clip(np.dot(p - q0, d) / np.dot(d, d), 0.0, 1.0)
    return float(np.linalg.norm(p - (q0 + t * d)))


def _centroid(xy: np.ndarray) -> np.ndarray:
    c = Polygon(xy).centroid
    return np.array([c.x, c.y])


# ------------------------------------------------------------------ overlap vs shapely
N_PAIRS = 14_000


@pytest.fixture(scope="module")
def overlap_survey():
    rows = []
    for a, b, size in _random_pairs(20240601, N_PAIRS):
        rows.append((a, b, size, hf.geometry.overlap(a, b)))
    pa = np.array([Polygon(r[0]) for r in rows], dtype=object)
    pb = np.array([Polygon(r[1]) for r in rows], dtype=object)
    refs = shapely.area(shapely.intersection(pa, pb))
    return rows, np.asarray(refs)


def _exact_overlap_area(a: np.ndarray, b: np.ndarray) -> Fraction:
    """Exact area of the intersection of two convex CCW polygons with float vertices
    (Sutherland-Hodgman in rational arithmetic): the arbiter where shapely and the core differ."""
    out = [(Fraction(x), Fraction(y)) for x, y in a.tolist()]
    clip = [(Fraction(x), Fraction(y)) for x, y in b.tolist()]
    for k in range(len(clip)):
        (px, py), (qx, qy) = clip[k], clip[(k + 1) % len(clip)]
        inp, out = out, []
        for i in range(len(inp)):
            c, n = inp[i], inp[(i + 1) % len(inp)]
            sc = (qx - px) * (c[1] - py) - (qy - py) * (c[0] - px)
            sn = (qx - px) * (n[1] - py) - (qy - py) * (n[0] - px)
            if sc >= 0:
                out.append(c)
            if (sc > 0 > sn) or (sc < 0 < sn):
                t = sc / (sc - sn)
                out.append((c[0] + t * (n[0] - c[0]), c[1] + t * (n[1] - c[1])))
        if not out:
            return Fraction(0)
    m = len(out)
    return sum(out[i][0] * out[(i + 1) % m][1] - out[(i + 1) % m][0] * out[i][1] for i in range(m)) / 2


def test_overlap_area_matches_shapely_on_random_convex_pairs(overlap_survey):
    rows, refs = overlap_survey
    n_overlapping = int(np.sum(refs > 0))
    assert n_overlapping >= 10_000, n_overlapping
    worst_rel, worst_exact, arbitrated = 0.0, 0.0, 0
    for (a, b, size, o), ref in zip(rows, refs):
        area = 0.0 if o is None else o.area
        err = abs(area - ref)
        if ref > 0:
            worst_rel = max(worst_rel, err / ref)
        if err <= max(1e-9 * ref, 1e-12 * size * size):
            continue
        # Disagreement: shapely works in absolute coordinates, so at |x| ~ 1e3 its own rounding
        # (~eps |x| size) can exceed 1e-9 of a small overlap. The exact rational area decides;
        # the core must be the one that is right, to 1e-12.
        arbitrated += 1
        exact = float(_exact_overlap_area(a, b))
        assert abs(area - exact) <= max(1e-12 * exact, 1e-14 * size * size), (area, exact, ref, a.tolist(), b.tolist())
        assert abs(ref - exact) > abs(area - exact)
        worst_exact = max(worst_exact, abs(area - exact) / exact)
    print(f"\noverlap vs shapely: {len(rows)} pairs, {n_overlapping} overlapping, max rel diff "
          f"{worst_rel:.3e}; {arbitrated} pairs beyond 1e-9 arbitrated exactly (shapely wrong, "
          f"core within {worst_exact:.1e} of exact)")
    assert arbitrated < 0.01 * len(rows)


def test_overlap_area_matches_exact_rational_area_on_a_sample(overlap_survey):
    rows, refs = overlap_survey
    rng = np.random.default_rng(3)
    worst = 0.0
    for i in rng.choice(np.flatnonzero(refs > 0), 200, replace=False):
        a, b, size, o = rows[i]
        exact = float(_exact_overlap_area(a, b))
        assert o is not None
        worst = max(worst, abs(o.area - exact) / exact)
    print(f"\noverlap vs exact rational area (200 pairs): max rel error {worst:.3e}")
    assert worst < 1e-12


def test_overlap_none_where_shapely_gives_zero(overlap_survey):
    rows, refs = overlap_survey
    apart = [(r, ref) for r, ref in zip(rows, refs) if ref == 0.0]
    assert len(apart) >= 500, len(apart)
    for (a, b, size, o), _ in apart:
        assert o is None or o.area <= 1e-12 * size * size, (o, a.tolist(), b.tolist())


def test_overlap_contact_point_and_normal(overlap_survey):
    rows, _ = overlap_survey
    n_chord = 0
    for a, b, size, o in rows:
        if o is None:
            continue
        assert np.all(np.isfinite(o.contact_point)) and np.all(np.isfinite(o.normal))
        assert abs(np.linalg.norm(o.normal) - 1.0) < 1e-12
        assert np.dot(o.normal, _centroid(b) - _centroid(a)) > 0.0
        if o.chord is None:
            continue
        n_chord += 1
        q0, q1 = o.chord
        chord_len = np.linalg.norm(q1 - q0)
        assert chord_len > 0
        assert _on_segment_distance(o.contact_point, q0, q1) <= 1e-9 * size + 64 * EPS * np.abs(q0).max()
        # the returned chord ends are rounded to the ulp of their absolute coordinates
        assert abs(np.dot(o.normal, (q1 - q0) / chord_len)) < 1e-9 + 64 * EPS * np.abs(q0).max() / chord_len
    assert n_chord > 0.9 * sum(o is not None for *_, o in rows)


def test_overlap_is_symmetric_in_area():
    for a, b, size in _random_pairs(7, 500):
        oab, oba = hf.geometry.overlap(a, b), hf.geometry.overlap(b, a)
        if oab is None or oba is None:
            assert (oab is None or oab.area <= 1e-12 * size**2) and (oba is None or oba.area <= 1e-12 * size**2)
            continue
        assert oab.area == pytest.approx(oba.area, rel=1e-9, abs=1e-12 * size**2)
        assert np.dot(oab.normal, oba.normal) < 0


# ------------------------------------------------------------------ near-touching neighbours
def _shared_sides(cells, min_len):
    """(i, j, p, q) for cells i < j sharing the side p-q (identical vertex coordinates)."""
    index = {}
    for i, c in enumerate(cells):
        for k in range(len(c)):
            key = (tuple(c[k]), tuple(c[(k + 1) % len(c)]))
            index[key] = (i, k)
    out = []
    for (p, q), (i, _) in index.items():
        other = index.get((q, p))  # CCW neighbours traverse a shared side in opposite senses
        if other is not None and i < other[0]:
            p_, q_ = np.array(p), np.array(q)
            if np.linalg.norm(q_ - p_) > min_len:
                out.append((i, other[0], p_, q_))
    return out


DEPTHS = [10.0 ** -k for k in range(13, 5, -1)]  # 1e-13 .. 1e-6 m


@pytest.mark.parametrize("seed", [1, 5])
def test_near_touching_neighbours_area_is_side_times_depth(seed):
    cell = 4.8
    _, cells = hf.geometry.tessellate(6, 6, cell, seed)
    sides = _shared_sides(cells, 0.05 * cell)
    assert len(sides) >= 50
    worst = 0.0
    for i, j, p, q in sides:
        a, b = cells[i], cells[j]
        side = float(np.linalg.norm(q - p))
        t = (q - p) / side
        n = np.array([t[1], -t[0]])  # outward normal of a's (CCW) side p->q: points into b
        assert np.dot(n, _centroid(b) - _centroid(a)) > 0
        o0 = hf.geometry.overlap(a, b)
        assert o0 is None or o0.area < 1e-12 * side, (seed, i, j, o0)
        areas = []
        for depth in DEPTHS:
            b_pushed = b - depth * n
            o = hf.geometry.overlap(a, b_pushed)
            assert o is not None, (seed, i, j, depth)
            ratio = o.area / (side * depth)
            worst = max(worst, abs(ratio - 1.0))
            assert abs(ratio - 1.0) < 0.05, (seed, i, j, depth, ratio)
            assert np.dot(o.normal, n) > 0.999, (seed, i, j, depth, o.normal, n)
            areas.append(o.area)
        areas = np.array(areas)
        assert np.all(np.diff(areas) > 0), (seed, i, j, areas)
        steps = areas[1:] / areas[:-1]
        assert np.all(np.abs(steps / 10.0 - 1.0) < 0.1), (seed, i, j, steps)
    print(f"\nseed {seed}: {len(sides)} shared sides, max |area/(side depth) - 1| = {worst:.3e}")


def test_near_touching_far_from_origin_against_rounded_displacement():
    """Shifted by (100, 60) m the pushed distance is rounded to the coordinates' ulp; compare
    with side x the actual mean displacement of the two shared vertices."""
    cell = 4.8
    _, cells = hf.geometry.tessellate(6, 6, cell, 3)
    off = np.array([100.0, 60.0])
    cells = [c + off for c in cells]
    sides = _shared_sides(cells, 0.05 * cell)
    assert len(sides) >= 50
    for i, j, p, q in sides:
        a, b = cells[i], cells[j]
        side = float(np.linalg.norm(q - p))
        t = (q - p) / side
        n = np.array([t[1], -t[0]])
        kp = int(np.flatnonzero((b == p).all(axis=1))[0])
        kq = int(np.flatnonzero((b == q).all(axis=1))[0])
        for depth in DEPTHS:
            b_pushed = b - depth * n
            actual = -0.5 * (np.dot(b_pushed[kp] - b[kp], n) + np.dot(b_pushed[kq] - b[kq], n))
            if actual <= 0:
                continue
            o = hf.geometry.overlap(a, b_pushed)
            assert o is not None, (i, j, depth)
            assert o.area / (side * actual) == pytest.approx(1.0, abs=0.05), (i, j, depth)


# ------------------------------------------------------------------ tessellation vs scipy
def _scipy_cells(sites: np.ndarray, x1: float, y1: float) -> list:
    """Voronoi cells of ``sites`` in [0, x1] x [0, y1]: mirror the sites across the four edges
    (the bisector of a site and its image is the edge), take scipy's bounded regions."""
    mirrored = [sites,
                np.c_[-sites[:, 0], sites[:, 1]], np.c_[2 * x1 - sites[:, 0], sites[:, 1]],
                np.c_[sites[:, 0], -sites[:, 1]], np.c_[sites[:, 0], 2 * y1 - sites[:, 1]]]
    vor = spatial.Voronoi(np.vstack(mirrored))
    domain = box(0.0, 0.0, x1, y1)
    out = []
    for i in range(len(sites)):
        region = vor.regions[vor.point_region[i]]
        assert region and -1 not in region, f"site {i}: unbounded scipy region"
        out.append(Polygon(vor.vertices[region]).convex_hull.intersection(domain))
    return out


@pytest.mark.parametrize("nx, ny, seed", [(12, 9, 1), (20, 20, 42), (1, 5, 3)])
def test_tessellation_matches_scipy_voronoi(nx, ny, seed):
    cell = 4.8
    sites, cells = hf.geometry.tessellate(nx, ny, cell, seed)
    assert sites.shape == (nx * ny, 2) and len(cells) == nx * ny
    x1, y1 = nx * cell, ny * cell
    ref = _scipy_cells(sites, x1, y1)
    worst = 0.0
    for i, (c, r) in enumerate(zip(cells, ref)):
        assert c.ndim == 2 and c.shape[1] == 2 and len(c) >= 3
        assert hf.geometry.polygon_area(c) > 0, f"cell {i} not CCW"
        poly = Polygon(c)
        assert poly.is_valid
        assert poly.contains(shapely.geometry.Point(sites[i])), f"cell {i} misses its site"
        diff = poly.symmetric_difference(r).area
        worst = max(worst, diff / cell**2)
        assert diff < 1e-9 * cell**2, (i, diff)
    print(f"\n{nx}x{ny} seed {seed}: max symmetric difference vs scipy = {worst:.3e} cell^2")
    # the cells tile the domain: areas sum to it, and their union is the domain
    areas = np.array([hf.geometry.polygon_area(c) for c in cells])
    assert areas.sum() == pytest.approx(nx * ny * cell**2, rel=1e-12)
    union = shapely.union_all([Polygon(c) for c in cells])
    assert union.symmetric_difference(box(0, 0, x1, y1)).area < 1e-9 * cell**2
    # every vertex inside the closed domain
    allv = np.vstack(cells)
    assert allv.min() >= 0.0 and np.all(allv.max(axis=0) <= [x1, y1])


def test_tessellation_reproducible_and_seeded():
    s1, c1 = hf.geometry.tessellate(10, 7, 4.8, 11)
    s2, c2 = hf.geometry.tessellate(10, 7, 4.8, 11)
    assert np.array_equal(s1, s2)
    assert len(c1) == len(c2) and all(np.array_equal(a, b) for a, b in zip(c1, c2))
    s3, c3 = hf.geometry.tessellate(10, 7, 4.8, 12)
    assert not np.array_equal(s1, s3)
    assert any(a.shape != b.shape or not np.array_equal(a, b) for a, b in zip(c1, c3))


@pytest.mark.parametrize("nx, ny, cell, seed", [(12, 9, 4.8, 1), (30, 30, 1.0, 9), (1, 1, 2.5, 3)])
def test_one_site_per_lattice_square(nx, ny, cell, seed):
    sites, _ = hf.geometry.tessellate(nx, ny, cell, seed)
    ix = np.floor(sites[:, 0] / cell).astype(int)
    iy = np.floor(sites[:, 1] / cell).astype(int)
    assert np.all((0 <= ix) & (ix < nx) & (0 <= iy) & (iy < ny))
    assert len(set(zip(ix.tolist(), iy.tolist()))) == nx * ny  # one per square
    # row-major order (the site of lattice cell (ix, iy) is number iy*nx + ix)
    assert np.array_equal(iy * nx + ix, np.arange(nx * ny))
    # jittered: not the lattice centres
    assert np.abs(sites - (np.c_[ix, iy] + 0.5) * cell).max() > 0.01 * cell


def test_side_orientation_against_regular_polygons_and_squares():
    # A regular 4096-gon has sides of every direction in equal length: the isotropic values,
    # 0.5 near the axes and the mean |sin| over [0, 45 deg], (1 - cos 45 deg) / (pi / 4).
    t = np.linspace(0.0, 2 * np.pi, 4096, endpoint=False) + 0.1
    circle = hf.geometry.side_orientation([np.c_[np.cos(t), np.sin(t)]])
    assert abs(circle.near_axes - 0.5) < 1e-3
    assert abs(circle.zigzag - (1 - np.cos(np.pi / 4)) / (np.pi / 4)) < 1e-3
    # Squares have every side on an axis and no zigzag; a square turned by 30 degrees has none
    # near the axes and every x-ish side at 30 degrees.
    squares = [np.array([[0, 0], [1, 0], [1, 1], [0, 1]], float) + [i, j] for i in range(3) for j in range(3)]
    s = hf.geometry.side_orientation(squares)
    assert (s.near_axes, s.zigzag) == (1.0, 0.0)
    c, d = np.cos(np.pi / 6), np.sin(np.pi / 6)
    turned = hf.geometry.side_orientation([np.array([[0, 0], [c, d], [c - d, d + c], [-d, c]])])
    assert turned.near_axes == 0.0 and abs(turned.zigzag - 0.5) < 1e-12


def test_side_orientation_isotropic_at_the_papers_jitter_and_axis_bound_below_it():
    # The paper's lattice (one site uniformly in each square) gives crack faces of every
    # orientation, nearly as an isotropic one; a smaller jitter gathers the sides along the
    # lattice axes (docs/CALIBRATION.md, Fig. 9), so it cannot serve as a smoother isotropic rock.
    for seed in (1, 2, 3):
        paper = hf.geometry.side_orientation(hf.geometry.tessellate(30, 30, 4.8, seed).cells).near_axes
        half = hf.geometry.side_orientation(hf.geometry.tessellate(30, 30, 4.8, seed, jitter=0.5).cells).near_axes
        assert abs(paper - 0.5) < 0.06, paper
        assert half > 0.75, half
