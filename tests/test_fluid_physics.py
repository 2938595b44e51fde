"""Fluid physics checks from Python: the measured elastic moduli of the lattice,
Sneddon's pressurised crack, the stress anisotropy of Fig. 8 (bottom), the column and injection
laws, wet sides only through broken beams, breakthrough. Numbers: docs/fluid_validation_notes.md.

Runtime about 1 min on 2 cores (every simulation is small; settling ramps are shortened)."""
from __future__ import annotations

import numpy as np
import pytest

import hydrofrac as hf

pytest.importorskip("hydrofrac._core")

UNBREAKABLE = dict(threshold_tensile=1.0, threshold_shear=1.0, threshold_angle=1.0)
WEAK = dict(threshold_tensile=1e-3, threshold_shear=1e-3, threshold_angle=1e-3)


def run_until_stopped(sim: hf.Simulation, max_steps: int, chunk: int = 200) -> int:
    done = 0
    while sim.phase != "stopped" and done < max_steps:
        done += sim.step(min(chunk, max_steps - done))
    return done


def settle(sim: hf.Simulation, max_steps: int = 100_000, chunk: int = 100) -> None:
    done = 0
    while sim.phase == "settling":
        assert done < max_steps, "did not settle"
        done += sim.step(chunk)


# ------------------------------------------------------------------ elastic moduli
MODULI_CFG = hf.Config().replace(nx=20, ny=20, cell=4.8, stress_ramp_time=0.2)


@pytest.fixture(scope="module")
def moduli():
    return {stress: hf.calibrate.elastic_moduli(MODULI_CFG, stress=stress) for stress in (5e6, 10e6)}


def test_elastic_moduli_positive_and_of_the_order_of_E(moduli):
    m = moduli[10e6]
    assert isinstance(m, hf.calibrate.ElasticModuli)
    assert m.strain_x < 0 < m.strain_y  # compression along x, free lateral expansion
    E = MODULI_CFG.young_modulus
    assert 0.3 * E < m.E_plane < 5.0 * E  # measured about 2.1 E
    assert 0.0 < m.nu < 1.0  # the 2D Poisson ratio is bounded by 1
    assert m.E_plane == pytest.approx(10e6 / abs(m.strain_x))
    assert m.nu == pytest.approx(-m.strain_y / m.strain_x)


def test_elastic_moduli_linear_and_reproducible(moduli):
    a, b = moduli[5e6], moduli[10e6]
    assert a.E_plane == pytest.approx(b.E_plane, rel=0.02)
    assert a.nu == pytest.approx(b.nu, rel=0.02)
    again = hf.calibrate.elastic_moduli(MODULI_CFG, stress=10e6)
    assert again == b  # deterministic


def test_elastic_moduli_other_seed_within_ten_percent(moduli):
    other = hf.calibrate.elastic_moduli(MODULI_CFG.replace(seed=7), stress=10e6)
    assert other.E_plane == pytest.approx(moduli[10e6].E_plane, rel=0.10)
    assert other.nu == pytest.approx(moduli[10e6].nu, rel=0.10)


# ------------------------------------------------------------------ anisotropy, column law, wet sides
def _segment_distance(w: np.ndarray, s: np.ndarray) -> np.ndarray:
    """(W, S) distance between the segments w (W, 4) and s (S, 4), orientation-free: the larger
    endpoint distance of the better of the two pairings."""
    def d(a, b):
        return np.hypot(a[:, None, 0] - b[None, :, 0], a[:, None, 1] - b[None, :, 1])

    same = np.maximum(d(w[:, :2], s[:, :2]), d(w[:, 2:], s[:, 2:]))
    swap = np.maximum(d(w[:, :2], s[:, 2:]), d(w[:, 2:], s[:, :2]))
    return np.minimum(same, swap)


def _wet_side_check(sim: hf.Simulation) -> dict:
    """Every wet side is (the side of) a removed or broken beam, none is an intact one."""
    wet = np.asarray(sim.wet_sides()).reshape(-1, 4)
    b = sim.beams()
    side, intact, removed = np.asarray(b["side"]), np.asarray(b["intact"]), np.asarray(b["removed"])
    d = _segment_distance(wet, side)
    to_open = np.where(~intact[None, :], d, np.inf).min(axis=1)
    to_intact = np.where(intact[None, :], d, np.inf).min(axis=1)
    return {"n_wet": len(wet), "n_removed": int(removed.sum()), "n_broken": int((~intact & ~removed).sum()),
            "to_open": float(to_open.max()), "margin": float(np.min(to_intact - to_open))}


ANISO_CFG = hf.Config().replace(nx=20, ny=20, cell=4.8, fluid_model="column", p0=40e6,
                                stress_ramp_time=0.2, t_end=0.2, **WEAK)


def _anisotropy_run(sigma_x: float, sigma_y: float) -> dict:
    cfg = ANISO_CFG.replace(sigma_x=sigma_x, sigma_y=sigma_y)
    sim = hf.Simulation(cfg)
    settle(sim)
    assert sim.time == 0.0 and sim.n_broken == 0  # the stresses alone break nothing
    rho_g_over_S = cfg.fluid_density * cfg.gravity / cfg.column_section
    column, wet = [], []
    while sim.phase == "running":
        sim.step(50)
        column.append((sim.pressure + rho_g_over_S * sim.fracture_volume) / cfg.p0 - 1.0)
        wet.append(_wet_side_check(sim))
    ev = sim.events()
    x, y = np.asarray(ev["x"]), np.asarray(ev["y"])
    boundary = np.asarray(sim.fracture_boundary())
    return {"sim": sim, "ratio": float(np.var(x) / np.var(y)),
            "extent": float(np.ptp(boundary[:, 0]) / np.ptp(boundary[:, 1])),
            "column": np.array(column), "wet": wet, "p_end": sim.pressure, "V_end": sim.fracture_volume}


@pytest.fixture(scope="module")
def aniso():
    return {"x": _anisotropy_run(30e6, 10e6), "y": _anisotropy_run(10e6, 30e6)}


def test_fracture_elongated_along_the_largest_stress(aniso):
    # measured: var(x)/var(y) of the breaks 6.2 (sigma_x = 3 sigma_y) and 0.16 (swapped)
    x, y = aniso["x"], aniso["y"]
    assert x["sim"].n_broken > 50 and y["sim"].n_broken > 50
    assert x["ratio"] > 1.5 and x["extent"] > 1.5
    assert y["ratio"] < 1 / 1.5 and y["extent"] < 1 / 1.5


def test_breakthrough_stops_the_run_with_that_reason(aniso):
    for run in aniso.values():
        sim = run["sim"]
        assert sim.stop_reason == "breakthrough" and sim.phase == "stopped"
        assert sim.time < ANISO_CFG.t_end
        boundary = np.asarray(sim.fracture_boundary())
        x0, y0, x1, y1 = ANISO_CFG.domain
        edge = min(boundary[:, 0].min() - x0, x1 - boundary[:, 0].max(),
                   boundary[:, 1].min() - y0, y1 - boundary[:, 1].max())
        assert edge < ANISO_CFG.cell  # the fluid reached the last row of polygons
        assert sim.step(10) == 0  # a stopped run does not advance


def test_column_law_holds_along_the_run(aniso):
    for run in aniso.values():
        assert np.max(np.abs(run["column"])) < 1e-12
        assert run["p_end"] < ANISO_CFG.p0 and run["V_end"] > 0  # the fracture drew fluid


def test_wet_region_grows_only_through_broken_sides(aniso):
    for run in aniso.values():
        for w in run["wet"]:
            assert w["to_open"] < 0.15  # each wet side lies on an open (removed/broken) beam side
            assert w["margin"] > 0  # ... and is nearer to it than to any intact beam's side
            # hole: one wet side per removed beam; a crack: at most its two faces
            assert w["n_removed"] <= w["n_wet"] <= w["n_removed"] + 2 * w["n_broken"]
        assert run["wet"][-1]["n_wet"] > run["wet"][0]["n_wet"]


# ------------------------------------------------------------------ injection ramp
def test_injection_ramps_linearly_before_the_first_break():
    cfg = hf.Config().replace(nx=10, ny=10, cell=4.8, fluid_model="injection")  # Table I: no break
    sim = hf.Simulation(cfg)
    t, p = [], []
    for _ in range(30):
        sim.step(100)
        t.append(sim.time), p.append(sim.pressure)
    assert sim.n_broken == 0
    t, p = np.array(t), np.array(p)
    slope, icpt = np.polyfit(t, p, 1)
    r2 = 1.0 - np.sum((p - (slope * t + icpt)) ** 2) / np.sum((p - p.mean()) ** 2)
    expected = cfg.fluid_density * cfg.gravity * cfg.injection_rate / cfg.column_section
    assert r2 > 0.999  # measured 1 - 1e-10
    assert slope == pytest.approx(expected, rel=0.02)  # measured 0.999 (the hole's inflation takes 0.1 %)
    assert slope < expected
    assert sim.injected_volume == pytest.approx(cfg.injection_rate * sim.time, rel=1e-9)


# ------------------------------------------------------------------ Sneddon under confinement
# The lattice is bimodular (overlap repulsion between bonded neighbours only in compression), so
# the crack is loaded on top of an isotropic confinement sigma0 that keeps every bonded pair in
# compression: the incremental response is linear, with the incremental E' of elastic_moduli(...,
# confinement=sigma0). Superposition: remote compression sigma0 + face pressure p0 = sigma0 + dp
# is the uniform state sigma0 plus Sneddon's crack under the net pressure dp.
SIGMA0 = 20e6  # isotropic confinement (Pa)
NET_PRESSURE = 3e6  # dp = p0 - sigma0 (Pa)
SNEDDON_HALF = 15.0  # half-length of the cut segment (m)
SNEDDON_CFG = hf.Config().replace(nx=50, ny=50, cell=2.4, dt=5e-5, fluid_model="constant",
                                  sigma_x=SIGMA0, sigma_y=SIGMA0, p0=SIGMA0 + NET_PRESSURE,
                                  stress_ramp_time=0.1, damping=1e6, **UNBREAKABLE)


@pytest.fixture(scope="module")
def confined_moduli():
    return {s: hf.calibrate.elastic_moduli(MODULI_CFG, stress=s, confinement=SIGMA0) for s in (2.5e6, 5e6)}


def test_incremental_moduli_under_confinement_linear(confined_moduli):
    a, b = confined_moduli[2.5e6], confined_moduli[5e6]
    assert a.E_plane == pytest.approx(b.E_plane, rel=0.02)  # measured 82.63 / 82.65 GPa
    assert a.nu == pytest.approx(b.nu, rel=0.02)  # measured 0.479 / 0.479
    assert b.strain_x < 0 < b.strain_y
    assert b.E_plane == pytest.approx(5e6 / abs(b.strain_x))
    # all contacts engaged: stiffer than the unconfined compression (73.7 GPa), nu far from 0.75
    assert 75e9 < b.E_plane < 95e9 and 0.35 < b.nu < 0.6


def _face_opening(P0: np.ndarray, P1: np.ndarray, i: np.ndarray, j: np.ndarray, at: np.ndarray) -> np.ndarray:
    """Normal (y) separation at the points ``at`` (shared side midpoints) of the rigid polygons
    i and j between the states P0 and P1 ((N, 3) x, y, theta): the jump of the rigid-body
    displacement of the upper polygon over the lower one (small rotations)."""
    def disp(k):
        d = P1[k] - P0[k]
        return d[:, 1] + d[:, 2] * (at[:, 0] - P0[k, 0])
    upper = P0[i, 1] > P0[j, 1]
    return np.where(upper, disp(i) - disp(j), disp(j) - disp(i))


@pytest.fixture(scope="module")
def sneddon(confined_moduli):
    cfg = SNEDDON_CFG
    sim = hf.Simulation(cfg)
    xc, yc = 0.5 * cfg.domain[2], 0.5 * cfg.domain[3]
    settle(sim)  # the confinement; the hole is removed at t = 0
    assert sim.time == 0.0 and sim.n_broken == 0
    n_wet_hole = sim.n_wet_sides
    A_hole = sim.fracture_area
    # cut right when the fluid starts (a cut before t = 0 does not connect to the hole)
    P0 = np.asarray(sim.positions).copy()
    b = sim.beams()
    i, j, intact = np.asarray(b["i"]), np.asarray(b["j"]), np.asarray(b["intact"])
    yi, yj = P0[i, 1] - yc, P0[j, 1] - yc
    crosses = (yi * yj < 0) & intact
    x_at = P0[i, 0] + yi / np.where(crosses, yi - yj, 1.0) * (P0[j, 0] - P0[i, 0])
    expected = crosses & (np.abs(x_at - xc) < SNEDDON_HALF)  # line of centres crosses the segment
    n_cut = sim.cut(xc - SNEDDON_HALF, yc, xc + SNEDDON_HALF, yc)
    b = sim.beams()
    cut = np.asarray(b["removed"]) & intact
    initial = np.asarray(sim.fracture_boundary()).copy()
    wet = np.asarray(sim.wet_sides()).reshape(-1, 4)
    A_cut = sim.fracture_area
    areas = []
    for _ in range(5):
        sim.step(500)
        areas.append(sim.fracture_area - A_cut)
    P1 = np.asarray(sim.positions)
    # crack: tips = the x extremes of the wet loop right after the cut (the ends of the last cut
    # sides), centre between them; opening = face separation at every cut side, off the hole
    left, right = initial[:, 0].min(), initial[:, 0].max()
    a, c = 0.5 * (right - left), 0.5 * (right + left)
    side = np.asarray(b["side"])[cut]
    mid = 0.5 * (side[:, :2] + side[:, 2:])
    w = _face_opening(P0, P1, i[cut], j[cut], mid)
    hole_r = np.sqrt(A_hole / np.pi)
    off_hole = np.abs(mid[:, 0] - xc) > 1.5 * hole_r
    x, w = mid[off_hole, 0] - c, w[off_hole]
    shape = np.sqrt(np.clip(1.0 - (x / a) ** 2, 0.0, None))
    w0 = float(np.sum(w * shape) / np.sum(shape**2))  # least-squares fit w = w0 sqrt(1 - x^2/a^2)
    return {"sim": sim, "n_cut": n_cut, "expected": expected, "cut": cut, "n_wet_hole": n_wet_hole,
            "wet": wet, "yc": yc, "a": a, "c": c, "E": confined_moduli[5e6].E_plane, "w0": w0, "w": w,
            "shape": shape, "dA": areas[-1], "areas": np.array(areas), "dp": NET_PRESSURE}


def test_cut_opens_a_wet_crack_along_the_line(sneddon):
    s = sneddon
    assert s["n_cut"] == s["expected"].sum() > 20  # measured 26
    assert np.array_equal(s["cut"], s["expected"])  # exactly the beams whose line of centres crosses
    assert s["sim"].n_broken == 0  # cut beams are removed, not broken
    # every cut beam wets its two faces, and the wet sides follow the line
    assert len(s["wet"]) == s["n_wet_hole"] + 2 * s["n_cut"]  # measured 6 + 52
    ymid = 0.5 * (s["wet"][:, 1] + s["wet"][:, 3])
    assert np.all(np.abs(ymid - s["yc"]) < SNEDDON_CFG.cell)


def test_sneddon_setup(sneddon):
    assert 0.85 * SNEDDON_HALF < sneddon["a"] < 1.15 * SNEDDON_HALF  # measured 14.38 m
    areas = sneddon["areas"]
    assert abs(areas[-1] - areas[-2]) < 1e-3 * areas[-1]  # static equilibrium reached


def test_sneddon_maximum_opening(sneddon):
    s = sneddon
    expected = hf.models.sneddon_max_width(s["a"], s["dp"], s["E"])
    assert s["w0"] == pytest.approx(expected, rel=0.15)  # measured 1.03
    # and the profile is elliptical: the fit leaves a moderate residual (measured 14 %)
    assert np.sqrt(np.mean((s["w"] - s["w0"] * s["shape"]) ** 2)) < 0.2 * s["w0"]


def test_sneddon_area(sneddon):
    s = sneddon
    expected = hf.models.sneddon_area(s["a"], s["dp"], s["E"])
    assert s["dA"] == pytest.approx(expected, rel=0.15)  # measured 1.11 (the hole's inflation included)
