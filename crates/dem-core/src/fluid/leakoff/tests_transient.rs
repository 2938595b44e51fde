//! The transient pore pressure (`LeakoffSolver::advance_pore_pressure`) against the 1-D
//! diffusion solution, its own storage balance and the steady unit problem.

use super::*;
use std::f64::consts::PI;

/// A straight crack (a loop of two points) along y = 15 m from x = 10 to 50 m in a 60 x 30 m
/// domain: the fluid nodes are one grid row.
fn crack_solver(spacing: f64) -> LeakoffSolver {
    let mut s = LeakoffSolver::new([0.0, 0.0, 60.0, 30.0], spacing, OuterBoundary::Rectangle).unwrap();
    s.update(&[vec![Vec2::new(10.0, 15.0), Vec2::new(50.0, 15.0)]]).unwrap();
    s
}

/// The storage balance of one backward-Euler step: what the free nodes gained equals what
/// entered from the fluid minus what left through the outer boundary, both at the new field.
pub(super) fn storage_gain(s: &LeakoffSolver, before: &[f64], after: &[f64], shift: f64) -> f64 {
    let free = FreeNodes::new(&s.grid, &s.outer, &s.fluid, &s.sealed);
    free.free.iter().map(|&p| shift * (after[p] - before[p])).sum()
}

#[test]
fn transient_field_follows_the_one_dimensional_diffusion_solution() {
    // D = 1 m^2/s, h = 0.25 m, dt = 0.02 s: shift = h^2 / (D dt).
    let (h, dt, d) = (0.25, 0.02, 1.0);
    let shift = h * h / (d * dt);
    let mut s = crack_solver(h);
    let mut w = vec![0.0; s.grid.len()];
    let mut t = 0.0;
    for _ in 0..200 {
        s.advance_pore_pressure(&mut w, 1.0, shift).unwrap();
        t += dt;
    }
    // Across the middle of the crack (x = 30 m) the field is erfc(y / (2 sqrt(D t))) on both sides.
    let g = s.grid;
    let (i, j0) = ((30.0 / h) as usize, (15.0 / h) as usize);
    let mut worst: f64 = 0.0;
    for dj in [2usize, 4, 8, 12, 16] {
        let y = dj as f64 * h;
        let want = erfc(y / (2.0 * (d * t).sqrt()));
        for j in [j0 + dj, j0 - dj] {
            let got = w[j * g.nx + i];
            eprintln!("y = {y:.2} m: w = {got:.5}, erfc = {want:.5}");
            worst = worst.max((got - want).abs());
        }
    }
    assert!(worst < 0.002, "field off the 1-D solution by {worst}");
    // The flux of one link there is Delta w = h dp/dn; 1-D: dp/dn = 1 / sqrt(pi D t).
    let link = 1.0 - w[(j0 + 1) * g.nx + i];
    let exact = h / (PI * d * t).sqrt();
    eprintln!("link flux at t = {t:.2} s: {link:.5}, 1-D {exact:.5}");
    assert!((link - exact).abs() < 0.01 * exact, "link flux {link} vs {exact}");
    // Summed over the crack, the flux exceeds the two faces' 1-D flux only by the two tips.
    let (total, _) = s.transient_flux(&w, 1.0);
    let faces = 2.0 * 40.25 / (PI * d * t).sqrt();
    eprintln!("total flux {total:.3}, faces alone {faces:.3}");
    assert!(total > faces && total < 1.15 * faces, "total {total} vs faces {faces}");
}

#[test]
fn transient_step_conserves_the_stored_fluid() {
    let (h, shift) = (0.5, 3.0);
    let mut s = crack_solver(h);
    let mut w = vec![0.0; s.grid.len()];
    for step in 0..30 {
        let before = w.clone();
        // A varying fluid pressure, as the column's.
        let boundary = 1.0 + 0.3 * (step as f64 * 0.4).sin();
        s.advance_pore_pressure(&mut w, boundary, shift).unwrap();
        let (from_fluid, to_outer) = s.transient_flux(&w, boundary);
        let gain = storage_gain(&s, &before, &w, shift);
        let err = (gain - (from_fluid - to_outer)).abs() / from_fluid.abs();
        assert!(err < 1e-8, "step {step}: gained {gain}, in - out = {}", from_fluid - to_outer);
    }
}

#[test]
fn transient_field_relaxes_to_the_steady_unit_solution() {
    let fracture: Vec<Vec2> =
        (0..64).map(|k| Vec2::new(60.0, 60.0) + 5.0 * Vec2::new((k as f64 * PI / 32.0).cos(), (k as f64 * PI / 32.0).sin())).collect();
    let mut s = LeakoffSolver::new([0.0, 0.0, 120.0, 120.0], 1.0, OuterBoundary::Rectangle).unwrap();
    s.update(&[fracture]).unwrap();
    let (g, unit) = (s.conductance(), s.unit_field().to_vec());
    let mut w = vec![0.0; s.grid.len()];
    let dp = 2.5e6;
    let mut previous = f64::INFINITY;
    for _ in 0..60 {
        // dt far above h^2 / D: each step moves most of the way to the steady state.
        s.advance_pore_pressure(&mut w, dp, 1e-3).unwrap();
        let (flux, _) = s.transient_flux(&w, dp);
        assert!(flux <= previous * (1.0 + 1e-12), "the flux out of a fixed fracture falls monotonically");
        previous = flux;
    }
    assert!((previous - dp * g).abs() < 1e-6 * dp * g, "flux {previous} vs steady {}", dp * g);
    let far = w.iter().zip(&unit).map(|(wi, ui)| (wi - dp * ui).abs()).fold(0.0, f64::max);
    assert!(far < 1e-6 * dp, "field differs from dp u by {far}");
}

#[test]
fn the_cached_loss_is_the_flux_at_any_pressure_and_follows_the_field_and_the_region() {
    let mut s = crack_solver(0.5);
    let mut w = vec![0.0; s.grid.len()];
    let check = |s: &mut LeakoffSolver, w: &[f64]| {
        for boundary in [0.5, 1.0, 2.3, -0.7] {
            let (flux, _) = s.transient_flux(w, boundary);
            let loss = s.transient_loss(w, boundary);
            assert!((loss - flux).abs() <= 1e-12 * flux.abs().max(1.0), "{loss} vs {flux} at {boundary}");
        }
    };
    check(&mut s, &w);
    for _ in 0..3 {
        s.advance_pore_pressure(&mut w, 1.0, 2.0).unwrap();
        check(&mut s, &w);
    }
    s.update(&[vec![Vec2::new(10.0, 15.0), Vec2::new(55.0, 15.0)]]).unwrap();
    check(&mut s, &w);
}

#[test]
fn a_new_fluid_region_refactorizes_and_holds_the_fluid_pressure() {
    let mut s = crack_solver(0.5);
    let mut w = vec![0.0; s.grid.len()];
    s.advance_pore_pressure(&mut w, 1.0, 2.0).unwrap();
    s.advance_pore_pressure(&mut w, 1.0, 2.0).unwrap();
    let after_two = s.factorizations();
    s.advance_pore_pressure(&mut w, 1.0, 4.0).unwrap();
    assert_eq!(s.factorizations(), after_two + 1, "a new shift needs a new factor");
    s.update(&[vec![Vec2::new(10.0, 15.0), Vec2::new(55.0, 15.0)]]).unwrap();
    let after_update = s.factorizations();
    s.advance_pore_pressure(&mut w, 2.0, 4.0).unwrap();
    assert_eq!(s.factorizations(), after_update + 1, "a new fluid region needs a new factor");
    for (k, &f) in s.fluid_mask().iter().enumerate() {
        if f {
            assert_eq!(w[k], 2.0);
        }
    }
    assert!(s.outer_mask().iter().zip(&w).all(|(&o, &x)| !o || x == 0.0));
}

#[test]
fn transient_bad_inputs_are_refused_and_leave_the_field() {
    let mut s = crack_solver(0.5);
    let mut short = vec![0.0; 10];
    assert!(s.advance_pore_pressure(&mut short, 1.0, 1.0).unwrap_err().to_string().contains("grid nodes"));
    let mut w = vec![0.0; s.grid.len()];
    for (boundary, shift) in [(1.0, 0.0), (1.0, f64::NAN), (f64::INFINITY, 1.0), (1.0, -1.0)] {
        assert!(s.advance_pore_pressure(&mut w, boundary, shift).is_err(), "{boundary} {shift}");
    }
    assert!(w.iter().all(|&x| x == 0.0));
}

/// Complementary error function (Abramowitz & Stegun 7.1.26 is too coarse here: by the
/// continued fraction for large x and the series of erf for small x, to ~1e-12).
fn erfc(x: f64) -> f64 {
    if x < 2.0 {
        // erf(x) = 2/sqrt(pi) sum (-1)^n x^(2n+1) / (n! (2n+1))
        let (mut term, mut sum, mut n) = (x, x, 0.0);
        while term.abs() > 1e-17 {
            n += 1.0;
            term *= -x * x / n;
            sum += term / (2.0 * n + 1.0);
        }
        1.0 - 2.0 / PI.sqrt() * sum
    } else {
        // erfc(x) = exp(-x^2)/sqrt(pi) / (x + 1/2/(x + 1/(x + 3/2/(x + ...))))
        let mut f = x;
        for k in (1..60).rev() {
            f = x + (k as f64 / 2.0) / f;
        }
        (-x * x).exp() / PI.sqrt() / f
    }
}

#[test]
fn erfc_matches_known_values() {
    for (x, want) in [(0.0, 1.0), (0.5, 0.4795001221869535), (1.0, 0.15729920705028513), (2.5, 4.069520174449590e-4), (3.0, 2.209049699858544e-5)] {
        assert!((erfc(x) - want).abs() <= 1e-10 * want, "erfc({x}) = {} vs {want}", erfc(x));
    }
}
