//! The beam law: a co-rotational 2D Timoshenko frame element (docs/MODEL.md §2, Eq. (2)).
//!
//! The local frame follows the current line of centres, so only the stretch `u = l - l0` and
//! the end rotations measured from that line (`theta_i`, `theta_j`) strain the beam: a rigid
//! translation or rotation of an intact block gives exactly zero force. For small displacements
//! the forces reduce to Eq. (2). The rest length in the stiffness is l0 (constant), so the forces
//! are the exact gradient of the strain energy
//! `U = EA u^2 / (2 l0) + (k_n (ti^2 + tj^2) + 2 k_f ti tj) / 2` and energy is conserved.

use crate::geometry::Vec2;
use crate::model::beams::BeamStiffness;

/// Kinematic input of one beam.
#[derive(Clone, Copy, Debug)]
pub struct BeamState {
    pub position_i: Vec2,
    pub position_j: Vec2,
    /// Body rotations since the beam was made (angle - rest angle).
    pub rotation_i: f64,
    pub rotation_j: f64,
    pub rest_length: f64,
    pub rest_direction: Vec2,
}

/// What the beam does to its two polygons and how strained it is.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct BeamResponse {
    /// Force on polygon i (the force on j is its opposite).
    pub force_i: Vec2,
    pub torque_i: f64,
    pub torque_j: f64,
    /// (l - l0) / l0, positive in tension.
    pub strain_tensile: f64,
    /// |V| / (G A) with V the Timoshenko shear force.
    pub strain_shear: f64,
    /// max(|theta_i|, |theta_j|), end rotations from the line of centres (rad).
    pub end_rotation: f64,
    pub energy: f64,
}

/// The angle in (-pi, pi] equal to `a` modulo 2 pi.
#[inline]
pub fn wrap_angle(a: f64) -> f64 {
    use std::f64::consts::{PI, TAU};
    // End rotations are almost always tiny: skip the division then.
    if a > -PI && a <= PI {
        return a;
    }
    let r = a - TAU * (a / TAU).round();
    if r <= -PI {
        r + TAU
    } else {
        r
    }
}

/// Forces, torques, strains and energy of one beam.
#[inline]
pub fn beam_response(s: &BeamState, k: &BeamStiffness) -> BeamResponse {
    let d = s.position_j - s.position_i;
    let length = d.norm();
    let e = d * (1.0 / length);
    let n = e.perp();
    // Rotation of the line of centres since the beam was made, in (-pi, pi].
    let chord_rotation = s.rest_direction.cross(e).atan2(s.rest_direction.dot(e));
    let theta_i = wrap_angle(s.rotation_i - chord_rotation);
    let theta_j = wrap_angle(s.rotation_j - chord_rotation);
    let stretch = length - s.rest_length;
    let axial_force = k.axial * stretch; // tension positive
    let moment_i = k.bending_near * theta_i + k.bending_far * theta_j;
    let moment_j = k.bending_far * theta_i + k.bending_near * theta_j;
    // Transverse end force that balances the end moments (dU/dphi = -(M_i + M_j)).
    let shear_force = (moment_i + moment_j) / length;
    BeamResponse {
        // Tension pulls i towards j; the shear pair turns the chord towards the ends.
        force_i: e * axial_force - n * shear_force,
        torque_i: -moment_i,
        torque_j: -moment_j,
        strain_tensile: stretch / s.rest_length,
        strain_shear: shear_force.abs() / k.shear_rigidity,
        end_rotation: theta_i.abs().max(theta_j.abs()),
        energy: 0.5 * axial_force * stretch + 0.5 * (moment_i * theta_i + moment_j * theta_j),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::params::Params;

    fn state(pj: Vec2, ri: f64, rj: f64) -> BeamState {
        BeamState {
            position_i: Vec2::ZERO,
            position_j: pj,
            rotation_i: ri,
            rotation_j: rj,
            rest_length: 2.0,
            rest_direction: Vec2::new(1.0, 0.0),
        }
    }

    fn stiffness() -> BeamStiffness {
        BeamStiffness::new(&Params::default(), 2.0, 1.5)
    }

    #[test]
    fn rigid_rotation_is_stress_free() {
        let k = stiffness();
        for angle in [0.3, 1.5, 3.0, -2.5, 7.0] {
            let pj = Vec2::new(2.0, 0.0).rotated(angle);
            let r = beam_response(&state(pj, angle, angle), &k);
            assert!(r.force_i.norm() < 1e-3 * k.axial * 1e-9, "{angle}: {:?}", r.force_i);
            assert!(r.torque_i.abs() < 1e-3 && r.end_rotation < 1e-12 && r.energy.abs() < 1e-9);
        }
    }

    #[test]
    fn forces_are_the_energy_gradient_and_balance() {
        let k = stiffness();
        let base = state(Vec2::new(2.01, 0.02), 0.003, -0.001);
        let r = beam_response(&base, &k);
        // Finite differences of the energy with respect to x_j, y_j, theta_i.
        let h = 1e-7;
        let de_dx = (beam_response(&state(Vec2::new(2.01 + h, 0.02), 0.003, -0.001), &k).energy
            - beam_response(&state(Vec2::new(2.01 - h, 0.02), 0.003, -0.001), &k).energy)
            / (2.0 * h);
        let de_dy = (beam_response(&state(Vec2::new(2.01, 0.02 + h), 0.003, -0.001), &k).energy
            - beam_response(&state(Vec2::new(2.01, 0.02 - h), 0.003, -0.001), &k).energy)
            / (2.0 * h);
        let de_dti = (beam_response(&state(Vec2::new(2.01, 0.02), 0.003 + h, -0.001), &k).energy
            - beam_response(&state(Vec2::new(2.01, 0.02), 0.003 - h, -0.001), &k).energy)
            / (2.0 * h);
        // Force on j = -force_i = -dU/dx_j.
        let fj = -r.force_i;
        assert!((fj.x + de_dx).abs() < 1e-5 * de_dx.abs().max(1.0), "{} {}", fj.x, de_dx);
        assert!((fj.y + de_dy).abs() < 1e-5 * de_dy.abs().max(1.0), "{} {}", fj.y, de_dy);
        assert!((r.torque_i + de_dti).abs() < 1e-5 * de_dti.abs().max(1.0));
        // Angular momentum balance about the origin: torques + r_j x F_j = 0.
        let total = r.torque_i + r.torque_j + base.position_j.cross(fj);
        assert!(total.abs() < 1e-9 * r.torque_i.abs().max(1.0));
    }

    #[test]
    fn small_displacements_match_eq_2() {
        // Eq. (2) in the rest frame: F_x = alpha dx; F_y = beta (dy) + beta l/2 (ti + tj) with
        // y-displacement dy of j and end rotations; here checked against the textbook element.
        let k = stiffness();
        let dy = 1e-6;
        let r = beam_response(&state(Vec2::new(2.0, dy), 0.0, 0.0), &k);
        // A pure transverse offset of j: force on i is +beta*dy along y (pulled towards j).
        let beta = k.transverse;
        assert!((r.force_i.y - beta * dy).abs() < 1e-4 * beta * dy, "{} {}", r.force_i.y, beta * dy);
        let dx = 1e-6;
        let r = beam_response(&state(Vec2::new(2.0 + dx, 0.0), 0.0, 0.0), &k);
        assert!((r.force_i.x - k.axial * dx).abs() < 1e-6 * k.axial * dx);
    }
}
