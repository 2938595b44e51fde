//! The sealed well's wall (`LeakoffSolver::seal`): no flux through it, the discrete problem
//! against an independent relaxation with mirrored (Neumann) links, conservation, pockets, and
//! the transient problem with a seal.

use super::*;
use std::f64::consts::PI;

const DOMAIN: [f64; 4] = [0.0, 0.0, 60.0, 60.0];
const CENTER: Vec2 = Vec2 { x: 30.0, y: 30.0 };

fn disc(center: Vec2, r: f64) -> Vec<Vec2> {
    (0..48).map(|k| center + r * Vec2::new((k as f64 * PI / 24.0).cos(), (k as f64 * PI / 24.0).sin())).collect()
}

/// The well (radius 2.7 m) with a straight crack leaving it to `tip`.
fn well_and_crack(tip: Vec2) -> Vec<Vec<Vec2>> {
    vec![disc(CENTER, 2.7), vec![CENTER, tip]]
}

/// Crack tips: along a grid row, and oblique, so that fluid nodes that are also sealed sit next
/// to free nodes (a link the flux sums must drop).
const TIPS: [Vec2; 2] = [Vec2 { x: 50.0, y: 30.0 }, Vec2 { x: 50.0, y: 37.3 }];

fn sealed_solver(spacing: f64) -> LeakoffSolver {
    let mut s = LeakoffSolver::new(DOMAIN, spacing, OuterBoundary::Rectangle).unwrap();
    s.seal(&disc(CENTER, 2.7)).unwrap();
    s
}

/// The sealed well with the crack to `tip` solved on the 1 m grid.
fn sealed_with_crack(tip: Vec2) -> LeakoffSolver {
    let mut s = sealed_solver(1.0);
    s.update(&well_and_crack(tip)).unwrap();
    s
}

#[test]
fn a_sealed_well_alone_loses_nothing() {
    let mut s = sealed_solver(1.0);
    assert!(s.is_sealed());
    s.update(&[disc(CENTER, 2.7)]).unwrap();
    assert_eq!(s.conductance(), 0.0);
    assert_eq!(s.outer_flux(), 0.0);
    // The fluid region is still reported (the map shows the well), only it does not leak.
    assert!(s.fluid_count() > 0);
    let mut open = LeakoffSolver::new(DOMAIN, 1.0, OuterBoundary::Rectangle).unwrap();
    open.update(&[disc(CENTER, 2.7)]).unwrap();
    assert!(open.conductance() > 1.0, "the open well leaks: G = {}", open.conductance());
}

#[test]
fn the_seal_covers_the_wall_and_one_ring_and_never_the_outer_boundary() {
    let s = sealed_solver(1.0);
    let g = s.grid();
    let inside = rasterize_fluid(&g, &[disc(CENTER, 2.7)]).unwrap();
    for p in 0..g.len() {
        let near = inside[p] || neighbours(&g, p).any(|q| inside[q]);
        assert_eq!(s.sealed_mask()[p], near, "node {p}");
        assert!(!(s.sealed_mask()[p] && s.outer_mask()[p]));
    }
}

/// The same discrete problem by successive over-relaxation, written without the solver's
/// matrix: a link to a sealed node is replaced by its mirror image (a ghost node carrying the
/// free node's own value, i.e. zero normal gradient); open fluid nodes at 1, outer nodes at 0.
fn relaxed_field(g: &Grid, outer: &[bool], fluid: &[bool], sealed: &[bool]) -> Vec<f64> {
    let mut u: Vec<f64> = (0..g.len()).map(|p| if fluid[p] && !sealed[p] { 1.0 } else { 0.0 }).collect();
    for _ in 0..50_000 {
        let mut change: f64 = 0.0;
        for p in 0..g.len() {
            if outer[p] || fluid[p] || sealed[p] {
                continue;
            }
            let around: f64 = neighbours(g, p).map(|q| if sealed[q] { u[p] } else { u[q] }).sum();
            let step = 1.8 * (around / 4.0 - u[p]);
            change = change.max(step.abs());
            u[p] += step;
        }
        if change < 1e-14 {
            break;
        }
    }
    u
}

#[test]
fn the_sealed_problem_matches_an_independent_relaxation_and_conserves_the_flux() {
    for tip in TIPS {
        sealed_problem_matches_the_relaxation(tip);
    }
}

fn sealed_problem_matches_the_relaxation(tip: Vec2) {
    let s = sealed_with_crack(tip);
    let g = s.grid();
    // The oblique crack must put sealed fluid nodes next to free ones, or it tests nothing new.
    let touching = (0..g.len())
        .filter(|&p| s.fluid_mask()[p] && s.sealed_mask()[p])
        .any(|p| neighbours(&g, p).any(|q| !s.fluid_mask()[q] && !s.sealed_mask()[q] && !s.outer_mask()[q]));
    assert_eq!(touching, tip.y != CENTER.y, "tip {tip:?}");
    let reference = relaxed_field(&g, s.outer_mask(), s.fluid_mask(), s.sealed_mask());
    let worst = (0..g.len())
        .filter(|&p| !s.fluid_mask()[p] && !s.sealed_mask()[p])
        .map(|p| (s.unit_field()[p] - reference[p]).abs())
        .fold(0.0, f64::max);
    assert!(worst < 1e-9, "field off the relaxation by {worst}");
    // What leaves the open fluid arrives at the outer boundary: nothing is lost into the seal.
    let (g_sealed, outer) = (s.conductance(), s.outer_flux());
    assert!((g_sealed - outer).abs() < 1e-8 * g_sealed, "G {g_sealed} vs outer flux {outer}");
    // The crack alone leaks, and less than the crack with the open well.
    let mut open = LeakoffSolver::new(DOMAIN, 1.0, OuterBoundary::Rectangle).unwrap();
    open.update(&well_and_crack(tip)).unwrap();
    eprintln!("G sealed {g_sealed:.4}, open {:.4}", open.conductance());
    assert!(g_sealed > 0.0 && g_sealed < open.conductance());
}

#[test]
fn a_pocket_enclosed_by_the_seal_is_sealed_and_the_solve_stays_regular() {
    // A square outline walked twice: even-odd puts nothing inside, so only the cells its sides
    // touch (and their ring) are sealed, which encloses a pocket of nodes.
    let square = [Vec2::new(20.0, 20.0), Vec2::new(40.0, 20.0), Vec2::new(40.0, 40.0), Vec2::new(20.0, 40.0)];
    let twice: Vec<Vec2> = square.iter().chain(square.iter()).copied().collect();
    let mut s = LeakoffSolver::new(DOMAIN, 1.0, OuterBoundary::Rectangle).unwrap();
    s.seal(&twice).unwrap();
    let g = s.grid();
    let centre = (30.0 / g.spacing) as usize * g.nx + (30.0 / g.spacing) as usize;
    assert!(s.sealed_mask()[centre], "the pocket's centre must be sealed");
    s.update(&[vec![Vec2::new(5.0, 50.0), Vec2::new(15.0, 50.0)]]).unwrap();
    assert!(s.residual() <= RESIDUAL_TOL);
    assert!((s.conductance() - s.outer_flux()).abs() < 1e-8 * s.conductance());
}

#[test]
fn the_transient_problem_with_a_seal_keeps_its_balance_and_relaxes_to_the_sealed_steady_one() {
    for tip in TIPS {
        transient_with_a_seal(tip);
    }
}

fn transient_with_a_seal(tip: Vec2) {
    let mut s = sealed_with_crack(tip);
    let (g_steady, unit) = (s.conductance(), s.unit_field().to_vec());
    let mut w = vec![0.0; s.grid.len()];
    let shift = 0.5;
    for step in 0..20 {
        let before = w.clone();
        s.advance_pore_pressure(&mut w, 1.0, shift).unwrap();
        let (from_fluid, to_outer) = s.transient_flux(&w, 1.0);
        let gain = super::tests_transient::storage_gain(&s, &before, &w, shift);
        let err = (gain - (from_fluid - to_outer)).abs() / from_fluid;
        assert!(err < 1e-8, "step {step}: gained {gain}, in - out = {}", from_fluid - to_outer);
        let cached = s.transient_loss(&w, 1.0);
        assert!((cached - from_fluid).abs() < 1e-12 * from_fluid, "cached loss {cached} vs flux {from_fluid}, step {step}");
    }
    for _ in 0..60 {
        s.advance_pore_pressure(&mut w, 1.0, 1e-3).unwrap();
    }
    let (flux, _) = s.transient_flux(&w, 1.0);
    assert!((flux - g_steady).abs() < 1e-6 * g_steady, "flux {flux} vs sealed steady {g_steady}");
    let far = (0..w.len()).filter(|&p| !s.sealed[p]).map(|p| (w[p] - unit[p]).abs()).fold(0.0, f64::max);
    assert!(far < 1e-6, "transient field differs from the steady one by {far}");
}

#[test]
fn sealing_forgets_the_open_solution_until_the_next_update() {
    let mut s = LeakoffSolver::new(DOMAIN, 1.0, OuterBoundary::Rectangle).unwrap();
    s.update(&[disc(CENTER, 2.7)]).unwrap();
    assert!(s.conductance() > 0.0);
    s.seal(&disc(CENTER, 2.7)).unwrap();
    assert_eq!((s.conductance(), s.outer_flux(), s.fluid_count()), (0.0, 0.0, 0));
    assert!(s.unit_field().iter().all(|&u| u == 0.0));
    assert!(s.update(&[disc(CENTER, 2.7)]).unwrap(), "the same loops solve again after a seal");
    assert_eq!(s.conductance(), 0.0);
}
