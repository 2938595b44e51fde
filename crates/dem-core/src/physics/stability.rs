//! Estimate of the critical time step of the explicit integration.
//!
//! For every polygon the stiffness of its beams (axial + transverse) and of a face-on overlap
//! with each neighbour (`Y h side / L_c`, the slope of Eq. (5) for a sliver of that side) is
//! summed; a Gershgorin bound of the largest eigenfrequency of the mass-spring system is
//! `omega_i^2 <= 2 K_i / m_i` (neighbours moving in antiphase), and the same for rotation with
//! `K_rot = sum(bending_near + transverse l^2/4 + k_contact R^2)` over `J`. Verlet is stable for
//! `omega dt < 2`, so `dt_crit = 2 / max omega`. With contact friction each face contact also
//! has its tangential spring, `contact_shear_ratio` times the normal one.

use crate::geometry::voronoi::SideLabel;
use crate::model::Model;
use crate::physics::contact::contact_stiffness;

/// The critical time step estimate of the model (s).
pub fn critical_time_step(model: &Model) -> f64 {
    let b = &model.bodies;
    let p = &model.params;
    let n = b.len();
    let with_shear = if p.contact_friction > 0.0 { 1.0 + p.contact_shear_ratio } else { 1.0 };
    let mut k_trans = vec![0.0; n];
    let mut k_rot = vec![0.0; n];
    for beam in 0..model.beams.len() {
        let k = &model.beams.stiffness[beam];
        let l = model.beams.rest_length[beam];
        for i in [model.beams.body_i[beam], model.beams.body_j[beam]] {
            k_trans[i] += k.axial + k.transverse;
            k_rot[i] += k.bending_near + k.transverse * l * l * 0.25;
        }
    }
    for h in 0..model.topology.owner.len() {
        let c = model.topology.owner[h];
        // Friction acts between polygons only: the border elements stay frictionless.
        let (other_radius, shear) = match model.topology.label[h] {
            SideLabel::Cell(d) => (b.equal_radius[d], with_shear),
            SideLabel::Border(_) => (f64::INFINITY, 1.0),
            SideLabel::Free => continue,
        };
        let side = (b.world_vertices[model.topology.next(b, h)] - b.world_vertices[h]).norm();
        let k = contact_stiffness(p.granular_modulus, p.thickness, b.equal_radius[c], other_radius) * side * shear;
        k_trans[c] += k;
        k_rot[c] += k * b.bounding_radius[c] * b.bounding_radius[c];
    }
    let mut omega_max: f64 = 0.0;
    for i in 0..n {
        omega_max = omega_max.max((2.0 * k_trans[i] / b.mass[i]).sqrt());
        omega_max = omega_max.max((2.0 * k_rot[i] / b.inertia[i]).sqrt());
    }
    if omega_max > 0.0 {
        2.0 / omega_max
    } else {
        f64::INFINITY
    }
}
