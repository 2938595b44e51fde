"""Leak-off (Eqs. 10-13) from Python: the unit solve ``hf.leakoff.conductance`` against the exact
annulus solution, conservation, an independent scipy solve of the same 5-point problem, and the
pore-pressure field of a leak-off simulation. Numbers measured: docs/fluid_validation_notes.md."""
from __future__ import annotations

import numpy as np
import pytest

import hydrofrac as hf

pytest.importorskip("hydrofrac._core")

A_IN, R_OUT, CENTRE = 5.0, 40.0, 50.0
DOMAIN = (0.0, 0.0, 100.0, 100.0)


def circle(a: float = A_IN, n: int = 400, c: float = CENTRE) -> np.ndarray:
    th = np.linspace(0.0, 2.0 * np.pi, n, endpoint=False)
    return np.c_[c + a * np.cos(th), c + a * np.sin(th)]


def exact_conductance(a: float = A_IN, R: float = R_OUT) -> float:
    """Unit pore pressure 1 on r = a, 0 on r = R: flux 2 pi / ln(R / a) per unit k/mu and height."""
    return 2.0 * np.pi / np.log(R / a)


@pytest.fixture(scope="module")
def annulus_solutions():
    return {h: hf.leakoff.conductance(circle(), DOMAIN, h, outer_radius=R_OUT) for h in (2.0, 1.0, 0.5)}


def test_annulus_matches_exact_solution_and_converges(annulus_solutions):
    exact = exact_conductance()
    err = {h: abs(s.conductance / exact - 1.0) for h, s in annulus_solutions.items()}
    # measured: 4.2 % (h = 2 m), 2.4 % (1 m), 1.2 % (0.5 m): first order (staircase boundary)
    assert err[0.5] < 0.03
    assert err[2.0] > err[1.0] > err[0.5]
    assert err[1.0] / err[0.5] > 1.6  # about 2: first-order convergence
    for s in annulus_solutions.values():
        assert s.conductance > exact  # the rasterised hole covers the circle: slightly larger


def test_flux_out_equals_flux_in(annulus_solutions):
    for s in annulus_solutions.values():
        assert abs(s.outer_flux - s.conductance) <= 1e-8 * s.conductance
    rect = hf.leakoff.conductance(circle(), DOMAIN, 1.0)  # rectangular outer edge
    assert abs(rect.outer_flux - rect.conductance) <= 1e-8 * rect.conductance


def _scipy_unit_field(mask: np.ndarray, extent, outer_radius=None) -> tuple[np.ndarray, float]:
    """The same discrete problem solved independently: u = 1 on fluid nodes, 0 on the grid edge
    (and outside the circle), 5-point Laplacian elsewhere. Returns (field, conductance)."""
    sp = pytest.importorskip("scipy.sparse")
    spla = pytest.importorskip("scipy.sparse.linalg")
    ny, nx = mask.shape
    x0, y0, x1, y1 = extent
    xs, ys = np.linspace(x0, x1, nx), np.linspace(y0, y1, ny)
    X, Y = np.meshgrid(xs, ys)
    outer = np.zeros_like(mask)
    outer[0, :] = outer[-1, :] = outer[:, 0] = outer[:, -1] = True
    if outer_radius is not None:
        cx, cy = 0.5 * (x0 + x1), 0.5 * (y0 + y1)
        outer |= (X - cx) ** 2 + (Y - cy) ** 2 >= outer_radius**2
    fluid = mask & ~outer
    free = ~(fluid | outer)
    index = -np.ones(mask.shape, dtype=np.int64)
    index[free] = np.arange(int(free.sum()))
    rows, cols, vals = [], [], []
    rhs = np.zeros(int(free.sum()))
    for j, i in zip(*np.nonzero(free)):
        k = index[j, i]
        rows.append(k), cols.append(k), vals.append(4.0)
        for dj, di in ((0, 1), (0, -1), (1, 0), (-1, 0)):
            jj, ii = j + dj, i + di
            if free[jj, ii]:
                rows.append(k), cols.append(index[jj, ii]), vals.append(-1.0)
            elif fluid[jj, ii]:
                rhs[k] += 1.0
    n = len(rhs)
    A = sp.csc_matrix((vals, (rows, cols)), shape=(n, n))
    u = np.zeros(mask.shape)
    u[fluid] = 1.0
    u[free] = spla.spsolve(A, rhs)
    # conductance: sum over links fluid -> non-fluid of (1 - u)
    G = 0.0
    for j, i in zip(*np.nonzero(fluid)):
        for dj, di in ((0, 1), (0, -1), (1, 0), (-1, 0)):
            if not fluid[j + dj, i + di]:
                G += 1.0 - u[j + dj, i + di]
    return u, G


@pytest.mark.parametrize("outer_radius", [None, 12.0])
def test_scipy_solve_of_the_same_problem_agrees(outer_radius):
    # a small grid: a 4 m x 1 m slot with a bump, not symmetric, in a 30 m square
    xy = np.array([[11.3, 14.6], [18.7, 14.9], [19.2, 15.8], [12.1, 15.6]])
    dom = (0.0, 0.0, 30.0, 30.0)
    s = hf.leakoff.conductance(xy, dom, 0.5, outer_radius=outer_radius)
    u, G = _scipy_unit_field(s.mask, s.extent, outer_radius)
    assert s.field.shape == s.mask.shape == u.shape
    assert np.max(np.abs(s.field - u)) < 1e-10
    assert abs(s.conductance - G) < 1e-10 * G
    assert s.mask.sum() > 10


def test_pore_pressure_of_a_leakoff_simulation():
    p0, p_res, h = 20e6, 6.9e6, 2.0
    cfg = hf.Config().replace(nx=10, ny=10, cell=4.8, fluid_model="constant", p0=p0, leakoff=True,
                              leakoff_spacing=h, leakoff_every=50, reservoir_pressure=p_res,
                              threshold_tensile=1.0, threshold_shear=1.0, threshold_angle=1.0)
    sim = hf.Simulation(cfg)
    sim.step(120)
    field, extent = sim.pore_pressure()
    field = np.asarray(field)
    p = sim.pressure
    assert p == pytest.approx(p0)
    assert np.all(field >= p_res - 1e-6 * p) and np.all(field <= p + 1e-6 * p)
    # edge nodes at the reservoir pressure, fracture nodes at p
    assert np.allclose(np.r_[field[0], field[-1], field[:, 0], field[:, -1]], p_res, rtol=0, atol=1e-6)
    unit = hf.leakoff.conductance(sim.fracture_boundary(), cfg.domain, h)
    assert unit.field.shape == field.shape
    assert tuple(extent) == pytest.approx(unit.extent)
    assert np.max(np.abs(field - (p_res + (p - p_res) * unit.field))) < 1e-8 * p
    assert np.all(field[unit.mask] == pytest.approx(p, rel=1e-12))
    # the loss rate the core integrates is h (k / mu) (p - p_res) G of that unit problem
    rate = hf.leakoff.q_lost(unit, p, p_res, cfg.thickness, cfg.permeability, cfg.viscosity)
    assert sim.q_lost == pytest.approx(rate, rel=1e-9)
    assert sim.lost_volume > 0
