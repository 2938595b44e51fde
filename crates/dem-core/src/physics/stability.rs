//! Estimate of the critical time step of the explicit integration.
//!
//! For every polygon the stiffness of its beams (axial + transverse) and of a face-on overlap
//! with each neighbour (`Y h side / L_c`, the slope of Eq. (5) for a sliver of that side) is
//! summed. Verlet is stable for `omega dt < 2`, so `dt_crit = 2 / max omega`, and `omega^2` is
//! bounded by Gershgorin's theorem on the mass-normalised stiffness `M^-1/2 K M^-1/2` (the same
//! eigenvalues as `M^-1 K`, but symmetric): a spring `k` between polygons `i` and `j` adds
//! `k / m_i` to row `i`'s diagonal and `k / sqrt(m_i m_j)` off it, so
//! `omega_i^2 <= sum_j k_ij (1 / m_i + 1 / sqrt(m_i m_j))`. For equal masses that is the bound
//! `2 K_i / m_i` of neighbours moving in antiphase; a small polygon among larger ones, which
//! decides the estimate, rings against neighbours that hardly move, nearer `K_i / m_i`. A border
//! element is taken as immovable (no off-diagonal term). The same for rotation with
//! `bending_near + transverse l^2/4` per beam and `k_contact R_i R_j` per face contact, over
//! `J`. With contact friction each face contact also has its tangential spring,
//! `contact_shear_ratio` times the normal one.

use crate::geometry::voronoi::SideLabel;
use crate::model::Model;
use crate::physics::contact::contact_stiffness;

/// The critical time step estimate of the model (s).
pub fn critical_time_step(model: &Model) -> f64 {
    let b = &model.bodies;
    let p = &model.params;
    let n = b.len();
    let with_shear = if p.contact_friction > 0.0 { 1.0 + p.contact_shear_ratio } else { 1.0 };
    // Row sums of the mass-normalised stiffness: translation (omega^2) and rotation.
    let mut translation = vec![0.0; n];
    let mut rotation = vec![0.0; n];
    for beam in 0..model.beams.len() {
        let k = &model.beams.stiffness[beam];
        let l = model.beams.rest_length[beam];
        let (i, j) = (model.beams.body_i[beam], model.beams.body_j[beam]);
        let k_trans = k.axial + k.transverse;
        let k_rot = k.bending_near + k.transverse * l * l * 0.25;
        let (mass_ij, inertia_ij) = ((b.mass[i] * b.mass[j]).sqrt(), (b.inertia[i] * b.inertia[j]).sqrt());
        for c in [i, j] {
            translation[c] += k_trans * (1.0 / b.mass[c] + 1.0 / mass_ij);
            rotation[c] += k_rot * (1.0 / b.inertia[c] + 1.0 / inertia_ij);
        }
    }
    for h in 0..model.topology.owner.len() {
        let c = model.topology.owner[h];
        // Friction acts between polygons only: the border elements stay frictionless.
        let (other, shear) = match model.topology.label[h] {
            SideLabel::Cell(d) => (Some(d), with_shear),
            SideLabel::Border(_) => (None, 1.0),
            SideLabel::Free => continue,
        };
        let other_radius = other.map_or(f64::INFINITY, |d| b.equal_radius[d]);
        let side = (b.world_vertices[model.topology.next(b, h)] - b.world_vertices[h]).norm();
        let k = contact_stiffness(p.granular_modulus, p.thickness, b.equal_radius[c], other_radius) * side * shear;
        let lever = b.bounding_radius[c];
        translation[c] += k / b.mass[c];
        rotation[c] += k * lever * lever / b.inertia[c];
        if let Some(d) = other {
            translation[c] += k / (b.mass[c] * b.mass[d]).sqrt();
            rotation[c] += k * lever * b.bounding_radius[d] / (b.inertia[c] * b.inertia[d]).sqrt();
        }
    }
    let omega_max = translation.iter().chain(&rotation).fold(0.0f64, |m, &w2| m.max(w2.sqrt()));
    if omega_max > 0.0 {
        2.0 / omega_max
    } else {
        f64::INFINITY
    }
}
