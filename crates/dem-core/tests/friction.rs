//! Contact friction against Coulomb's law: a block pressed on a fixed one with N and pushed
//! along the face with T sticks while T < mu N and slides once T > mu N, at the terminal speed
//! `(T - mu N) / C` set by the viscous damping of Eq. (6).

mod common;

use common::*;
use dem_core::geometry::Vec2;
use dem_core::Params;

/// Speed of the pushed block (m/s) after it has had time to stick or reach its terminal speed,
/// and the normal force the contact carries then.
fn pushed_block(mu: f64, push_over_press: f64) -> (Vec2, f64) {
    let s = 4.8;
    let params = Params { contact_friction: mu, damping: 2.0e6, ..Params::default() };
    let mut sim = sim(params, chain(2, s));
    // No bonds: the two squares touch along x = s only.
    sim.model.beams.intact.iter_mut().for_each(|b| *b = false);
    sim.model.bodies.fixed[0] = true;
    let press = 1.0e6;
    sim.model.bodies.external_force[1] = Vec2::new(-press, push_over_press * press);
    sim.invalidate_forces();
    sim.step(3_000).unwrap();
    (sim.model.bodies.velocity[1], press)
}

#[test]
fn a_block_sticks_below_mu_n_and_slides_at_the_damped_terminal_speed_above() {
    let (mu, c) = (0.5, 2.0e6);
    let (stuck, _) = pushed_block(mu, 0.4);
    assert!(stuck.norm() < 1e-6, "T = 0.4 N < mu N: still moving at {stuck:?}");
    for ratio in [0.7, 1.0] {
        let (sliding, press) = pushed_block(mu, ratio);
        let terminal = (ratio - mu) * press / c;
        let rel = (sliding.y - terminal).abs() / terminal;
        assert!(rel < 0.02, "T = {ratio} N: speed {:.4e}, Coulomb {terminal:.4e} (rel {rel:.3})", sliding.y);
        assert!(sliding.x.abs() < 1e-3 * terminal, "no motion into the face: {sliding:?}");
    }
    // Frictionless, the same push slides freely at T / C.
    let (free, press) = pushed_block(0.0, 0.4);
    assert!((free.y - 0.4 * press / c).abs() < 0.02 * 0.4 * press / c, "{free:?}");
}
