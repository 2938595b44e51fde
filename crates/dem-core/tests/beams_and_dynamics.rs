//! Physics checks against independent references: the Timoshenko cantilever, rigid-body
//! invariance, energy conservation, viscous decay, the restitution calibration.

mod common;

use common::*;
use dem_core::geometry::Vec2;
use dem_core::model::{ContactLaw, FluidModel};
use dem_core::pipeline::calibration::{damping_for_restitution, restitution};
use dem_core::Params;

/// Tip deflection of a clamped chain of squares under a tip load equals the Timoshenko value
/// `P L^3 / (3 E I) + P L / (G A)` (the overlap repulsion is made negligible so that only the
/// beams carry the load).
#[test]
fn cantilever_tip_deflection_matches_timoshenko() {
    for (n, s) in [(10usize, 1.0f64), (6, 2.0)] {
        let params = Params {
            granular_modulus: 1e-6 * 34.5e9,
            damping: 4.0e4 * s * s,
            threshold_tensile: 1.0,
            threshold_shear: 1.0,
            threshold_angle: 1.0,
            ..Params::default()
        };
        let (e, g, h) = (params.young_modulus, params.shear_modulus, params.thickness);
        let mut sim = sim(params, chain(n, s));
        sim.model.bodies.fixed[0] = true;
        let a = s * h;
        let i_moment = a * a * a / (24.0 * h * h);
        let length = (n - 1) as f64 * s;
        // A load that bends the tip by ~1e-4 of the length (small deflection).
        let p = 1e-4 * length * 3.0 * e * i_moment / length.powi(3);
        sim.model.bodies.external_force[n - 1] = Vec2::new(0.0, -p);
        sim.invalidate_forces();
        let mut previous = f64::NAN;
        for _ in 0..200 {
            sim.step(500).unwrap();
            let tip = sim.model.bodies.position[n - 1].y - 0.5 * s;
            if (tip - previous).abs() < 1e-9 * tip.abs() {
                break;
            }
            previous = tip;
        }
        let deflection = -(sim.model.bodies.position[n - 1].y - 0.5 * s);
        let expected = p * length.powi(3) / (3.0 * e * i_moment) + p * length / (g * a);
        let rel = (deflection - expected).abs() / expected;
        assert!(rel < 0.01, "n={n} s={s}: deflection {deflection:e}, Timoshenko {expected:e}, rel {rel:e}");
    }
}

/// Moving an intact block rigidly (translation plus rotations well past the angle threshold)
/// breaks nothing and stores no elastic energy.
#[test]
fn rigid_motion_breaks_nothing_and_stores_no_energy() {
    for angle in [0.5, 2.5, -3.0] {
        let mut sim = sim(Params { damping: 0.0, ..Params::default() }, lattice(6, 5, 4.8, 7));
        let centre = Vec2::new(14.4, 12.0);
        let shift = Vec2::new(3.7, -2.1);
        let b = &mut sim.model.bodies;
        for i in 0..b.len() {
            b.position[i] = centre + shift + (b.position[i] - centre).rotated(angle);
            b.angle[i] += angle;
        }
        sim.invalidate_forces();
        sim.step(50).unwrap();
        assert_eq!(sim.model.beams.n_broken(), 0, "angle {angle}");
        let energy = sim.elastic_energy().unwrap();
        assert!(energy < 1e-6, "angle {angle}: elastic energy {energy} J after a rigid motion");
        let max_speed = sim.model.bodies.velocity.iter().map(|v| v.norm()).fold(0.0, f64::max);
        assert!(max_speed < 1e-9, "rigid motion set polygons moving: {max_speed} m/s");
    }
}

/// With C = 0 the total energy (kinetic + elastic) is conserved over 10^4 steps, with the
/// energy-conserving overlap law (Eq. (5)'s magnitude `Y h A / L_c` is not a potential force for
/// crossing overlaps: see docs/MODEL.md for its measured drift).
#[test]
fn energy_is_conserved_without_damping() {
    let params = Params { damping: 0.0, dt: 2e-5, contact_law: ContactLaw::EnergyConserving, ..Params::default() };
    let mut sim = sim(params, lattice(6, 6, 4.8, 3));
    // Small random-looking velocities (deterministic): a few mm/s, as in the paper's runs.
    let b = &mut sim.model.bodies;
    for i in 0..b.len() {
        let phase = i as f64 * 1.7;
        b.velocity[i] = Vec2::new(2e-3 * phase.sin(), 2e-3 * (1.3 * phase).cos());
        b.angular_velocity[i] = 1e-4 * (0.7 * phase).sin();
    }
    sim.invalidate_forces();
    let e0 = sim.kinetic_energy() + sim.elastic_energy().unwrap();
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        sim.step(100).unwrap();
        let e = sim.kinetic_energy() + sim.elastic_energy().unwrap();
        worst = worst.max((e - e0).abs() / e0);
    }
    assert!(worst < 1e-3, "relative energy error {worst:e}");
    assert!(sim.model.beams.n_broken() == 0);
}

/// A single free polygon's speed decays as exp(-C t / m).
#[test]
fn damping_decays_a_free_polygon_exponentially() {
    let params = Params { damping: 1.622e5, ..Params::default() };
    let mut sim = sim(params.clone(), from_square());
    let m = sim.model.bodies.mass[0];
    sim.model.bodies.velocity[0] = Vec2::new(0.002, -0.001);
    let v0 = sim.model.bodies.velocity[0].norm();
    let steps = 5000;
    sim.step(steps).unwrap();
    let t = steps as f64 * params.dt;
    let expected = v0 * (-params.damping * t / m).exp();
    let got = sim.model.bodies.velocity[0].norm();
    assert!((got - expected).abs() < 1e-6 * expected, "{got} vs {expected}");
    // Direction unchanged, rotation decays with the same rate.
    assert!((sim.model.bodies.velocity[0].x / sim.model.bodies.velocity[0].y + 2.0).abs() < 1e-9);
}

fn from_square() -> dem_core::geometry::voronoi::Tessellation {
    dem_core::geometry::voronoi::from_polygons(&[square(0.0, 0.0, 4.8)], 1e-9).unwrap()
}

/// The calibration reproduces the restitution it was asked for, and the paper's C is reported.
#[test]
fn restitution_calibration_round_trips() {
    let params = Params::default();
    for speed in [0.0015, 0.0025] {
        let c = damping_for_restitution(&params, 4.8, 0.8, speed).unwrap();
        let e = restitution(&params, 4.8, c, speed).unwrap();
        assert!((e - 0.8).abs() < 0.008, "speed {speed}: C = {c:e} gives e = {e}");
    }
    // Without damping the collision is elastic.
    let e0 = restitution(&params, 4.8, 0.0, 0.002).unwrap();
    assert!((e0 - 1.0).abs() < 1e-3, "e(C=0) = {e0}");
    // The paper's C damps a ~1 ms contact of 20 t grains only a little (e close to 1).
    let e_paper = restitution(&params, 4.8, 1.622e5, 0.002).unwrap();
    assert!(e_paper < e0 && e_paper > 0.95, "paper C gives e = {e_paper}");
}

/// dt above the critical estimate is refused with a message naming dt; at 0.9 of it a block
/// stays stable.
#[test]
fn critical_time_step_is_enforced_and_safe() {
    let base = Params { fluid_model: FluidModel::None, ..Params::default() };
    let probe = sim(Params { force_dt: true, ..base.clone() }, lattice(5, 5, 4.8, 2));
    let crit = probe.critical_dt;
    assert!(crit > 1e-4, "Table I dt must be admissible, critical {crit:e}");
    let err = dem_core::Simulation::new(Params { dt: 1.5 * crit, ..base.clone() }, lattice(5, 5, 4.8, 2))
        .err()
        .expect("dt above critical must be refused")
        .to_string();
    assert!(err.starts_with("dt:") && err.contains("critical"), "{err}");
    let law = ContactLaw::EnergyConserving;
    let mut stable = sim(Params { dt: 0.9 * crit, damping: 0.0, contact_law: law, ..base }, lattice(5, 5, 4.8, 2));
    let b = &mut stable.model.bodies;
    for i in 0..b.len() {
        b.velocity[i] = Vec2::new(1e-3 * (i as f64).sin(), 1e-3 * (i as f64).cos());
    }
    stable.invalidate_forces();
    let e0 = stable.kinetic_energy();
    stable.step(3000).unwrap();
    let e = stable.kinetic_energy() + stable.elastic_energy().unwrap();
    assert!((e - e0).abs() < 0.05 * e0, "energy went from {e0} to {e}: unstable at 0.9 dt_crit");
}

/// Prints the calibration numbers quoted in docs/MODEL.md (`cargo test -- --ignored --nocapture`).
#[test]
#[ignore]
fn report_restitution_calibration() {
    let params = Params::default();
    for speed in [0.0015, 0.002, 0.0025] {
        let c = damping_for_restitution(&params, 4.8, 0.8, speed).unwrap();
        let e_paper = restitution(&params, 4.8, 1.622e5, speed).unwrap();
        let paper_law = Params { contact_law: ContactLaw::Paper, ..params.clone() };
        let c_paper_law = damping_for_restitution(&paper_law, 4.8, 0.8, speed).unwrap();
        println!("speed {speed}: C(e=0.8) = {c:.4e} N s/m (paper contact law: {c_paper_law:.4e}); e(C=1.622e5) = {e_paper:.4}");
    }
}
