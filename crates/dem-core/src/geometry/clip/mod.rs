//! Overlap of two convex polygons: area, chord, contact point and normal of Eq. (5).
//!
//! Guarantees: allocation-free (fixed stack buffers), no epsilon in
//! the inside tests, coordinates taken relative to a local origin so that slivers 1e-13 m deep far
//! from the world origin keep their digits; the area is continuous in the positions.
//!
//! Algorithm: Sutherland–Hodgman clip of `a` by every edge line of `b`, in coordinates relative
//! to `a[0]`. Inside means a signed distance `>= 0` (exactly, no tolerance). A vertex lying
//! exactly on the clip line is kept once and never duplicated by an intersection point. The
//! crossing point of an edge with a clip line is interpolated from both signed distances
//! (`t = s_q / (s_q - s_p)`, both of opposite sign so no cancellation, clamped to [0, 1]).
//! Every output edge remembers whether it lies on the boundary of `a` or of `b`; a vertex where
//! an `a`-edge meets a `b`-edge is a boundary crossing point. With exactly two distinct crossing
//! points the chord joins them. With more than two (a thin sliver between pushed neighbours
//! typically has one crossing at one end and three at the other, exactly, not by rounding) the
//! chord joins the two farthest apart, which spans the sliver. With fewer than two
//! (containment, identical polygons) the normal is along `centroid_b - centroid_a` and the
//! contact point is the centroid of the overlap.
//!
//! Cost (docs/PERFORMANCE.md): the first pass is by the side of `b` facing `a`'s centroid (for
//! compressed bonded neighbours the shared side, which leaves a thin sliver at once; for
//! separated pairs usually nothing). The others follow round `b`, each skipped unevaluated when
//! the current polygon's bounding box lies inside its line by more than the clip's rounding
//! (exact: such a pass finds every vertex inside and cuts nothing). A pass whose outside vertices
//! form one run (the convex case) copies the inside run and appends the two crossings without a
//! branch per vertex. Sliver shortcut: when the box left by the first pass is inside every far
//! side of `b` (all but the two next to the first), the two end passes run with no box tests
//! and no box refresh (bitwise the same result: the skipped tests could only have skipped
//! passes that cut nothing). No buffer is zero-filled (`MaybeUninit` stacks written as they
//! fill), the edge labels are one bit mask, and the boxes are taken by compare and select (no
//! NaN fix-up per vertex), with the local copies in the same sweep. The clip is bound by its
//! instruction count, not by its chain of divisions (docs/PERFORMANCE.md): on x86-64 the signed
//! distances of a pass are taken two vertices per SSE2 instruction (the same IEEE operations), and
//! a CPU with AVX2, BMI and FMA runs a second build of the same source for those features
//! ([`overlap_with`]; the same bits). The intersection is the
//! same set as with the passes in `b`'s order (the plain clip, `reference`), but its vertices
//! come out in another order and rounding: results agree with it to rounding level, not
//! bitwise (bounded by tests).

use std::mem::MaybeUninit;

use super::Vec2;

/// Largest number of vertices a polygon may have.
pub const MAX_VERTICES: usize = 24;

/// Capacity of the clip buffers: a convex clip has at most `n_a + n_b` vertices.
const CAP: usize = 2 * MAX_VERTICES + 4;
const _: () = assert!(CAP <= 64, "edge labels are one u64 bit mask");

/// The overlap of polygon `a` with polygon `b`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Overlap {
    /// Area of the intersection (m^2).
    pub area: f64,
    /// Centroid of the intersection.
    pub centroid: Vec2,
    /// Where the repulsion acts: midpoint of the chord, or the centroid in the fallback case.
    pub contact_point: Vec2,
    /// Unit normal of the repulsion, pointing from `a` towards `b` (force on b is along it).
    pub normal: Vec2,
    /// The two points where the boundaries cross, when there are exactly two; when there are
    /// more (thin slivers cross three times at one end) the two farthest apart. `None` in the
    /// fallback (no crossings: containment, identical polygons).
    pub chord: Option<(Vec2, Vec2)>,
}

/// How the chord (the normal, the contact point and, for the energy-conserving law, the length)
/// is taken when the boundaries cross more than twice; with two crossings both rules are the
/// chord joining them, bitwise the same (docs/MODEL.md §4).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ChordRule {
    /// The two crossings farthest apart.
    #[default]
    FarthestPair,
    /// The overlap area's gradient: the sum of the pieces of `b`'s boundary inside `a`, acting
    /// on the line the area's rotational gradient gives.
    AreaGradient,
}

/// A fixed-capacity stack array that is never zero-filled: slots `0..n` are initialised.
struct Stack<T: Copy, const N: usize> {
    buf: [MaybeUninit<T>; N],
    n: usize,
}

impl<T: Copy, const N: usize> Stack<T, N> {
    #[inline(always)]
    fn new() -> Self {
        Stack { buf: [const { MaybeUninit::uninit() }; N], n: 0 }
    }
    #[inline(always)]
    fn push(&mut self, v: T) {
        // A convex clip never exceeds the capacity; the guard only keeps broken input from panicking.
        if self.n < N {
            self.buf[self.n].write(v);
            self.n += 1;
        }
    }
    #[inline(always)]
    fn as_slice(&self) -> &[T] {
        // SAFETY: slots 0..n were written by `push` (n <= N).
        unsafe { std::slice::from_raw_parts(self.buf.as_ptr().cast::<T>(), self.n) }
    }
}

/// A polygon under clipping: vertices (local coordinates) and, for edge k -> k+1, whether it
/// lies on the boundary of `b` (bit k of `on_b` set) or of `a`.
struct Buf {
    p: Stack<Vec2, CAP>,
    on_b: u64,
}

impl Buf {
    #[inline(always)]
    fn new() -> Self {
        Buf { p: Stack::new(), on_b: 0 }
    }
    #[inline(always)]
    fn len(&self) -> usize {
        self.p.n
    }
    #[inline(always)]
    fn clear(&mut self) {
        self.p.n = 0;
        self.on_b = 0;
    }
    #[inline(always)]
    fn push(&mut self, p: Vec2, on_b: bool) {
        let n = self.p.n;
        if n < CAP {
            self.on_b |= (on_b as u64) << n;
        }
        self.p.push(p);
    }
    #[inline(always)]
    fn label(&self, k: usize) -> bool {
        (self.on_b >> k) & 1 != 0
    }
}

/// The two clip buffers: the current polygon and the one the next pass writes.
struct Clipper {
    bufs: [Buf; 2],
    cur: usize,
    s: [MaybeUninit<f64>; CAP],
}

impl Clipper {
    #[inline(always)]
    fn polygon(&self) -> &Buf {
        &self.bufs[self.cur]
    }
    /// Clips the current polygon by the left half-plane of p0 -> p0 + e; true when it cut.
    #[inline(always)]
    fn pass(&mut self, (p0, e): (Vec2, Vec2)) -> bool {
        let (first, second) = self.bufs.split_at_mut(1);
        let (src, dst) = if self.cur == 0 { (&first[0], &mut second[0]) } else { (&second[0], &mut first[0]) };
        let cut = clip_half_plane(src, dst, &mut self.s, p0, e);
        self.cur ^= cut as usize;
        cut
    }
}

/// Bounding box (lower and upper corner).
#[inline]
fn bbox(p: &[Vec2]) -> (Vec2, Vec2) {
    p[1..].iter().fold((p[0], p[0]), |bx, &q| widen(bx, q))
}

/// [`bbox`] of `p`, writing `p - o` into `local` on the way (one sweep).
#[inline(always)]
fn bbox_and_local(p: &[Vec2], o: Vec2, local: &mut [MaybeUninit<Vec2>]) -> (Vec2, Vec2) {
    let mut bx = (p[0], p[0]);
    for (slot, &q) in local.iter_mut().zip(p) {
        slot.write(q - o);
        bx = widen(bx, q);
    }
    bx
}

/// The box (lo, hi) widened to take in `q`, by compare and select: one `minpd` / `maxpd` each,
/// where `f64::min` / `max` add a NaN fix-up to every step of the chain. A NaN coordinate is
/// never taken (unless it is the start); only comparisons and differences of the box are used,
/// so the sign of a zero corner does not matter.
#[inline(always)]
fn widen((lo, hi): (Vec2, Vec2), q: Vec2) -> (Vec2, Vec2) {
    let lo = Vec2::new(if q.x < lo.x { q.x } else { lo.x }, if q.y < lo.y { q.y } else { lo.y });
    let hi = Vec2::new(if q.x > hi.x { q.x } else { hi.x }, if q.y > hi.y { q.y } else { hi.y });
    (lo, hi)
}

/// Unit vector by a plain square root (`hypot` is several times slower; lengths here are far
/// from overflow), zero stays zero.
#[inline]
fn unit(v: Vec2) -> Vec2 {
    let n2 = v.norm2();
    if n2 > 0.0 && n2.is_finite() {
        v * (1.0 / n2.sqrt())
    } else {
        v.normalized()
    }
}

/// Point where segment p -> q crosses the line, from the signed distances `sp`, `sq` of
/// opposite signs. Interpolated from the endpoint nearer to the line (chosen by comparing the
/// distances, without a branch; one division).
#[inline(always)]
fn crossing(p: Vec2, q: Vec2, sp: f64, sq: f64) -> Vec2 {
    let near_p = sp.abs() <= sq.abs();
    let (o, f) = if near_p { (p, q) } else { (q, p) };
    let (so, sf) = if near_p { (sp, sq) } else { (sq, sp) };
    let t = (so / (so - sf)).clamp(0.0, 1.0);
    o + t * (f - o)
}

/// The signed distances `e x (p - p0)` of `pts` into `s[0..n]`, and the mask of the outside
/// vertices (bit k: `s[k] < 0` or NaN).
///
/// On x86-64 two vertices per SSE2 instruction (part of the baseline): the same IEEE operations
/// on each vertex as `Vec2::cross` (`e.x * (p.y - p0.y) - e.y * (p.x - p0.x)`), so the same bits,
/// in about half the instructions of the scalar loop.
#[inline(always)]
fn signed_distances(pts: &[Vec2], p0: Vec2, e: Vec2, s: &mut [MaybeUninit<f64>; CAP]) -> u64 {
    let pts = &pts[..pts.len().min(CAP)]; // (always all of them: a buffer holds at most CAP)
    let mut outside = 0u64;
    // One vertex: its distance into s[k], its outside bit (NaN counts as outside).
    let one = |s: &mut [MaybeUninit<f64>; CAP], k: usize, p: Vec2| {
        let d = e.cross(p - p0);
        s[k].write(d);
        ((!(d >= 0.0)) as u64) << k
    };
    #[cfg(not(target_arch = "x86_64"))]
    for (k, &p) in pts.iter().enumerate() {
        outside |= one(s, k, p);
    }
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{
            _mm_cmpnge_pd, _mm_movemask_pd, _mm_mul_pd, _mm_set1_pd, _mm_set_pd, _mm_setzero_pd, _mm_storeu_pd,
            _mm_sub_pd,
        };
        let mut pairs = pts.chunks_exact(2);
        // SAFETY: SSE2 is part of the x86-64 baseline (always available); the store writes the
        // two slots k, k + 1 < pts.len() <= CAP of `s` (`MaybeUninit<f64>` is laid out as f64).
        unsafe {
            let (p0x, p0y, ex, ey) = (_mm_set1_pd(p0.x), _mm_set1_pd(p0.y), _mm_set1_pd(e.x), _mm_set1_pd(e.y));
            let out = s.as_mut_ptr().cast::<f64>();
            for (j, pq) in (&mut pairs).enumerate() {
                let (p, q, k) = (pq[0], pq[1], 2 * j);
                let d = _mm_sub_pd(
                    _mm_mul_pd(ex, _mm_sub_pd(_mm_set_pd(q.y, p.y), p0y)),
                    _mm_mul_pd(ey, _mm_sub_pd(_mm_set_pd(q.x, p.x), p0x)),
                );
                _mm_storeu_pd(out.add(k), d);
                // Not >= 0 (NaN counts as outside).
                outside |= (_mm_movemask_pd(_mm_cmpnge_pd(d, _mm_setzero_pd())) as u64) << k;
            }
        }
        if let [p] = pairs.remainder() {
            outside |= one(s, pts.len() - 1, *p);
        }
    }
    outside
}

/// Clip `cur` (in local coordinates) by the left half-plane of the line p0 -> p0 + e into `out`.
/// Returns false when nothing was cut (then `out` is untouched and `cur` stays valid).
///
/// Inside means `s >= 0`. A vertex exactly on the line is kept once (an exit vertex on the line
/// starts the run along the line; an entry on the line needs no crossing). When the outside
/// vertices form one run (always, for a convex polygon, unless rounding makes nearly collinear
/// vertices alternate) the inside run is copied and the two crossings appended, without a
/// branch per vertex; other sign patterns take the vertex-by-vertex Sutherland–Hodgman loop.
#[inline(always)]
fn clip_half_plane(cur: &Buf, out: &mut Buf, s: &mut [MaybeUninit<f64>; CAP], p0: Vec2, e: Vec2) -> bool {
    let pts = cur.p.as_slice();
    let n = pts.len();
    let outside = signed_distances(pts, p0, e, s);
    if outside == 0 {
        return false;
    }
    // SAFETY: s[0..n] was written just above (n <= CAP).
    let s: &[f64] = unsafe { std::slice::from_raw_parts(s.as_ptr().cast::<f64>(), n) };
    out.clear();
    let all = (1u64 << n) - 1; // n <= CAP < 64
    // Bit i of `enter`: vertex i inside, vertex i - 1 outside; of `leave`: i inside, i + 1 outside.
    let inside = !outside & all;
    let enter = inside & (((outside << 1) | (outside >> (n - 1))) & all);
    let leave = inside & (((outside >> 1) | (outside << (n - 1))) & all);
    if enter == 0 {
        return true; // every vertex outside: nothing left
    }
    // (n < CAP - 1: room for the two crossings, which a convex clip always has.)
    // One run (one entering vertex; no `count_ones`: baseline x86-64 has no popcnt).
    if enter & (enter - 1) == 0 && n < CAP - 1 {
        let first = enter.trailing_zeros() as usize;
        let last = leave.trailing_zeros() as usize;
        let kept = if last >= first { last - first + 1 } else { last + n - first + 1 };
        let mut labels = 0u64;
        let mut i = first;
        for m in 0..kept {
            out.p.buf[m].write(pts[i]);
            labels |= ((cur.on_b >> i) & 1) << m;
            i = if i + 1 == n { 0 } else { i + 1 };
        }
        let mut m = kept;
        // Leaving edge last -> last + 1: strictly inside, the crossing (then along the line);
        // exactly on the line, `last` is the exit point itself.
        let next = if last + 1 == n { 0 } else { last + 1 };
        if s[last] > 0.0 {
            out.p.buf[m].write(crossing(pts[last], pts[next], s[last], s[next]));
            labels |= 1u64 << m;
            m += 1;
        } else {
            labels |= 1u64 << (kept - 1);
        }
        // Entering edge first - 1 -> first: strictly inside, its crossing (on a's or b's side).
        let prev = if first == 0 { n - 1 } else { first - 1 };
        if s[first] > 0.0 {
            out.p.buf[m].write(crossing(pts[prev], pts[first], s[prev], s[first]));
            labels |= ((cur.on_b >> prev) & 1) << m;
            m += 1;
        }
        out.p.n = m;
        out.on_b = labels;
        return true;
    }
    for i in 0..n {
        let j = if i + 1 == n { 0 } else { i + 1 };
        let (sp, sq) = (s[i], s[j]);
        let (p, q) = (pts[i], pts[j]);
        let lab = cur.label(i);
        if sp >= 0.0 {
            if sq >= 0.0 {
                out.push(p, lab);
            } else if sp > 0.0 {
                // Leaving: keep p, then the crossing, after which we run along the clip line.
                out.push(p, lab);
                out.push(crossing(p, q, sp, sq), true);
            } else {
                // p exactly on the line and q outside: p is the exit point itself.
                out.push(p, true);
            }
        } else if sq > 0.0 {
            // Entering strictly; when q is exactly on the line it is emitted as a start vertex.
            out.push(crossing(p, q, sp, sq), lab);
        }
    }
    true
}

/// Relative margin of the exact pass skip: far above the rounding the clip can accumulate.
const SEPARATION_MARGIN: f64 = 1e-12;

/// The side of `b` (local, closed: `lb[nb] = lb[0]`) that faces the point `c` (a's centroid,
/// local): the one whose line has `c` farthest outside, in units of `|e|_1` (a division per side,
/// no branch; the first of equals).
///
/// On x86-64 two sides per SSE2 instruction (one `divpd` for both), then the argmin over the
/// pair in side order: the same IEEE operations as `e.cross(c - p0) / (|e.x| + |e.y|)`.
#[inline]
fn facing_side(lb: &[Vec2], c: Vec2) -> usize {
    let nb = lb.len() - 1;
    let (mut best, mut best_d) = (0usize, f64::INFINITY);
    let mut take = |k: usize, d: f64| {
        let better = d < best_d;
        best = if better { k } else { best };
        best_d = if better { d } else { best_d };
    };
    let distance = |k: usize| {
        let p0 = lb[k];
        let e = lb[k + 1] - p0;
        e.cross(c - p0) / (e.x.abs() + e.y.abs())
    };
    #[cfg(not(target_arch = "x86_64"))]
    for k in 0..nb {
        take(k, distance(k));
    }
    #[cfg(target_arch = "x86_64")]
    {
        use std::arch::x86_64::{
            _mm_add_pd, _mm_andnot_pd, _mm_cvtsd_f64, _mm_div_pd, _mm_mul_pd, _mm_set1_pd, _mm_set_pd, _mm_sub_pd,
            _mm_unpackhi_pd,
        };
        let mut k = 0;
        while k + 2 <= nb {
            let (p, q, r) = (lb[k], lb[k + 1], lb[k + 2]);
            // SAFETY: SSE2 is part of the x86-64 baseline (always available); no memory access.
            let d = unsafe {
                let (x0, y0) = (_mm_set_pd(q.x, p.x), _mm_set_pd(q.y, p.y));
                let (ex, ey) = (_mm_sub_pd(_mm_set_pd(r.x, q.x), x0), _mm_sub_pd(_mm_set_pd(r.y, q.y), y0));
                let cross = _mm_sub_pd(
                    _mm_mul_pd(ex, _mm_sub_pd(_mm_set1_pd(c.y), y0)),
                    _mm_mul_pd(ey, _mm_sub_pd(_mm_set1_pd(c.x), x0)),
                );
                // |x| clears the sign bit, as f64::abs.
                let sign = _mm_set1_pd(-0.0);
                _mm_div_pd(cross, _mm_add_pd(_mm_andnot_pd(sign, ex), _mm_andnot_pd(sign, ey)))
            };
            // SAFETY: as above.
            let (d0, d1) = unsafe { (_mm_cvtsd_f64(d), _mm_cvtsd_f64(_mm_unpackhi_pd(d, d))) };
            take(k, d0);
            take(k + 1, d1);
            k += 2;
        }
        if k < nb {
            take(k, distance(k));
        }
    }
    best
}

/// Centre and half sizes of the bounding box of `p`.
#[inline]
fn bounding_box(p: &[Vec2]) -> (Vec2, f64, f64) {
    let (lo, hi) = bbox(p);
    ((lo + hi) * 0.5, 0.5 * (hi.x - lo.x), 0.5 * (hi.y - lo.y))
}

/// Intersection of two convex counter-clockwise polygons with centroids `centroid_a`,
/// `centroid_b`; `None` when they do not overlap (area exactly zero).
///
/// Polygons with fewer than 3 or more than [`MAX_VERTICES`] vertices give `None`.
/// With more than two crossings the chord is the farthest pair ([`overlap_with`] chooses).
#[inline]
pub fn overlap(a: &[Vec2], centroid_a: Vec2, b: &[Vec2], centroid_b: Vec2) -> Option<Overlap> {
    overlap_with(a, centroid_a, b, centroid_b, ChordRule::FarthestPair)
}

/// [`overlap`] with the chord taken by `rule` when the boundaries cross more than twice.
///
/// On an x86-64 CPU with AVX2, BMI and FMA (x86-64-v3, detected once at run time) the same code
/// runs compiled for those instruction sets: VEX encodings, `tzcnt`, blends for the selects. The
/// IEEE operations are the same (Rust never fuses a multiply and an add into an FMA by itself),
/// so every result bit is the same on every CPU (test `v3_build_changes_no_bit`); docs/PERFORMANCE.md.
#[inline]
pub fn overlap_with(a: &[Vec2], centroid_a: Vec2, b: &[Vec2], centroid_b: Vec2, rule: ChordRule) -> Option<Overlap> {
    #[cfg(target_arch = "x86_64")]
    if v3::available() {
        // SAFETY: the CPU has every feature `overlap_v3` is compiled for (checked just above).
        return unsafe { v3::overlap_v3(a, centroid_a, b, centroid_b, rule) };
    }
    overlap_baseline(a, centroid_a, b, centroid_b, rule)
}

/// The clip compiled for baseline x86-64 (SSE2) or the target's default.
#[inline(never)]
fn overlap_baseline(a: &[Vec2], centroid_a: Vec2, b: &[Vec2], centroid_b: Vec2, rule: ChordRule) -> Option<Overlap> {
    clip_overlap(a, centroid_a, b, centroid_b, rule, true)
}

/// The clip compiled for x86-64-v3 (the same source, inlined into a function with those
/// target features).
#[cfg(target_arch = "x86_64")]
mod v3 {
    use super::{clip_overlap, ChordRule, Overlap, Vec2};
    use std::sync::atomic::{AtomicU8, Ordering};

    /// 0: not yet detected, 1: no, 2: yes.
    static DETECTED: AtomicU8 = AtomicU8::new(0);

    /// Whether the CPU has every feature [`overlap_v3`] is compiled for.
    pub(super) fn cpu_supports() -> bool {
        is_x86_feature_detected!("avx2")
            && is_x86_feature_detected!("fma")
            && is_x86_feature_detected!("bmi1")
            && is_x86_feature_detected!("bmi2")
            && is_x86_feature_detected!("lzcnt")
            && is_x86_feature_detected!("popcnt")
    }

    /// Whether this run uses the x86-64-v3 build: the CPU supports it and `HYDROFRAC_NO_V3` is
    /// unset (detected on the first call, then one load).
    #[inline(always)]
    pub(super) fn available() -> bool {
        match DETECTED.load(Ordering::Relaxed) {
            0 => {
                let yes = std::env::var_os("HYDROFRAC_NO_V3").is_none() && cpu_supports();
                DETECTED.store(if yes { 2 } else { 1 }, Ordering::Relaxed);
                yes
            }
            state => state == 2,
        }
    }

    /// # Safety
    /// The CPU must support AVX2, FMA, BMI1, BMI2, LZCNT and POPCNT ([`cpu_supports`]).
    #[target_feature(enable = "avx2,fma,bmi1,bmi2,lzcnt,popcnt")]
    pub(super) unsafe fn overlap_v3(
        a: &[Vec2],
        centroid_a: Vec2,
        b: &[Vec2],
        centroid_b: Vec2,
        rule: ChordRule,
    ) -> Option<Overlap> {
        clip_overlap(a, centroid_a, b, centroid_b, rule, true)
    }
}

/// [`overlap`], with or without the sliver shortcut (the tests check that it changes no bit).
#[inline(always)]
fn clip_overlap(
    a: &[Vec2],
    centroid_a: Vec2,
    b: &[Vec2],
    centroid_b: Vec2,
    rule: ChordRule,
    sliver_shortcut: bool,
) -> Option<Overlap> {
    let (na, nb) = (a.len(), b.len());
    if !(3..=MAX_VERTICES).contains(&na) || !(3..=MAX_VERTICES).contains(&nb) {
        return None;
    }
    // World boxes and local copies in one sweep per polygon (both fit: na, nb <= MAX_VERTICES
    // <= CAP, checked above; the copies are wasted on a pair the boxes reject).
    let o = a[0];
    let mut clip = Clipper { bufs: [Buf::new(), Buf::new()], cur: 0, s: [const { MaybeUninit::uninit() }; CAP] };
    let (alo, ahi) = bbox_and_local(a, o, &mut clip.bufs[0].p.buf);
    clip.bufs[0].p.n = na;
    // b's local copy is closed by a second copy of its first vertex: side k runs from lb[k] to
    // lb[k + 1], with no wrap-around to compute.
    let mut lb_buf: Stack<Vec2, { MAX_VERTICES + 1 }> = Stack::new();
    let (blo, bhi) = bbox_and_local(b, o, &mut lb_buf.buf);
    lb_buf.buf[nb] = lb_buf.buf[0];
    lb_buf.n = nb + 1;
    if ahi.x <= blo.x || bhi.x <= alo.x || ahi.y <= blo.y || bhi.y <= alo.y {
        return None;
    }
    let lb = lb_buf.as_slice();
    let extent = (ahi.x.max(bhi.x) - alo.x.min(blo.x)) + (ahi.y.max(bhi.y) - alo.y.min(blo.y));
    let first = facing_side(lb, centroid_a - o);
    // A pass whose line has the current polygon's whole bounding box inside by more than the
    // margin finds every vertex inside (the rounding of the box test and of the pass's own
    // evaluation are far below it), so it is skipped unevaluated; the box is refreshed after
    // every cut. a's local box is its world box minus o, exactly: rounding is monotone, so min
    // and max commute with subtracting o.
    let (llo, lhi) = (alo - o, ahi - o);
    let (mut centre, mut hx, mut hy) = ((llo + lhi) * 0.5, 0.5 * (lhi.x - llo.x), 0.5 * (lhi.y - llo.y));
    let line = |side: usize| {
        let p0 = lb[side];
        (p0, lb[side + 1] - p0)
    };
    let margin = SEPARATION_MARGIN * extent;
    let step = |k: usize| if k + 1 == nb { 0 } else { k + 1 };
    let box_inside = |(p0, e): (Vec2, Vec2), centre: Vec2, hx: f64, hy: f64| {
        let (ex, ey) = (e.x.abs(), e.y.abs());
        e.cross(centre - p0) - (ex * hy + ey * hx) > margin * (ex + ey)
    };
    let mut k = first;
    for pass_no in 0..nb {
        let side = k;
        k = step(k);
        let l = line(side);
        if box_inside(l, centre, hx, hy) {
            continue;
        }
        if clip.pass(l) {
            if clip.polygon().len() < 3 {
                return None;
            }
            (centre, hx, hy) = bounding_box(clip.polygon().p.as_slice());
            if sliver_shortcut && pass_no == 0 {
                // Sliver shortcut: when the box of what the first pass left is inside every
                // side of b but the two next to `first`, only those two can cut, in the loop's
                // order (first + 1, then first - 1): they are taken without box tests or box
                // refreshes. Exact: later cuts only shrink the polygon (to rounding, far below
                // the margin), so the far sides skip as they would after a refresh. One
                // well-predicted branch replaces a chain of box tests and refreshes.
                let prev = if first == 0 { nb - 1 } else { first - 1 };
                let mut far_clear = true;
                let mut m = step(k);
                while m != prev {
                    far_clear &= box_inside(line(m), centre, hx, hy);
                    m = step(m);
                }
                if far_clear {
                    let mut cuts = 0; // for the tests: which cases the shortcut met
                    for side in [k, prev] {
                        if clip.pass(line(side)) {
                            if clip.polygon().len() < 3 {
                                return None;
                            }
                            cuts += 1;
                        }
                    }
                    #[cfg(test)]
                    tests::note_sliver_shortcut(cuts);
                    let _ = cuts;
                    break;
                }
            }
        }
    }
    let poly = clip.polygon();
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
    let centroid = o + q0 + Vec2::new(cx * inv_3a2, cy * inv_3a2);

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
    let b_edges = || BoundaryOnB::of(pts, |i| labels >> i & 1 == 1);
    finish_overlap(o, area, centroid, cross_buf.as_slice(), centroid_b - centroid_a, rule, b_edges)
}

/// What the part of the overlap's boundary that lies on `b` says about the area's gradient
/// (local coordinates, the clipped polygon counter-clockwise): translating `b` by `d` changes
/// the area by `perp(sum) . d` to first order (`-L n . d` of the chord), and turning it changes
/// the area as a force along `perp(sum)` acting on the line `p . sum = moment` does
/// (docs/MODEL.md §4).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub(super) struct BoundaryOnB {
    /// Sum of the `b`-edges (each `q - p`): with one run from crossing c0 to c1, `c1 - c0`.
    sum: Vec2,
    /// Sum over the `b`-edges of `(q - p) . (p + q) / 2`.
    moment: f64,
    /// Sum over the runs of `b`-edges (crossing to crossing) of their chord lengths, and of
    /// their chords' midpoints weighted by length: a run born at a grazing corner weighs zero.
    run_length: f64,
    weighted_midpoints: Vec2,
}

impl BoundaryOnB {
    /// From the clipped polygon `pts` and whether edge `i -> i + 1` lies on `b`.
    pub(super) fn of(pts: &[Vec2], on_b: impl Fn(usize) -> bool) -> Self {
        let n = pts.len();
        let mut out = BoundaryOnB::default();
        // The run through edge 0 may continue from edge n - 1: it is closed last.
        let (mut open, mut wrapping): (Option<(Vec2, Vec2)>, Option<(Vec2, Vec2)>) = (None, None);
        for i in 0..n {
            if !on_b(i) {
                match open.take() {
                    Some(run) if on_b(0) && wrapping.is_none() && run.0 == pts[0] => wrapping = Some(run),
                    Some(run) => out.add_run(run),
                    None => {}
                }
                continue;
            }
            let (p, q) = (pts[i], pts[if i + 1 == n { 0 } else { i + 1 }]);
            out.sum += q - p;
            out.moment += (q - p).dot((p + q) * 0.5);
            open = Some(open.map_or((p, q), |(start, _)| (start, q)));
        }
        match (open, wrapping) {
            (Some((start, _)), Some((_, end))) => out.add_run((start, end)),
            (open, wrapping) => {
                open.into_iter().chain(wrapping).for_each(|run| out.add_run(run));
            }
        }
        out
    }

    fn add_run(&mut self, (start, end): (Vec2, Vec2)) {
        let length = (end - start).norm();
        self.run_length += length;
        self.weighted_midpoints += (start + end) * (0.5 * length);
    }
}

/// The overlap from its area, centroid and boundary crossing points (relative to `o`; `dc` is
/// the line of centroids a -> b): the chord between the two crossings farthest apart, its normal
/// towards b and its midpoint; with fewer than two crossings (containment, identical polygons)
/// the normal along the line of centroids at the overlap's centroid. Shared with the
/// reference clip so that both decide the chord the same way.
#[inline(always)]
pub(super) fn finish_overlap(
    o: Vec2,
    area: f64,
    centroid: Vec2,
    cross: &[Vec2],
    dc: Vec2,
    rule: ChordRule,
    on_b: impl FnOnce() -> BoundaryOnB,
) -> Option<Overlap> {
    let nc = cross.len();
    if nc > 2 && rule == ChordRule::AreaGradient {
        // The exact generalisation of the chord (docs/MODEL.md §4): continuous where a vertex
        // grazes a side and two crossings are born at one point, where the farthest pair jumps.
        let boundary = on_b();
        let g = boundary.sum;
        let normal = unit(g.perp());
        if normal != Vec2::ZERO && normal.is_finite() && boundary.run_length > 0.0 {
            // On the line of action, nearest the runs' chords' weighted midpoint: with one run
            // of positive length (the others born at a point), the chord's midpoint.
            let mean = boundary.weighted_midpoints * (1.0 / boundary.run_length);
            let point = mean + g * ((boundary.moment - mean.dot(g)) / g.norm2());
            let (c0, c1) = (o + point - g * 0.5, o + point + g * 0.5);
            return Some(Overlap { area, centroid, contact_point: o + point, normal, chord: Some((c0, c1)) });
        }
    }
    if nc >= 2 {
        // Exactly two: the chord. More (the ends of a thin sliver often cross three times, or
        // deep overlaps of rotated polygons): the farthest-apart pair spans the overlap.
        let (mut i0, mut i1, mut best) = (0usize, 1usize, (cross[1] - cross[0]).norm2());
        for i in 0..nc {
            for j in i + 1..nc {
                let d2 = (cross[j] - cross[i]).norm2();
                if d2 > best {
                    (i0, i1, best) = (i, j, d2);
                }
            }
        }
        let normal = unit((cross[i1] - cross[i0]).perp());
        if normal != Vec2::ZERO && normal.is_finite() {
            // The orientation of the chord is as random as where the clipped polygon starts:
            // flip by a select (an exact negation), not a branch.
            let flip = normal.dot(dc) < 0.0;
            let normal = Vec2::new(if flip { -normal.x } else { normal.x }, if flip { -normal.y } else { normal.y });
            let c0 = o + cross[i0];
            let c1 = o + cross[i1];
            let mid = o + 0.5 * (cross[i0] + cross[i1]);
            return Some(Overlap { area, centroid, contact_point: mid, normal, chord: Some((c0, c1)) });
        }
    }
    let mut normal = unit(dc);
    if normal == Vec2::ZERO || !normal.is_finite() {
        normal = Vec2::new(1.0, 0.0);
    }
    Some(Overlap { area, centroid, contact_point: centroid, normal, chord: None })
}

#[cfg(test)]
pub(crate) mod reference;
#[cfg(test)]
mod tests;
