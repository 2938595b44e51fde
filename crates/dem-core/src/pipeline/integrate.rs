//! Velocity Verlet, the velocity form of Eq. (7), with the viscous damping of Eq. (6).
//!
//! Positions follow exactly Eq. (7) (`r(t+dt) = 2 r(t) - r(t-dt) + a dt^2` when C = 0). Damping
//! `F = -C v` (and `-C (J/m) omega` for rotation: the same relaxation time m/C) is split over the
//! two half kicks, explicit in the first and implicit in the second, so a free polygon's speed
//! decays by `(1 - c/2)/(1 + c/2) = exp(-c) + O(c^3)` per step with `c = C dt / m`.

use rayon::prelude::*;

use crate::error::{DemError, Result};
use crate::model::{Bodies, Borders};

/// Polygons per rayon task in the integrator (below this, splitting costs more than it saves).
const MIN_PARALLEL_CHUNK: usize = 256;

/// First half kick and drift: `v += dt/2m (F - C v)`, `x += v dt`. Checks every polygon first
/// and refuses the step (state untouched) when a value is not finite or a polygon would move
/// more than `max_move_fraction` of its equal-area radius.
///
/// Both passes run in parallel over polygons; the check reports the lowest-numbered failing
/// polygon (`find_map_first`), as the sequential loop did, and every update is per polygon.
pub fn drift(bodies: &mut Bodies, damping: f64, dt: f64, step: u64, max_move_fraction: f64) -> Result<()> {
    let failure = {
        let bodies = &*bodies;
        (0..bodies.len()).into_par_iter().with_min_len(MIN_PARALLEL_CHUNK).find_map_first(|i| {
            if !bodies.active[i] || bodies.fixed[i] {
                return None;
            }
            let half = 0.5 * dt / bodies.mass[i];
            let v = bodies.velocity[i] + (bodies.force[i] - bodies.velocity[i] * damping) * half;
            let w = bodies.angular_velocity[i]
                + (bodies.torque[i] - bodies.angular_velocity[i] * damping * bodies.inertia[i] / bodies.mass[i]) * 0.5 * dt
                    / bodies.inertia[i];
            let moved = (v * dt).norm() + (w * dt).abs() * bodies.bounding_radius[i];
            if !(v.is_finite() && w.is_finite()) {
                return Some(DemError::Diverged {
                    step,
                    body: i,
                    message: "non-finite velocity (likely cause: dt too large or an invalid assigned state)".into(),
                });
            }
            if moved > max_move_fraction * bodies.equal_radius[i] {
                return Some(DemError::Diverged {
                    step,
                    body: i,
                    message: format!(
                        "moved {moved:.3e} m in one step, more than {max_move_fraction} of its size {:.3e} m \
                         (likely cause: dt = {dt:e} s too large for the stiffness, or runaway loads)",
                        bodies.equal_radius[i]
                    ),
                });
            }
            None
        })
    };
    if let Some(err) = failure {
        return Err(err);
    }
    let Bodies { velocity, angular_velocity, position, angle, force, torque, mass, inertia, active, fixed, .. } = bodies;
    let (force, torque, mass, inertia, active, fixed) = (&*force, &*torque, &*mass, &*inertia, &*active, &*fixed);
    velocity
        .par_iter_mut()
        .zip(angular_velocity.par_iter_mut())
        .zip(position.par_iter_mut())
        .zip(angle.par_iter_mut())
        .with_min_len(MIN_PARALLEL_CHUNK)
        .enumerate()
        .for_each(|(i, (((velocity, angular_velocity), position), angle))| {
            if !active[i] || fixed[i] {
                return;
            }
            let half = 0.5 * dt / mass[i];
            let v = *velocity;
            *velocity = v + (force[i] - v * damping) * half;
            let rot_damping = damping * inertia[i] / mass[i];
            let w = *angular_velocity;
            *angular_velocity = w + (torque[i] - w * rot_damping) * 0.5 * dt / inertia[i];
            *position += *velocity * dt;
            *angle += *angular_velocity * dt;
        });
    Ok(())
}

/// Second half kick, damping implicit: `v = (v + dt/2m F) / (1 + C dt / 2m)`.
/// Returns the energy dissipated by damping over the whole step (J), estimated from the
/// mid-step velocities.
pub fn kick(bodies: &mut Bodies, damping: f64, dt: f64) -> f64 {
    let mut dissipated = 0.0;
    for i in 0..bodies.len() {
        if !bodies.active[i] || bodies.fixed[i] {
            continue;
        }
        let half = 0.5 * dt / bodies.mass[i];
        let v_mid = bodies.velocity[i];
        let w_mid = bodies.angular_velocity[i];
        let c = damping * half;
        bodies.velocity[i] = (bodies.velocity[i] + bodies.force[i] * half) * (1.0 / (1.0 + c));
        let rot_half = 0.5 * dt / bodies.inertia[i];
        let rot_damping = damping * bodies.inertia[i] / bodies.mass[i];
        bodies.angular_velocity[i] =
            (bodies.angular_velocity[i] + bodies.torque[i] * rot_half) / (1.0 + rot_damping * rot_half);
        dissipated += damping * v_mid.norm2() * dt + rot_damping * w_mid * w_mid * dt;
    }
    dissipated
}

/// The border elements, one translational degree of freedom each: first half kick and drift.
pub fn drift_borders(borders: &mut Borders, dt: f64) {
    for s in 0..4 {
        if !borders.active[s] || borders.fixed[s] {
            continue;
        }
        let half = 0.5 * dt / borders.mass[s];
        borders.velocity[s] += (borders.force[s] - borders.damping[s] * borders.velocity[s]) * half;
        borders.displacement[s] += borders.velocity[s] * dt;
    }
}

/// Moves every free polygon's centre with the border elements from the faces `before` to the
/// faces `after` ([`Borders::faces`]), affinely along each axis (`settle_remap`): the polygon at
/// a fraction f of the way from the left face to the right one stays at f. Velocities and
/// angles are untouched, so the damping does not see this motion.
pub fn remap_with_borders(bodies: &mut Bodies, before: [f64; 4], after: [f64; 4]) {
    let scale_x = (after[1] - after[0]) / (before[1] - before[0]);
    let scale_y = (after[3] - after[2]) / (before[3] - before[2]);
    for i in 0..bodies.len() {
        if bodies.active[i] && !bodies.fixed[i] {
            let p = bodies.position[i];
            bodies.position[i].x = after[0] + (p.x - before[0]) * scale_x;
            bodies.position[i].y = after[2] + (p.y - before[2]) * scale_y;
        }
    }
}

/// The border elements' second half kick.
pub fn kick_borders(borders: &mut Borders, dt: f64) {
    for s in 0..4 {
        if !borders.active[s] || borders.fixed[s] {
            continue;
        }
        let half = 0.5 * dt / borders.mass[s];
        borders.velocity[s] = (borders.velocity[s] + borders.force[s] * half) / (1.0 + borders.damping[s] * half);
    }
}
