use super::*;
use crate::geometry::polygon::{is_convex_ccw, mass_properties};

fn rect(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<Vec2> {
    vec![Vec2::new(x0, y0), Vec2::new(x1, y0), Vec2::new(x1, y1), Vec2::new(x0, y1)]
}
fn c(p: &[Vec2]) -> Vec2 {
    mass_properties(p).centroid
}
fn ov(a: &[Vec2], b: &[Vec2]) -> Option<Overlap> {
    overlap(a, c(a), b, c(b))
}
fn shift(p: &[Vec2], d: Vec2) -> Vec<Vec2> {
    p.iter().map(|&q| q + d).collect()
}
fn rotate_about(p: &[Vec2], m: Vec2, ang: f64) -> Vec<Vec2> {
    p.iter().map(|&q| m + (q - m).rotated(ang)).collect()
}
fn regular(n: usize, r: f64, at: Vec2, phase: f64) -> Vec<Vec2> {
    (0..n)
        .map(|k| {
            let t = phase + 2.0 * std::f64::consts::PI * k as f64 / n as f64;
            at + Vec2::new(r * t.cos(), r * t.sin())
        })
        .collect()
}

#[test]
fn squares_overlap_known_area_chord_normal() {
    let a = rect(0.0, 0.0, 2.0, 2.0);
    let b = rect(1.5, 0.5, 3.5, 1.5);
    let o = ov(&a, &b).unwrap();
    assert!((o.area - 0.5).abs() < 1e-14);
    assert!((o.centroid - Vec2::new(1.75, 1.0)).norm() < 1e-14);
    let (p, q) = o.chord.unwrap();
    assert!((p.x - 2.0).abs() < 1e-15 && (q.x - 2.0).abs() < 1e-15);
    assert!((o.normal - Vec2::new(1.0, 0.0)).norm() < 1e-15);
    assert!((o.contact_point - Vec2::new(2.0, 1.0)).norm() < 1e-15);
    // corner overlap: chord is the diagonal between the two crossing points
    let b2 = rect(1.0, 1.0, 3.0, 3.0);
    let o2 = ov(&a, &b2).unwrap();
    assert!((o2.area - 1.0).abs() < 1e-14);
    let n = o2.normal;
    assert!((n - Vec2::new(1.0, 1.0).normalized()).norm() < 1e-14);
    assert!((o2.contact_point - Vec2::new(1.5, 1.5)).norm() < 1e-14);
    // symmetric: b with a gives the same area, the opposite normal
    let o3 = ov(&b2, &a).unwrap();
    assert!((o3.area - 1.0).abs() < 1e-14);
    assert!((o3.normal + n).norm() < 1e-14);
    // disjoint and exactly touching
    assert!(ov(&a, &rect(3.0, 0.0, 4.0, 1.0)).is_none());
    assert!(ov(&a, &rect(2.0, 0.0, 4.0, 1.0)).is_none());
    assert!(ov(&a, &rect(2.0, 2.0, 4.0, 4.0)).is_none());
}

#[test]
fn aligned_sides_overlap_gives_one_chord() {
    let a = rect(0.0, 0.0, 2.0, 1.0);
    let b = rect(1.0, 0.0, 3.0, 1.0);
    let o = ov(&a, &b).unwrap();
    assert!((o.area - 1.0).abs() < 1e-15);
    assert!((o.normal - Vec2::new(1.0, 0.0)).norm() < 1e-15);
}

#[test]
fn containment_and_identical_use_fallback() {
    let a = rect(0.0, 0.0, 4.0, 4.0);
    let b = rect(1.0, 1.5, 2.0, 2.0);
    let o = ov(&a, &b).unwrap();
    assert!((o.area - 0.5).abs() < 1e-15);
    assert!(o.chord.is_none());
    assert!((o.contact_point - Vec2::new(1.5, 1.75)).norm() < 1e-15);
    let dc = c(&b) - c(&a);
    assert!((o.normal - dc.normalized()).norm() < 1e-15);
    let o2 = ov(&b, &a).unwrap();
    assert!((o2.area - 0.5).abs() < 1e-15);
    assert!((o2.normal + dc.normalized()).norm() < 1e-15);
    // identical polygons: the whole area, unit normal
    let h = regular(7, 1.3, Vec2::new(5.0, -2.0), 0.3);
    let o3 = ov(&h, &h).unwrap();
    assert!((o3.area - mass_properties(&h).area).abs() < 1e-14);
    assert!((o3.normal.norm() - 1.0).abs() < 1e-15);
}

#[test]
fn rotated_pairs_symmetric_and_bounded() {
    let mut worst: f64 = 0.0;
    for k in 0..200 {
        let ang = 0.0317 * k as f64;
        let a = regular(6, 1.0, Vec2::ZERO, 0.1);
        let b = rotate_about(&regular(8, 0.9, Vec2::new(1.2, 0.4), 0.0), Vec2::new(1.2, 0.4), ang);
        let oab = ov(&a, &b).unwrap();
        let oba = ov(&b, &a).unwrap();
        worst = worst.max((oab.area - oba.area).abs() / oab.area);
        assert!(oab.area <= mass_properties(&b).area);
        assert!((oab.normal.norm() - 1.0).abs() < 1e-14);
        assert!(oab.normal.dot(c(&b) - c(&a)) > 0.0);
        assert!(oab.chord.is_some());
    }
    assert!(worst < 1e-12, "worst asymmetry {worst}");
    // a square turned by 45 degrees over a square: octagon of known area
    let a = rect(-1.0, -1.0, 1.0, 1.0);
    let b = rotate_about(&a, Vec2::ZERO, std::f64::consts::FRAC_PI_4);
    let o = ov(&a, &b).unwrap();
    let expect = 8.0 * (2.0f64.sqrt() - 1.0); // regular octagon with inradius 1
    assert!((o.area - expect).abs() < 1e-13);
}

/// Two neighbours sharing the side v1 -> v2 of `a` (reversed in `b`).
fn neighbours(at: Vec2) -> (Vec<Vec2>, Vec<Vec2>) {
    let p = |x: f64, y: f64| at + Vec2::new(x, y);
    let a = vec![p(0.0, 0.0), p(1.0, 0.2), p(0.9, 1.3), p(0.1, 1.1), p(-0.2, 0.5)];
    let b = vec![p(1.0, 0.2), p(2.0, 0.1), p(2.1, 1.2), p(0.9, 1.3)];
    assert!(is_convex_ccw(&a) && is_convex_ccw(&b));
    (a, b)
}

/// Penetration of b's copy of the shared side into a, at both of its ends (from the actual
/// rounded coordinates), and the exact area of the resulting sliver for straight sides.
fn sliver_reference(a: &[Vec2], bp: &[Vec2]) -> f64 {
    let (v1, v2) = (a[1], a[2]);
    let e = v2 - v1;
    let len = e.norm();
    let n = Vec2::new(e.y, -e.x) * (1.0 / len); // outward normal of a's side
    let d1 = -(bp[0] - v1).dot(n);
    let d2 = -(bp[3] - v1).dot(n);
    if d1 >= 0.0 && d2 >= 0.0 {
        0.5 * len * (d1 + d2)
    } else if d1 > 0.0 {
        0.5 * len * d1 * d1 / (d1 - d2)
    } else if d2 > 0.0 {
        0.5 * len * d2 * d2 / (d2 - d1)
    } else {
        0.0
    }
}

fn outward_normal(a: &[Vec2]) -> Vec2 {
    let e = a[2] - a[1];
    Vec2::new(e.y, -e.x).normalized()
}

#[test]
fn near_touching_neighbours_area_is_side_times_depth() {
    for at in [Vec2::ZERO, Vec2::new(100.0, 50.0), Vec2::new(-37.0, 12.5)] {
        let (a, b) = neighbours(at);
        let n = outward_normal(&a);
        let side = (a[2] - a[1]).norm();
        // exactly shared side, and slight separations: nothing (or a rounding-level sliver)
        for d in [0.0, 1e-15, 1e-13, 1e-9] {
            let bs = shift(&b, n * d);
            if let Some(o) = ov(&a, &bs) {
                assert!(o.area <= 1e-15 * side, "separation {d}: area {}", o.area);
            }
        }
        for k in 0..=14 {
            let d = 1e-13 * 10f64.powf(k as f64 * 0.5);
            // pure push, push + rotation (both ends inside), push + strong rotation (the
            // sides cross), and a shear moving only one end of the side
            let m = 0.5 * (a[1] + a[2]);
            let cases: Vec<Vec<Vec2>> = vec![
                shift(&b, n * -d),
                shift(&rotate_about(&b, m, 0.4 * d / side), n * -d),
                shift(&rotate_about(&b, m, -0.3 * d / side), n * -d),
                shift(&rotate_about(&b, m, 4.0 * d / side), n * -d),
                {
                    let mut s = b.clone();
                    s[0] -= n * (2.0 * d);
                    s
                },
            ];
            for (ci, bp) in cases.iter().enumerate() {
                let expect = sliver_reference(&a, bp);
                for o in [ov(&a, bp), ov(bp, &a)] {
                    let o = o.unwrap_or_else(|| panic!("case {ci} d={d:e}: no overlap"));
                    let r = o.area / expect;
                    assert!((r - 1.0).abs() < 0.05, "case {ci} d={d:e} at={at:?}: ratio {r}");
                }
                let o = ov(&a, bp).unwrap();
                assert!(o.normal.dot(n) > 0.999, "case {ci} d={d:e}: normal {:?}", o.normal);
                if ci < 3 {
                    let (p, q) = o.chord.unwrap_or_else(|| panic!("chord case {ci} d={d:e} at={at:?} {o:?}"));
                    assert!(((p - q).norm() / side - 1.0).abs() < 1e-3);
                }
            }
        }
    }
}

#[test]
fn translation_far_from_origin_keeps_area() {
    let a = regular(7, 1.1, Vec2::new(0.3, 0.2), 0.2);
    let b = regular(6, 0.8, Vec2::new(1.7, 0.9), 0.5);
    let base = ov(&a, &b).unwrap();
    for off in [Vec2::new(1e5, 0.0), Vec2::new(1e5, -3e4), Vec2::new(-2e5, 7e5)] {
        let o = ov(&shift(&a, off), &shift(&b, off)).unwrap();
        assert!((o.area / base.area - 1.0).abs() < 1e-6);
        assert!((o.normal - base.normal).norm() < 1e-6);
    }
    // a thin sliver far away keeps its digits
    let (a, b) = neighbours(Vec2::new(1e5, 0.0));
    let n = outward_normal(&a);
    let bp = shift(&b, n * -1e-9);
    let r = ov(&a, &bp).unwrap().area / sliver_reference(&a, &bp);
    assert!((r - 1.0).abs() < 0.05, "ratio {r}");
}

#[test]
fn bad_input_gives_none() {
    let a = rect(0.0, 0.0, 1.0, 1.0);
    assert!(overlap(&a[..2], Vec2::ZERO, &a, Vec2::ZERO).is_none());
    let nan = vec![Vec2::new(f64::NAN, 0.0), Vec2::new(1.0, 0.0), Vec2::new(0.0, 1.0)];
    assert!(overlap(&nan, Vec2::ZERO, &a, Vec2::ZERO).is_none());
    let big = regular(MAX_VERTICES + 1, 1.0, Vec2::ZERO, 0.0);
    assert!(overlap(&big, Vec2::ZERO, &a, Vec2::ZERO).is_none());
    let most = regular(MAX_VERTICES, 1.0, Vec2::ZERO, 0.0);
    let most2 = regular(MAX_VERTICES, 1.0, Vec2::new(0.5, 0.1), 0.05);
    assert!(overlap(&most, c(&most), &most2, c(&most2)).is_some());
}

/// Worst differences seen between the clip and the plain clip (`reference`), each in units of
/// its rounding-level bound (1 = at the bound): u = 2^-53, D = extent of the two boxes (as the
/// clip takes it), P = perimeter of the clipped polygon, L = chord length.
#[derive(Default, Debug)]
struct Worst {
    /// |dA| / (64 u D P): the area moves by at most perimeter x vertex error.
    area: f64,
    /// |d contact point| / (64 u D max(1, L^2 / A)) (chord midpoint, or centroid in the
    /// fallback): a crossing of two sides at an angle ~ A / L^2 moves by error / angle.
    point: f64,
    /// |d normal| L / (64 u D): the chord direction moves by endpoint error / length.
    normal: f64,
    /// One finds an overlap, the other none: its area over the area bound.
    lone_area: f64,
    compared: usize,
}

const U: f64 = f64::EPSILON / 2.0;

fn extent_and_perimeter(a: &[Vec2], b: &[Vec2]) -> (f64, f64) {
    let (lo, hi) = bbox(&[a, b].concat());
    let n = a.len();
    let perimeter = (0..n).map(|k| (a[(k + 1) % n] - a[k]).norm()).sum();
    ((hi.x - lo.x) + (hi.y - lo.y), perimeter)
}

impl Worst {
    /// Compares the clip with the reference on (a, b) and on (b, a); true when (a, b) overlap.
    fn compare(&mut self, a: &[Vec2], b: &[Vec2], ca: Vec2, cb: Vec2, what: &str) -> bool {
        for (x, y, cx, cy) in [(a, b, ca, cb), (b, a, cb, ca)] {
            let new = overlap(x, cx, y, cy);
            let old = reference::overlap_reference(x, cx, y, cy, ChordRule::FarthestPair);
            let (d, p) = extent_and_perimeter(x, y);
            let bound = 64.0 * U * d;
            match (new, old) {
                (Some(n), Some(o)) => {
                    self.area = self.area.max((n.area - o.area).abs() / (bound * p));
                    let length = o.chord.map_or(1.0, |(p, q)| (q - p).norm());
                    // Where two nearly parallel sides cross (a "scissor" sliver, depth ~ A / L),
                    // the crossing is determined along them only to (vertex error) / (angle),
                    // angle ~ A / L^2.
                    let conditioning = (length * length / o.area).max(1.0);
                    self.point = self.point.max((n.contact_point - o.contact_point).norm() / (bound * conditioning));
                    self.normal = self.normal.max((n.normal - o.normal).norm() * length / bound);
                    assert_eq!(n.chord.is_some(), o.chord.is_some(), "{what}: {n:?} vs {o:?}");
                    self.compared += 1;
                }
                (Some(n), None) | (None, Some(n)) => self.lone_area = self.lone_area.max(n.area / (bound * p)),
                (None, None) => {}
            }
        }
        overlap(a, ca, b, cb).is_some()
    }

    fn assert_within_rounding(&self, what: &str) {
        println!("{what}: {self:?}");
        assert!(self.compared > 0, "{what}: nothing compared");
        for (name, v) in [("area", self.area), ("point", self.point), ("normal", self.normal), ("lone area", self.lone_area)] {
            assert!(v <= 1.0, "{what}: {name} differs by {v} x its rounding bound ({self:?})");
        }
    }
}

#[test]
fn same_as_reference_to_rounding_on_near_touching_and_random_pairs() {
    let mut rng = crate::geometry::rng::SplitMix64::new(7);
    let (mut some, mut none) = (0, 0);
    let (mut slivers, mut random) = (Worst::default(), Worst::default());
    for trial in 0..20000 {
        let at = Vec2::new(rng.next_f64() * 2e3 - 1e3, rng.next_f64() * 2e3 - 1e3);
        let (a, b) = neighbours(at);
        let n = outward_normal(&a);
        let m = 0.5 * (a[1] + a[2]);
        // Separations and pushes from 1e-17 to 1e-3 m, both signs, small turns.
        let d = (if rng.next_f64() < 0.5 { -1.0 } else { 1.0 }) * 10f64.powf(-17.0 + 14.0 * rng.next_f64());
        let turn = (rng.next_f64() - 0.5) * 10f64.powf(-16.0 + 13.0 * rng.next_f64());
        let bp = shift(&rotate_about(&b, m, turn), n * d);
        if slivers.compare(&a, &bp, c(&a), c(&bp), &format!("neighbours {trial}")) {
            some += 1;
        } else {
            none += 1;
        }
        // Two random regular polygons at random distances.
        let na = 4 + (rng.next_u64() % 9) as usize;
        let nb = 4 + (rng.next_u64() % 9) as usize;
        let pa = regular(na, 1.0, at, rng.next_f64());
        let off = Vec2::new(rng.next_f64() * 4.4 - 2.2, rng.next_f64() * 4.4 - 2.2);
        let pb = regular(nb, 0.3 + rng.next_f64(), at + off, rng.next_f64());
        random.compare(&pa, &pb, c(&pa), c(&pb), &format!("regular {trial}"));
    }
    assert!(some > 1000 && none > 1000, "some {some} none {none}");
    slivers.assert_within_rounding("near-touching neighbours");
    random.assert_within_rounding("random regular pairs");
}

/// The 1e-13 m slivers of docs/MODEL.md Appendix A: pushed, turned and sheared neighbours, at and
/// far from the origin, agree with the plain clip to rounding.
#[test]
fn same_as_reference_to_rounding_on_thinnest_slivers() {
    let mut worst = Worst::default();
    for at in [Vec2::ZERO, Vec2::new(100.0, 50.0), Vec2::new(-37.0, 12.5), Vec2::new(1e5, -3e4)] {
        let (a, b) = neighbours(at);
        let n = outward_normal(&a);
        let side = (a[2] - a[1]).norm();
        let m = 0.5 * (a[1] + a[2]);
        for d in [1e-13, 3e-13, 1e-12, 1e-11] {
            for bp in [
                shift(&b, n * -d),
                shift(&rotate_about(&b, m, 0.4 * d / side), n * -d),
                shift(&rotate_about(&b, m, 4.0 * d / side), n * -d),
                shift(&b, n * d),
            ] {
                worst.compare(&a, &bp, c(&a), c(&bp), &format!("sliver {d:e} at {at:?}"));
            }
        }
    }
    worst.assert_within_rounding("1e-13 m slivers");
}

#[test]
fn same_as_reference_to_rounding_on_simulated_pairs() {
    use crate::model::FluidModel;
    use crate::{Params, Simulation};
    for tectonic in [false, true] {
        let params = if tectonic {
            Params::tectonic_benchmark()
        } else {
            Params { fluid_model: FluidModel::Injection, ..Params::default() }
        };
        let mut sim = Simulation::from_lattice(params, 10, 10, 4.8, 1.0, 3).unwrap();
        let mut worst = Worst::default();
        for _ in 0..6 {
            sim.step(200).unwrap();
            let bodies = &sim.model.bodies;
            for &(i, j) in &sim.neighbors.pairs {
                let (a, b) = (bodies.vertices(i), bodies.vertices(j));
                worst.compare(a, b, bodies.position[i], bodies.position[j], &format!("pair {i} {j}"));
            }
        }
        worst.assert_within_rounding(if tectonic { "tectonic 10x10" } else { "injection 10x10" });
    }
}

/// The first pass of a pushed neighbour is by the side of `b` that it shares with `a`.
#[test]
fn first_pass_is_the_shared_side_of_a_pushed_neighbour() {
    for at in [Vec2::new(3.0, -2.0), Vec2::new(1e5, -3e4)] {
        let (a, b) = neighbours(at);
        let bp = shift(&b, outward_normal(&a) * -1e-6);
        let o = a[0];
        // Local and closed (first vertex repeated), as the clip passes them.
        let lb: Vec<Vec2> = bp.iter().chain(&bp[..1]).map(|&p| p - o).collect();
        // b's side 3 runs from b[3] = a[2] to b[0] = a[1]: the shared side.
        assert_eq!(facing_side(&lb, c(&a) - o), 3);
        let la: Vec<Vec2> = a.iter().chain(&a[..1]).map(|&p| p - o).collect();
        // and the other way round: a's side 1 (a[1] -> a[2]).
        assert_eq!(facing_side(&la, c(&bp) - o), 1);
    }
}

/// A pass with several runs of outside vertices (a non-convex input, as rounding could make of
/// nearly collinear vertices) takes the vertex-by-vertex loop and agrees with the plain clip.
#[test]
fn several_outside_runs_take_the_general_pass() {
    // A "crown": vertices alternately above and below the clip line y = 0.5.
    let a: Vec<Vec2> = vec![
        Vec2::new(0.0, 0.0),
        Vec2::new(4.0, 0.0),
        Vec2::new(4.0, 1.0),
        Vec2::new(3.0, 0.2),
        Vec2::new(2.0, 1.0),
        Vec2::new(1.0, 0.2),
        Vec2::new(0.0, 1.0),
    ];
    let b = rect(-1.0, -1.0, 5.0, 0.5);
    let new = overlap(&a, c(&a), &b, c(&b)).unwrap();
    let old = reference::overlap_reference(&a, c(&a), &b, c(&b), ChordRule::FarthestPair).unwrap();
    assert!((new.area - old.area).abs() < 1e-14, "{new:?} vs {old:?}");
    assert!((new.centroid - old.centroid).norm() < 1e-14);
    // Independent: 4 x 0.5 minus the two dips of the crown below y = 0.5 (triangles 0.75 wide,
    // 0.3 high: the teeth rise 0.8 per unit from y = 0.2).
    assert!((new.area - (2.0 - 2.0 * 0.5 * 0.75 * 0.3)).abs() < 1e-14, "area {}", new.area);
}

thread_local! {
    /// How often the sliver shortcut ran with 0, 1 or 2 cutting end passes (this thread).
    static SHORTCUT_CUTS: std::cell::Cell<[usize; 3]> = const { std::cell::Cell::new([0; 3]) };
}

/// Called by the sliver shortcut of [`clip_overlap`] with the number of end passes that cut.
pub(super) fn note_sliver_shortcut(cuts: usize) {
    SHORTCUT_CUTS.with(|c| {
        let mut v = c.get();
        v[cuts] += 1;
        c.set(v);
    });
}

/// Every field of an overlap as bits, so that -0.0 and 0.0 (or two NaNs) are told apart.
fn overlap_bits(o: &Option<Overlap>) -> Option<Vec<u64>> {
    o.map(|o| {
        let mut v = vec![o.area.to_bits()];
        for p in [o.centroid, o.contact_point, o.normal] {
            v.extend([p.x.to_bits(), p.y.to_bits()]);
        }
        if let Some((p, q)) = o.chord {
            v.extend([p.x.to_bits(), p.y.to_bits(), q.x.to_bits(), q.y.to_bits()]);
        }
        v
    })
}

/// Calls `visit` on the pairs the bitwise tests compare: pushed and turned neighbours sharing a
/// side (1e-15..1e-3 m deep, far from the origin too), rectangles side by side, lattice hexagons,
/// deep random regular pairs, and every candidate pair of a 10x10 tectonic run.
fn for_each_test_pair(mut visit: impl FnMut(&[Vec2], &[Vec2], &dyn Fn() -> String)) {
    let mut rng = crate::geometry::rng::SplitMix64::new(19);
    for trial in 0..20000 {
        let scale = [1.0, 1e3, 1e5][trial % 3];
        let at = Vec2::new((rng.next_f64() - 0.5) * scale, (rng.next_f64() - 0.5) * scale);
        let (a, b) = neighbours(at);
        let n = outward_normal(&a);
        let side = (a[2] - a[1]).norm();
        let m = a[1] + (a[2] - a[1]) * rng.next_f64();
        let d = (if rng.next_f64() < 0.8 { -1.0 } else { 1.0 }) * 10f64.powf(-15.0 + 12.0 * rng.next_f64());
        // Turns from none to several times depth / side (then the shared sides cross).
        let turn = (rng.next_f64() - 0.5) * 10.0 * d.abs() / side * [0.0, 0.1, 1.0][trial % 3];
        let mut bp = shift(&rotate_about(&b, m, turn), n * d);
        if trial % 7 == 0 {
            // Shear: one end of b's copy of the shared side pushed further.
            let k = if trial % 2 == 0 { 0 } else { 3 };
            bp[k] -= n * (2.0 * d.abs());
        }
        visit(&a, &bp, &|| format!("neighbours {trial} d={d:e} turn={turn:e} at={at:?}"));
        // Exactly collinear top and bottom sides: rectangles side by side.
        let h = 0.5 + rng.next_f64();
        let ra = rect(at.x, at.y, at.x + 1.0, at.y + h);
        let dy = [0.0, 1e-9 * (rng.next_f64() - 0.5), 0.1 * (rng.next_f64() - 0.5)][trial % 3];
        let rb = rect(at.x + 1.0 + d, at.y + dy, at.x + 2.0 + d, at.y + h + dy);
        visit(&ra, &rb, &|| format!("rectangles {trial} d={d:e} dy={dy:e}"));
        // Lattice hexagons sharing a side (collinear to rounding), touching or pushed.
        let r = 0.7;
        let ha = regular(6, r, at, 0.0);
        let dir = Vec2::new(0.5 * 3f64.sqrt(), 0.5);
        let hb = regular(6, r, at + dir * (3f64.sqrt() * r + [0.0, d][trial % 2]), 0.0);
        visit(&ha, &hb, &|| format!("hexagons {trial} d={d:e}"));
        // Deep random pairs.
        let pa = regular(4 + (rng.next_u64() % 9) as usize, 1.0, at, rng.next_f64());
        let off = Vec2::new(rng.next_f64() * 3.0 - 1.5, rng.next_f64() * 3.0 - 1.5);
        let pb = regular(4 + (rng.next_u64() % 9) as usize, 0.3 + rng.next_f64(), at + off, rng.next_f64());
        visit(&pa, &pb, &|| format!("regular {trial}"));
    }
    use crate::{Params, Simulation};
    let mut sim = Simulation::from_lattice(Params::tectonic_benchmark(), 10, 10, 4.8, 1.0, 3).unwrap();
    for _ in 0..4 {
        sim.step(300).unwrap();
        let bodies = &sim.model.bodies;
        for &(i, j) in &sim.neighbors.pairs {
            visit(bodies.vertices(i), bodies.vertices(j), &|| format!("pair {i} {j}"));
        }
    }
}

/// The sliver shortcut gives the same bits as the passes round `b` with box tests, on
/// neighbour slivers with ends cut by none, one or both of b's end sides (pushed, turned both
/// ways, turned until the shared sides cross, one end sheared), exactly collinear sides
/// (rectangles and lattice hexagons, touching and pushed), far from the origin, deep random
/// pairs and the candidate pairs of a simulated rock.
#[test]
fn sliver_shortcut_changes_no_bit() {
    SHORTCUT_CUTS.with(|c| c.set([0; 3]));
    let mut compared = 0usize;
    for_each_test_pair(|a, b, what| {
        for (x, y) in [(a, b), (b, a)] {
            let with = clip_overlap(x, c(x), y, c(y), ChordRule::FarthestPair, true);
            let without = clip_overlap(x, c(x), y, c(y), ChordRule::FarthestPair, false);
            assert_eq!(overlap_bits(&with), overlap_bits(&without), "{}: {with:?} vs {without:?}", what());
            compared += 1;
        }
    });
    let cuts = SHORTCUT_CUTS.with(|c| c.get());
    println!("compared {compared}, shortcut with 0/1/2 cutting end passes: {cuts:?}");
    assert!(cuts.iter().all(|&k| k > 500), "shortcut paths not all exercised: {cuts:?}");
}

/// The x86-64-v3 build of the clip gives every bit of the baseline build, with both chord rules
/// (a CPU without those features has nothing to compare and says so).
#[test]
#[cfg(target_arch = "x86_64")]
fn v3_build_changes_no_bit() {
    if !v3::cpu_supports() {
        println!("this CPU has no x86-64-v3: nothing to compare");
        return;
    }
    let mut compared = 0usize;
    for_each_test_pair(|a, b, what| {
        for (x, y) in [(a, b), (b, a)] {
            for rule in [ChordRule::FarthestPair, ChordRule::AreaGradient] {
                let baseline = overlap_baseline(x, c(x), y, c(y), rule);
                // SAFETY: the features were detected above.
                let v3 = unsafe { v3::overlap_v3(x, c(x), y, c(y), rule) };
                assert_eq!(overlap_bits(&baseline), overlap_bits(&v3), "{}: {baseline:?} vs {v3:?}", what());
                compared += 1;
            }
        }
    });
    println!("compared {compared}");
    assert!(compared > 300_000);
}

/// The compare-and-select box is the box of `f64::min` / `max` (finite input), and the local
/// copies written on the way are `p - o`.
#[test]
fn box_by_select_is_the_min_max_box() {
    let mut rng = crate::geometry::rng::SplitMix64::new(23);
    for _ in 0..2000 {
        let n = 3 + (rng.next_u64() % 22) as usize;
        let p: Vec<Vec2> = (0..n).map(|_| Vec2::new(rng.next_f64() * 2e3 - 1e3, rng.next_f64() - 0.5)).collect();
        let lo = p.iter().fold(Vec2::new(f64::INFINITY, f64::INFINITY), |m, q| Vec2::new(m.x.min(q.x), m.y.min(q.y)));
        let hi = p.iter().fold(Vec2::new(-f64::INFINITY, -f64::INFINITY), |m, q| Vec2::new(m.x.max(q.x), m.y.max(q.y)));
        assert_eq!(bbox(&p), (lo, hi));
        let o = p[0];
        let mut local = [const { MaybeUninit::<Vec2>::uninit() }; MAX_VERTICES];
        assert_eq!(bbox_and_local(&p, o, &mut local), (lo, hi));
        for (k, q) in p.iter().enumerate() {
            // SAFETY: slots 0..n were written by bbox_and_local.
            assert_eq!(unsafe { local[k].assume_init() }, *q - o);
        }
    }
}

#[test]
fn packed_signed_distances_are_the_scalar_ones() {
    // Every count (odd ones end in the scalar tail), coordinates over many scales, vertices on
    // the line (zero and negative-zero distances) and NaN.
    let mut rng = crate::geometry::rng::SplitMix64::new(29);
    let mut s = [const { MaybeUninit::uninit() }; CAP];
    for n in 1..=CAP {
        for trial in 0..300 {
            let scale = 10f64.powi((trial % 31) as i32 - 15);
            let mut r = || (rng.next_f64() - 0.5) * scale;
            let (p0, e) = (Vec2::new(r(), r()), Vec2::new(r(), r()));
            let mut pts: Vec<Vec2> = (0..n).map(|_| Vec2::new(r(), r())).collect();
            if trial % 5 == 0 {
                pts[trial % n] = p0; // exactly on the line: +0 or -0
            }
            if trial % 7 == 0 {
                pts[(trial / 7) % n].y = f64::NAN;
            }
            let outside = signed_distances(&pts, p0, e, &mut s);
            for (k, &p) in pts.iter().enumerate() {
                let d = e.cross(p - p0);
                // SAFETY: signed_distances wrote s[0..n].
                let got = unsafe { s[k].assume_init() };
                assert_eq!(got.to_bits(), d.to_bits(), "n={n} trial={trial} k={k}");
                assert_eq!((outside >> k) & 1 != 0, !(d >= 0.0), "n={n} trial={trial} k={k}");
            }
            assert_eq!(outside >> n, 0);
        }
    }
}

#[test]
fn packed_facing_side_is_the_scalar_argmin() {
    // Every side count (odd ones end in the scalar tail), regular and random polygons, points
    // inside and outside, exact ties (squares: two sides equally far) and NaN.
    let scalar = |lb: &[Vec2], c: Vec2| {
        let nb = lb.len() - 1;
        let (mut best, mut best_d) = (0usize, f64::INFINITY);
        for k in 0..nb {
            let e = lb[k + 1] - lb[k];
            let d = e.cross(c - lb[k]) / (e.x.abs() + e.y.abs());
            if d < best_d {
                (best, best_d) = (k, d);
            }
        }
        best
    };
    let mut rng = crate::geometry::rng::SplitMix64::new(31);
    for nb in 3..=MAX_VERTICES {
        for trial in 0..300 {
            let scale = 10f64.powi((trial % 21) as i32 - 10);
            let mut p = if trial % 3 == 0 {
                regular(nb, scale, Vec2::ZERO, rng.next_f64())
            } else {
                (0..nb).map(|_| Vec2::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5) * scale).collect()
            };
            if trial % 11 == 0 && nb == 4 {
                p = rect(0.0, 0.0, scale, scale);
            }
            if trial % 13 == 0 {
                p[trial % nb].x = f64::NAN;
            }
            p.push(p[0]);
            let c = Vec2::new(rng.next_f64() - 0.5, rng.next_f64() - 0.5) * (3.0 * scale);
            let c = if trial % 11 == 0 { Vec2::new(2.0 * scale, 2.0 * scale) } else { c };
            assert_eq!(facing_side(&p, c), scalar(&p, c), "nb={nb} trial={trial}");
        }
    }
}

#[test]
fn the_boundary_on_b_joins_a_run_that_wraps_past_the_first_vertex() {
    // A unit square whose edges 3 (0,1)->(0,0) and 0 (0,0)->(1,0) lie on b: one run from
    // (0,1) to (1,0), even though the list of edges starts in its middle.
    let square = rect(0.0, 0.0, 1.0, 1.0);
    let on = |labels: [bool; 4]| BoundaryOnB::of(&square, |i| labels[i]);
    let wrapped = on([true, false, false, true]);
    assert_eq!(wrapped.sum, Vec2::new(1.0, -1.0));
    assert!((wrapped.run_length - 2f64.sqrt()).abs() < 1e-15);
    assert!((wrapped.weighted_midpoints * (1.0 / wrapped.run_length) - Vec2::new(0.5, 0.5)).norm() < 1e-15);
    // Two runs (edges 0 and 2): their chords weigh 1 each, midpoints (0.5, 0) and (0.5, 1).
    let two = on([true, false, true, false]);
    assert_eq!(two.sum, Vec2::ZERO);
    assert_eq!((two.run_length, two.weighted_midpoints), (2.0, Vec2::new(1.0, 1.0)));
    // The moment: sum of (q - p) . (p + q) / 2 = (|q|^2 - |p|^2) / 2 along the run.
    assert!((wrapped.moment - 0.0).abs() < 1e-15, "|(1,0)|^2 = |(0,1)|^2");
}
