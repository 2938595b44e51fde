//! The clip as stages over `L` independent pairs ("lanes") in lockstep.
//!
//! A sliver pair is a chain of dependent divisions and square roots (facing side, the crossings
//! of three passes, the centroid, the chord's normal), each waiting for the one before, so one
//! pair leaves most of the core idle. Running every stage for all lanes before the next stage
//! puts the independent chains of `L` pairs within reach of the out-of-order window, which
//! overlaps one pair's divisions with the other's. Every lane does exactly the scalar
//! operations of the one-pair clip in the same order (`L = 1` *is* the one-pair clip), so the
//! results are bitwise the same whatever the lane count and whichever pairs share a call.
//!
//! Lanes go their own way where the data decide: a pair rejected by the boxes, or left with no
//! area, drops out; a pair that does not take the sliver shortcut runs the general pass loop on
//! its own, after the lockstep passes of the others.

use std::mem::MaybeUninit;
use std::ptr::addr_of_mut;

use super::{
    bbox_and_local, bounding_box, facing_side, finish_overlap, Clipper, Overlap, Stack, Vec2, CAP,
    MAX_VERTICES, SEPARATION_MARGIN,
};

/// Where a lane is between stages.
#[derive(Clone, Copy, PartialEq, Eq)]
enum State {
    /// No overlap (rejected, or nothing left).
    Dead,
    /// The first pass cut: the sliver shortcut may apply.
    FirstCut,
    /// The sliver shortcut applies: the two end passes are next.
    Sliver,
    /// The general loop from the second pass on.
    General,
    /// The passes are done: area, centroid and chord are next.
    Clipped,
}

/// One pair's clip in progress: the clip buffers (a's local copy first), b's local copy, the
/// local origin `o = a[0]`, the side of b facing a, and the current polygon's box.
struct Lane {
    clip: Clipper,
    lb: Stack<Vec2, MAX_VERTICES>,
    o: Vec2,
    first: usize,
    centre: Vec2,
    hx: f64,
    hy: f64,
    margin: f64,
}

impl Lane {
    /// A lane in `slot`, built in place: only the counters and scalars are written, the
    /// buffers stay uninitialised (moving or zero-filling a lane would copy ~2.5 kB per pair).
    #[inline(always)]
    fn init_in(slot: &mut MaybeUninit<Lane>) -> &mut Lane {
        let p = slot.as_mut_ptr();
        // SAFETY: every field that is not `MaybeUninit` storage is written before the lane is
        // taken as initialised; the buffers' slots are only read below their counters.
        unsafe {
            for k in 0..2 {
                addr_of_mut!((*p).clip.bufs[k].p.n).write(0);
                addr_of_mut!((*p).clip.bufs[k].on_b).write(0);
            }
            addr_of_mut!((*p).clip.cur).write(0);
            addr_of_mut!((*p).lb.n).write(0);
            addr_of_mut!((*p).o).write(Vec2::ZERO);
            addr_of_mut!((*p).first).write(0);
            addr_of_mut!((*p).centre).write(Vec2::ZERO);
            addr_of_mut!((*p).hx).write(0.0);
            addr_of_mut!((*p).hy).write(0.0);
            addr_of_mut!((*p).margin).write(0.0);
            slot.assume_init_mut()
        }
    }

    #[inline(always)]
    fn nb(&self) -> usize {
        self.lb.n
    }

    #[inline(always)]
    fn step(&self, k: usize) -> usize {
        if k + 1 == self.nb() {
            0
        } else {
            k + 1
        }
    }

    /// Side `side` of b: its start and its direction (local).
    #[inline(always)]
    fn line(&self, side: usize) -> (Vec2, Vec2) {
        let lb = self.lb.as_slice();
        let p0 = lb[side];
        (p0, lb[self.step(side)] - p0)
    }

    /// A pass whose line has the current polygon's whole bounding box inside by more than the
    /// margin finds every vertex inside (the rounding of the box test and of the pass's own
    /// evaluation are far below it), so it can be skipped unevaluated.
    #[inline(always)]
    fn box_inside(&self, (p0, e): (Vec2, Vec2)) -> bool {
        let (ex, ey) = (e.x.abs(), e.y.abs());
        e.cross(self.centre - p0) - (ex * self.hy + ey * self.hx) > self.margin * (ex + ey)
    }

    /// The polygon's box, after a cut.
    #[inline(always)]
    fn refresh_box(&mut self) {
        (self.centre, self.hx, self.hy) = bounding_box(self.clip.polygon().p.as_slice());
    }

    /// The clip by `side`; `None` when it left no polygon, else whether it cut.
    #[inline(always)]
    fn pass(&mut self, side: usize) -> Option<bool> {
        let cut = self.clip.pass(self.line(side));
        if cut && self.clip.polygon().len() < 3 {
            return None;
        }
        Some(cut)
    }

    /// Local copies, the box rejection, the side of b facing a and a's box: `Dead` or `General`
    /// (the first pass is next).
    #[inline(always)]
    fn start(&mut self, a: &[Vec2], centroid_a: Vec2, b: &[Vec2]) -> State {
        let (na, nb) = (a.len(), b.len());
        if !(3..=MAX_VERTICES).contains(&na) || !(3..=MAX_VERTICES).contains(&nb) {
            return State::Dead;
        }
        // World boxes and local copies in one sweep per polygon (both fit: na, nb <=
        // MAX_VERTICES <= CAP, checked above; the copies are wasted on a pair the boxes reject).
        let o = a[0];
        self.o = o;
        let (alo, ahi) = bbox_and_local(a, o, &mut self.clip.bufs[0].p.buf);
        self.clip.bufs[0].p.n = na;
        let (blo, bhi) = bbox_and_local(b, o, &mut self.lb.buf);
        self.lb.n = nb;
        if ahi.x <= blo.x || bhi.x <= alo.x || ahi.y <= blo.y || bhi.y <= alo.y {
            return State::Dead;
        }
        let extent = (ahi.x.max(bhi.x) - alo.x.min(blo.x)) + (ahi.y.max(bhi.y) - alo.y.min(blo.y));
        self.margin = SEPARATION_MARGIN * extent;
        self.first = facing_side(self.lb.as_slice(), centroid_a - o);
        // a's local box is its world box minus o, exactly: rounding is monotone, so min and max
        // commute with subtracting o.
        let (llo, lhi) = (alo - o, ahi - o);
        (self.centre, self.hx, self.hy) = ((llo + lhi) * 0.5, 0.5 * (lhi.x - llo.x), 0.5 * (lhi.y - llo.y));
        State::General
    }

    /// The pass by the side facing a (skipped when the box is inside it): `Dead`, `FirstCut`,
    /// or `General` (it cut nothing; the loop goes on round b).
    #[inline(always)]
    fn first_pass(&mut self) -> State {
        let l = self.line(self.first);
        if self.box_inside(l) {
            return State::General;
        }
        match self.pass(self.first) {
            None => State::Dead,
            Some(false) => State::General,
            Some(true) => {
                self.refresh_box();
                State::FirstCut
            }
        }
    }

    /// Sliver shortcut: when the box of what the first pass left is inside every side of b but
    /// the two next to `first`, only those two can cut, in the loop's order (first + 1, then
    /// first - 1); they are taken without box tests or box refreshes. Exact: later cuts only
    /// shrink the polygon (to rounding, far below the margin), so the far sides skip as they
    /// would after a refresh. `Sliver` or `General`.
    #[inline(always)]
    fn sliver_check(&self) -> State {
        let prev = self.end_sides()[1];
        let mut far_clear = true;
        let mut m = self.step(self.step(self.first));
        while m != prev {
            far_clear &= self.box_inside(self.line(m));
            m = self.step(m);
        }
        if far_clear {
            State::Sliver
        } else {
            State::General
        }
    }

    /// The two sides next to the first, in the order the shortcut clips by them.
    #[inline(always)]
    fn end_sides(&self) -> [usize; 2] {
        let first = self.first;
        [self.step(first), if first == 0 { self.nb() - 1 } else { first - 1 }]
    }

    /// The rest of the loop round b from the side after the first: each pass skipped when the
    /// box is inside its line, the box refreshed after every cut. `Dead` or `Clipped`.
    #[inline(always)]
    fn general_passes(&mut self) -> State {
        let mut side = self.first;
        for _ in 1..self.nb() {
            side = self.step(side);
            if self.box_inside(self.line(side)) {
                continue;
            }
            match self.pass(side) {
                None => return State::Dead,
                Some(true) => self.refresh_box(),
                Some(false) => {}
            }
        }
        State::Clipped
    }

    /// Area, centroid, boundary crossings and chord of the clipped polygon.
    #[inline(always)]
    fn finish(&self, centroid_a: Vec2, centroid_b: Vec2) -> Option<Overlap> {
        let poly = self.clip.polygon();
        let pts = poly.p.as_slice();
        let n = pts.len();

        // Shoelace area and centroid, relative to the first clipped vertex (still local).
        let q0 = pts[0];
        let (mut a2, mut cx, mut cy) = (0.0, 0.0, 0.0);
        for i in 1..n - 1 {
            let p = pts[i] - q0;
            let q = pts[i + 1] - q0;
            let c = p.cross(q);
            a2 += c;
            cx += (p.x + q.x) * c;
            cy += (p.y + q.y) * c;
        }
        let area = 0.5 * a2;
        if area.is_nan() || area <= 0.0 || !area.is_finite() {
            return None;
        }
        let inv_3a2 = 1.0 / (3.0 * a2);
        let centroid = self.o + q0 + Vec2::new(cx * inv_3a2, cy * inv_3a2);

        // Boundary crossing points: vertices where an a-edge meets a b-edge.
        // Bit i of `changes`: the labels of edges i - 1 and i differ.
        let mut cross_buf: Stack<Vec2, CAP> = Stack::new();
        let all = (1u64 << n) - 1; // n <= CAP < 64
        let labels = poly.on_b & all;
        let mut changes = labels ^ (((labels << 1) | (labels >> (n - 1))) & all);
        while changes != 0 {
            let p = pts[changes.trailing_zeros() as usize];
            changes &= changes - 1;
            if !cross_buf.as_slice().contains(&p) {
                cross_buf.push(p);
            }
        }
        finish_overlap(self.o, area, centroid, cross_buf.as_slice(), centroid_b - centroid_a)
    }
}

/// One pair: polygon `a` with centroid `centroid_a`, polygon `b` with `centroid_b`.
pub type Pair<'a> = (&'a [Vec2], Vec2, &'a [Vec2], Vec2);

/// The overlaps of `L` independent pairs, each stage run for every lane before the next (see the
/// module comment); with or without the sliver shortcut (the tests check that it changes no bit).
#[inline(always)]
pub(super) fn clip_lanes<const L: usize>(pairs: [Pair<'_>; L], sliver_shortcut: bool) -> [Option<Overlap>; L] {
    let mut slots: [MaybeUninit<Lane>; L] = [const { MaybeUninit::uninit() }; L];
    let lanes = slots.each_mut().map(Lane::init_in);
    let mut state = [State::Dead; L];
    for l in 0..L {
        let (a, ca, b, _) = pairs[l];
        state[l] = lanes[l].start(a, ca, b);
    }
    for l in 0..L {
        if state[l] == State::General {
            state[l] = lanes[l].first_pass();
        }
    }
    for l in 0..L {
        if state[l] == State::FirstCut {
            state[l] = if sliver_shortcut { lanes[l].sliver_check() } else { State::General };
        }
    }
    // The shortcut's two end passes, one at a time across the lanes; then the general loop,
    // lane by lane, for the pairs that did not take it.
    let mut cuts = [0usize; L];
    for end in 0..2 {
        for l in 0..L {
            if state[l] == State::Sliver {
                match lanes[l].pass(lanes[l].end_sides()[end]) {
                    None => state[l] = State::Dead,
                    Some(cut) => cuts[l] += cut as usize,
                }
            }
        }
    }
    for l in 0..L {
        match state[l] {
            State::Sliver => {
                #[cfg(test)]
                super::tests::note_sliver_shortcut(cuts[l]);
                state[l] = State::Clipped;
            }
            State::General => state[l] = lanes[l].general_passes(),
            _ => {}
        }
    }
    let _ = cuts;
    std::array::from_fn(|l| {
        if state[l] == State::Clipped {
            let (_, ca, _, cb) = pairs[l];
            lanes[l].finish(ca, cb)
        } else {
            None
        }
    })
}
