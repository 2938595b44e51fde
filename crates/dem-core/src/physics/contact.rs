//! Overlap repulsion, Eq. (5): `F = Y h A_ol / L_c` along the normal of the chord joining the two
//! boundary crossings, applied at the chord's midpoint, `1/L_c = (1/r_i + 1/r_j) / 2`.
//!
//! The chord normal and midpoint are exactly the gradient of the overlap area: moving polygon b
//! by `dx` changes the area by `-L n.dx` and turning it by `dtheta` by `-L ((m - c_b) x n) dtheta`
//! (L chord length, m its midpoint). A force of magnitude `k A` along n is therefore the gradient
//! of a potential only while L stays fixed; for crossing ("scissor") overlaps of bonded
//! neighbours it is not, and it feeds energy into an undamped oscillation. The
//! energy-conserving alternative (Feng & Owen 2004) takes the potential `U = k A^2 / (2 L_ref)`,
//! i.e. the magnitude `k A L / L_ref`, with `L_ref` the side the two polygons share (or `L_c` for
//! polygons that are not neighbours): for the face contact of neighbours, where the chord is
//! that side, it is exactly Eq. (5).

use crate::geometry::clip::overlap_with;
use crate::geometry::Vec2;
use crate::model::params::{ChordRule, ContactLaw};

/// What one overlapping pair does to its two members.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ContactResponse {
    /// Force on the second polygon (the first gets its opposite).
    pub force_on_second: Vec2,
    /// Where it acts.
    pub point: Vec2,
    /// Unit normal, from the first polygon towards the second (the force on the second is along it).
    pub normal: Vec2,
    /// Magnitude of the normal force (N).
    pub magnitude: f64,
    pub area: f64,
    /// Potential energy: `k A^2 / (2 L_ref)` for the energy-conserving law (exact); for the
    /// paper's law the estimate `k A^2 / (2 L_chord)` (exact for parallel faces).
    pub energy: f64,
}

/// `Y h / L_c` for two polygons of equal-area radii `r_i`, `r_j` (use `f64::INFINITY` for a
/// border element, whose `1/r` counts as zero).
#[inline]
pub fn contact_stiffness(granular_modulus: f64, thickness: f64, r_i: f64, r_j: f64) -> f64 {
    contact_stiffness_of_curvature(granular_modulus, thickness, 1.0 / r_i + 1.0 / r_j)
}

/// `Y h / L_c` from `1/r_i + 1/r_j` (precomputed per candidate pair at the neighbour rebuild);
/// bitwise the same as [`contact_stiffness`].
#[inline]
pub fn contact_stiffness_of_curvature(granular_modulus: f64, thickness: f64, inverse_radius_sum: f64) -> f64 {
    granular_modulus * thickness * 0.5 * inverse_radius_sum
}

/// The repulsion between two convex polygons, or `None` when they do not overlap.
/// `stiffness` is `Y h / L_c`; `reference_length` is the `L_ref` of the energy-conserving law.
#[inline]
pub fn overlap_repulsion(
    a: &[Vec2],
    centroid_a: Vec2,
    b: &[Vec2],
    centroid_b: Vec2,
    stiffness: f64,
    reference_length: f64,
    law: ContactLaw,
    chord: ChordRule,
) -> Option<ContactResponse> {
    let ov = overlap_with(a, centroid_a, b, centroid_b, chord)?;
    // max(|q - p|, sqrt(A)) with one square root: sqrt is monotone and correctly rounded, so
    // comparing the squares first picks bitwise the same value.
    let chord2 = match ov.chord {
        Some((p, q)) => (q - p).norm2(),
        None => 0.0,
    };
    let chord_length = if chord2 >= ov.area { chord2.sqrt() } else { ov.area.sqrt() };
    let (magnitude, energy) = match law {
        ContactLaw::Paper => {
            let f = stiffness * ov.area;
            (f, 0.5 * f * ov.area / chord_length)
        }
        ContactLaw::EnergyConserving => (
            stiffness * ov.area * chord_length / reference_length,
            0.5 * stiffness * ov.area * ov.area / reference_length,
        ),
    };
    Some(ContactResponse {
        force_on_second: ov.normal * magnitude,
        point: ov.contact_point,
        normal: ov.normal,
        magnitude,
        area: ov.area,
        energy,
    })
}

/// `L_c` of Eq. (5) for equal-area radii `r_i`, `r_j` (infinite radius for a border element).
#[inline]
pub fn characteristic_length(r_i: f64, r_j: f64) -> f64 {
    2.0 / (1.0 / r_i + 1.0 / r_j)
}
