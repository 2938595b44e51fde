//! Contact friction (Cundall & Strack 1979): a tangential spring between two material points,
//! one on each polygon, anchored where the contact begins, its force capped at `mu` times the
//! normal force. When the cap is exceeded the contact slips: the anchors are moved back to the
//! current contact point, apart by the longest stretch the cap allows (docs/MODEL.md §13).
//!
//! The law is written on positions, not velocities: the stretch is the tangential distance
//! between the two anchors at the current poses. Evaluating it twice at the same poses gives
//! the same force bit for bit: a stuck contact does not change its anchors, and a slipped one's
//! new anchors are a function of the poses, the contact point, the cap and the stretch's sign
//! only, so a second slip at the same poses writes the same anchors again. A force evaluation
//! thus stays a function of the state — what makes a restored checkpoint continue bitwise.
//!
//! Only the tangential part of the anchors' separation counts: while a contact sticks, a normal
//! part (the overlap's growth) leaks into the stretch as the contact normal turns. For the face
//! contacts of a packing both stay small (the overlap depth, the normal's turn); a contact that
//! rolls far is re-anchored by its first slip.

use crate::geometry::Vec2;
use crate::physics::contact::ContactResponse;

/// A polygon's pose: centre and angle (rad).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pose {
    pub position: Vec2,
    pub angle: f64,
}

impl Pose {
    fn to_world(self, local: Vec2) -> Vec2 {
        self.position + local.rotated(self.angle)
    }
    fn to_local(self, world: Vec2) -> Vec2 {
        (world - self.position).rotated(-self.angle)
    }
}

/// The two anchors of an engaged contact, each in its polygon's frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Anchors {
    pub on_first: Vec2,
    pub on_second: Vec2,
}

/// A spring stretched beyond the cap by less than this fraction does not slip: the anchors'
/// round trip through the polygons' frames rounds, and a contact left on the cap should stay
/// there rather than slip again by a rounding error.
const SLIP_TOLERANCE: f64 = 1e-9;

/// The tangential force on the second polygon and the spring's energy (J) of one contact (its
/// normal force `contact.magnitude` along the unit `contact.normal` at `contact.point`).
/// `anchors` is `None` for a contact that begins now (anchored at the contact point: no
/// stretch) and is updated on a slip. `stiffness` is `k_t` (N/m), `friction` the coefficient `mu`.
pub fn tangential_force(
    anchors: &mut Option<Anchors>,
    contact: &ContactResponse,
    first: Pose,
    second: Pose,
    stiffness: f64,
    friction: f64,
) -> (Vec2, f64) {
    let (point, normal_force) = (contact.point, contact.magnitude);
    let tangent = contact.normal.perp();
    let stretch_of = |a: &Anchors| (second.to_world(a.on_second) - first.to_world(a.on_first)).dot(tangent);
    let engaged =
        *anchors.get_or_insert_with(|| Anchors { on_first: first.to_local(point), on_second: second.to_local(point) });
    let mut stretch = stretch_of(&engaged);
    let longest = friction * normal_force / stiffness;
    if stretch.abs() > longest * (1.0 + SLIP_TOLERANCE) {
        let half = tangent * (0.5 * longest.copysign(stretch));
        let slipped = Anchors { on_first: first.to_local(point - half), on_second: second.to_local(point + half) };
        // The force of the stored anchors, as any later evaluation at these poses finds it.
        stretch = stretch_of(&slipped);
        *anchors = Some(slipped);
    }
    (tangent * (-stiffness * stretch), 0.5 * stiffness * stretch * stretch)
}

#[cfg(test)]
mod tests {
    use super::*;

    const FIRST: Pose = Pose { position: Vec2 { x: 0.0, y: 0.0 }, angle: 0.3 };

    fn second_at(dx: f64, angle: f64) -> Pose {
        Pose { position: Vec2::new(2.0 + dx, 0.0), angle }
    }

    /// A contact at `point` pressed with 10 N along `normal`.
    fn pressed(point: Vec2, normal: Vec2) -> ContactResponse {
        ContactResponse { point, normal, magnitude: 10.0, ..ContactResponse::default() }
    }

    #[test]
    fn a_new_contact_has_no_stretch_and_a_sliding_one_pulls_back_linearly() {
        let contact = pressed(Vec2::new(1.0, 0.0), Vec2::new(1.0, 0.0));
        let mut anchors = None;
        let (f, e) = tangential_force(&mut anchors, &contact, FIRST, second_at(0.0, 0.0), 100.0, 0.5);
        assert_eq!((f, e), (Vec2::ZERO, 0.0));
        // The second polygon moved by 0.01 along the tangent (+y): pulled back by k 0.01.
        let moved = Pose { position: Vec2::new(2.0, 0.01), angle: 0.0 };
        let (f, e) = tangential_force(&mut anchors, &contact, FIRST, moved, 100.0, 0.5);
        assert!((f.y + 1.0).abs() < 1e-12 && f.x.abs() < 1e-12, "{f:?}");
        assert!((e - 0.005).abs() < 1e-14);
    }

    #[test]
    fn beyond_the_cap_it_slips_and_a_second_evaluation_gives_the_same_force() {
        let contact = pressed(Vec2::new(1.0, 0.0), Vec2::new(1.0, 0.0));
        let mut anchors = None;
        tangential_force(&mut anchors, &contact, FIRST, second_at(0.0, 0.0), 100.0, 0.5);
        let moved = Pose { position: Vec2::new(2.0, 0.2), angle: 0.0 };
        let (f, _) = tangential_force(&mut anchors, &contact, FIRST, moved, 100.0, 0.5);
        assert!((f.norm() - 5.0).abs() < 1e-9, "capped at mu N = 5, got {f:?}");
        let kept = anchors;
        let again = tangential_force(&mut anchors, &contact, FIRST, moved, 100.0, 0.5);
        assert_eq!(anchors, kept, "a contact on the cap does not slip again");
        assert_eq!(again.0, f);
        // Moving back by the slip's stretch unloads it to zero and beyond to the other side.
        let back = Pose { position: Vec2::new(2.0, 0.2 - 0.05), angle: 0.0 };
        let (f, _) = tangential_force(&mut anchors, &contact, FIRST, back, 100.0, 0.5);
        assert!(f.norm() < 1e-9, "{f:?}");
    }

    #[test]
    fn a_rigid_motion_of_both_polygons_leaves_the_force_turned_with_them() {
        let contact = pressed(Vec2::new(1.0, 0.0), Vec2::new(1.0, 0.0));
        let mut anchors = None;
        tangential_force(&mut anchors, &contact, FIRST, second_at(0.0, 0.0), 100.0, 0.5);
        let sheared = Pose { position: Vec2::new(2.0, 0.01), angle: 0.0 };
        let (f, _) = tangential_force(&mut anchors, &contact, FIRST, sheared, 100.0, 0.5);
        // Turn the pair about the origin by 0.7 rad and shift it: the same force, turned.
        let (turn, shift) = (0.7, Vec2::new(-3.0, 5.0));
        let carry = |p: Pose| Pose { position: p.position.rotated(turn) + shift, angle: p.angle + turn };
        let mut carried = anchors;
        let (g, _) = tangential_force(
            &mut carried,
            &pressed(contact.point.rotated(turn) + shift, contact.normal.rotated(turn)),
            carry(FIRST),
            carry(sheared),
            100.0,
            0.5,
        );
        assert!((g - f.rotated(turn)).norm() < 1e-12, "{g:?} vs {:?}", f.rotated(turn));
    }

    #[test]
    fn a_second_evaluation_at_the_same_poses_gives_the_same_bits_even_for_tiny_caps() {
        let mut rng = crate::geometry::rng::SplitMix64::new(17);
        let mut value = |scale: f64| (rng.next_f64() - 0.5) * scale;
        for case in 0..20_000 {
            let far = Vec2::new(100.0 + value(10.0), -100.0 + value(10.0));
            let first = Pose { position: far, angle: value(6.0) };
            let second = Pose { position: far + Vec2::new(2.0, value(0.1)), angle: value(6.0) };
            let normal = Vec2::new(1.0, value(0.2)).normalized();
            let mut contact = pressed(far + Vec2::new(1.0, 0.0), normal);
            contact.magnitude = 10f64.powf(-20.0 + 14.0 * (value(1.0) + 0.5));
            let mut anchors = None;
            tangential_force(&mut anchors, &contact, first, second, 1.0, 0.6);
            let sheared = Pose { position: second.position + normal.perp() * value(1e-3), ..second };
            let once = tangential_force(&mut anchors, &contact, first, sheared, 1.0, 0.6);
            let twice = tangential_force(&mut anchors, &contact, first, sheared, 1.0, 0.6);
            assert_eq!(
                (once.0.x.to_bits(), once.0.y.to_bits()),
                (twice.0.x.to_bits(), twice.0.y.to_bits()),
                "case {case}"
            );
        }
    }
}
