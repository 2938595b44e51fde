//! Darcy leak-off, Eqs. (10)-(13): steady Laplace for the pore pressure on a finite-difference
//! grid, `p = p(t)` on nodes inside the fluid region, `p_res` on the outer boundary.
//!
//! CONTRACT (filled in by the leak-off work):
//! - grid nodes at `x0 + i*spacing`, `y0 + j*spacing`, i in 0..nx, j in 0..ny, covering the domain
//!   (nx = round((x1-x0)/spacing) + 1); node index = j*nx + i (row-major, (ny, nx) in numpy);
//! - fluid nodes: inside any loop (even-odd) or whose dual cell (the square of side `spacing`
//!   centred on the node) is crossed by a loop segment — so thin cracks are felt;
//! - the problem is linear in `p - p_res`, so only the unit problem (u = 1 on fluid nodes, 0 on the
//!   outer boundary) is solved; it is re-factorized only when the set of fluid nodes changes;
//! - 5-point Laplacian, sparse Cholesky from faer (simplicial), residual checked after each solve;
//! - conductance G = sum over grid links fluid->free of (1 - u_free); dV_lost/dt = h (k/mu) (p - p_res) G.
//!
//! Details settled here:
//! - outer-boundary nodes take precedence over fluid nodes: a rasterized fluid node that lies on
//!   the outer boundary is held at u = 0 and is not reported in [`LeakoffSolver::fluid_mask`]
//!   (breakthrough); a direct link fluid -> outer then counts 1 in both G and the outer flux, so
//!   G sums `1 - u` over every link from a fluid node to a non-fluid node;
//! - with [`OuterBoundary::Circle`] the domain edge nodes are outer nodes too (u = 0), so that
//!   every free node has its four neighbours (relevant only when the circle leaves the domain);
//! - the matrix is the negative 5-point Laplacian on the free nodes (4 on the diagonal, -1 per
//!   free neighbour), right-hand side = number of fluid neighbours; ordering AMD, factorization
//!   forced simplicial (`SupernodalThreshold::FORCE_SIMPLICIAL`), `Par::Seq`;
//! - the relative residual `||A x - b||_inf / ||b||_inf` is computed from the stencil (not from
//!   faer's matrix) after each solve and must be <= [`RESIDUAL_TOL`], else `DemError::Solver`;
//!   on any error the previous solution is kept unchanged.

use crate::error::{DemError, Result};
use crate::geometry::Vec2;

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, SymbolicCholeskyRaw, SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, MatMut, Par, Side};

/// Largest accepted relative residual `||A x - b||_inf / ||b||_inf` of the unit solve.
pub const RESIDUAL_TOL: f64 = 1e-9;
/// Largest grid (nodes) accepted; 1001 x 1001 (spacing 0.12 m on 120 m).
pub const MAX_NODES: usize = 1_002_001;

/// Where the outer boundary condition `u = 0` is held.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum OuterBoundary {
    /// The nodes on the edge of the domain rectangle.
    Rectangle,
    /// Every node at or beyond `radius` from `center` (for the annulus check).
    Circle { center: Vec2, radius: f64 },
}

/// The regular grid of the pore-pressure problem.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid {
    pub x0: f64,
    pub y0: f64,
    pub spacing: f64,
    pub nx: usize,
    pub ny: usize,
}

impl Grid {
    /// Position of node (i, j).
    #[inline]
    pub fn node(&self, i: usize, j: usize) -> Vec2 {
        Vec2::new(self.x0 + i as f64 * self.spacing, self.y0 + j as f64 * self.spacing)
    }
    /// Number of nodes, nx * ny.
    #[inline]
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }
    #[inline]
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// The result of one unit solve (for `hf.leakoff.conductance` and inspection).
#[derive(Clone, Debug)]
pub struct UnitSolution {
    /// G: flux out of the fluid region of the unit problem (dimensionless).
    pub conductance: f64,
    /// The same flux counted where it enters the outer boundary.
    pub outer_flux: f64,
    /// Relative residual of the linear solve (0 when nothing had to be solved).
    pub residual: f64,
    /// u at every node, row-major (j*nx + i).
    pub field: Vec<f64>,
    /// Fluid mask per node, row-major.
    pub fluid: Vec<bool>,
    pub grid: Grid,
}

/// The unit leak-off problem with its cached factorization.
pub struct LeakoffSolver {
    grid: Grid,
    /// Outer-boundary nodes (u = 0), fixed at construction.
    outer: Vec<bool>,
    /// Current fluid nodes (never an outer node).
    fluid: Vec<bool>,
    field: Vec<f64>,
    conductance: f64,
    outer_flux: f64,
    residual: f64,
    factorizations: usize,
}

impl LeakoffSolver {
    /// A solver over `domain = [x0, y0, x1, y1]` with node `spacing`.
    pub fn new(domain: [f64; 4], spacing: f64, outer: OuterBoundary) -> Result<Self> {
        let grid = make_grid(domain, spacing)?;
        let outer = outer_mask(&grid, outer)?;
        let n = grid.len();
        Ok(LeakoffSolver {
            grid,
            outer,
            fluid: vec![false; n],
            field: vec![0.0; n],
            conductance: 0.0,
            outer_flux: 0.0,
            residual: 0.0,
            factorizations: 0,
        })
    }
    /// Marks fluid nodes from the closed loops of the fluid boundary; when the set changed,
    /// re-factorizes and re-solves. Returns whether it changed.
    pub fn update(&mut self, loops: &[Vec<Vec2>]) -> Result<bool> {
        let mut mask = rasterize_fluid(&self.grid, loops)?;
        for (m, &o) in mask.iter_mut().zip(&self.outer) {
            *m &= !o;
        }
        if mask == self.fluid {
            return Ok(false);
        }
        let sol = solve_unit(
            &self.grid,
            &self.outer,
            &mask,
            SupernodalThreshold::FORCE_SIMPLICIAL,
        )?;
        if sol.factorized {
            self.factorizations += 1;
        }
        self.fluid = mask;
        self.field = sol.field;
        self.residual = sol.residual;
        let (g, q) = fluxes(&self.grid, &self.outer, &self.fluid, &self.field);
        self.conductance = g;
        self.outer_flux = q;
        Ok(true)
    }
    /// Geometric conductance G of the unit problem (flux out of the fluid region).
    pub fn conductance(&self) -> f64 {
        self.conductance
    }
    /// The same flux, counted where it enters the outer boundary.
    pub fn outer_flux(&self) -> f64 {
        self.outer_flux
    }
    /// The unit solution u at every node, row-major (index j*nx + i).
    pub fn unit_field(&self) -> &[f64] {
        &self.field
    }
    /// Fluid mask per node, row-major.
    pub fn fluid_mask(&self) -> &[bool] {
        &self.fluid
    }
    pub fn grid(&self) -> Grid {
        self.grid
    }
    /// Outer-boundary mask per node (u = 0), row-major.
    pub fn outer_mask(&self) -> &[bool] {
        &self.outer
    }
    /// Relative residual `||A x - b||_inf / ||b||_inf` of the last solve (0 before any solve).
    pub fn residual(&self) -> f64 {
        self.residual
    }
    /// How many numeric Cholesky factorizations were done so far.
    pub fn factorizations(&self) -> usize {
        self.factorizations
    }
    /// Number of fluid nodes.
    pub fn fluid_count(&self) -> usize {
        self.fluid.iter().filter(|&&f| f).count()
    }
}

/// The unit problem for one closed fluid polygon `fracture` (closed implicitly) in `domain`.
pub fn unit_conductance(
    fracture: &[Vec2],
    domain: [f64; 4],
    spacing: f64,
    outer: OuterBoundary,
) -> Result<UnitSolution> {
    let mut s = LeakoffSolver::new(domain, spacing, outer)?;
    s.update(&[fracture.to_vec()])?;
    Ok(UnitSolution {
        conductance: s.conductance,
        outer_flux: s.outer_flux,
        residual: s.residual,
        field: s.field,
        fluid: s.fluid,
        grid: s.grid,
    })
}

fn make_grid(domain: [f64; 4], spacing: f64) -> Result<Grid> {
    let [x0, y0, x1, y1] = domain;
    if !domain.iter().all(|v| v.is_finite()) || x1 <= x0 || y1 <= y0 {
        return Err(DemError::param(
            "leakoff_domain",
            format!("must be finite [x0, y0, x1, y1] with x1 > x0 and y1 > y0, got {domain:?}"),
        ));
    }
    let (w, h) = (x1 - x0, y1 - y0);
    let max_spacing = 0.5 * w.min(h);
    // smallest spacing giving at most MAX_NODES nodes (approximately)
    let min_spacing = (w * h / MAX_NODES as f64).sqrt();
    let bad = |why: &str| {
        DemError::param(
            "leakoff_spacing",
            format!(
                "must be > 0 and at most {max_spacing} (half the smaller domain side){why}, got {spacing}"
            ),
        )
    };
    if !spacing.is_finite() || spacing <= 0.0 || spacing > max_spacing {
        return Err(bad(""));
    }
    let nxf = (w / spacing).round() + 1.0;
    let nyf = (h / spacing).round() + 1.0;
    if nxf * nyf > MAX_NODES as f64 {
        return Err(bad(&format!(
            " and at least about {min_spacing:.4} (grid of at most {MAX_NODES} nodes)"
        )));
    }
    Ok(Grid { x0, y0, spacing, nx: nxf as usize, ny: nyf as usize })
}

fn outer_mask(grid: &Grid, outer: OuterBoundary) -> Result<Vec<bool>> {
    let (nx, ny) = (grid.nx, grid.ny);
    let mut m = vec![false; nx * ny];
    for j in 0..ny {
        for i in 0..nx {
            m[j * nx + i] = i == 0 || j == 0 || i == nx - 1 || j == ny - 1;
        }
    }
    if let OuterBoundary::Circle { center, radius } = outer {
        if !center.is_finite() || !radius.is_finite() || radius <= 0.0 {
            return Err(DemError::param(
                "leakoff_outer",
                format!("circle needs a finite center and a finite radius > 0, got {center:?}, {radius}"),
            ));
        }
        let r2 = radius * radius;
        for j in 0..ny {
            for i in 0..nx {
                if (grid.node(i, j) - center).norm2() >= r2 {
                    m[j * nx + i] = true;
                }
            }
        }
    }
    Ok(m)
}

/// Fluid nodes of `loops` on `grid` (before removing outer nodes): inside by the even-odd rule
/// over all loops (the crossing rule of `polygon::contains_point`), or dual cell touched by a
/// loop segment (closed square, exact separating-axis test). Non-finite vertices are an error.
pub fn rasterize_fluid(grid: &Grid, loops: &[Vec<Vec2>]) -> Result<Vec<bool>> {
    for (l, lp) in loops.iter().enumerate() {
        if let Some(k) = lp.iter().position(|v| !v.is_finite()) {
            return Err(DemError::param(
                "fracture",
                format!("vertex {k} of loop {l} is not finite: {:?}", lp[k]),
            ));
        }
    }
    let (nx, ny, hs) = (grid.nx, grid.ny, grid.spacing);
    let half = 0.5 * hs;
    let mut mask = vec![false; nx * ny];

    // 1. inside, even-odd over all loops: scanline per node row, same crossing rule as
    //    contains_point (edge (a, b) = (v[i], v[i-1]) crosses when (a.y > y) != (b.y > y), the
    //    node is left of the crossing when x < x_cross).
    let mut edges: Vec<(Vec2, Vec2)> = Vec::new();
    for lp in loops {
        let n = lp.len();
        if n < 3 {
            continue;
        }
        let mut j = n - 1;
        for i in 0..n {
            edges.push((lp[i], lp[j]));
            j = i;
        }
    }
    let mut xs: Vec<f64> = Vec::new();
    for row in 0..ny {
        let y = grid.y0 + row as f64 * hs;
        xs.clear();
        for &(a, b) in &edges {
            if (a.y > y) != (b.y > y) {
                xs.push(a.x + (y - a.y) * (b.x - a.x) / (b.y - a.y));
            }
        }
        if xs.is_empty() {
            continue;
        }
        xs.sort_by(f64::total_cmp);
        let mut k = 0; // crossings with x_cross <= x (not strictly right of the node)
        for i in 0..nx {
            let x = grid.x0 + i as f64 * hs;
            while k < xs.len() && x.partial_cmp(&xs[k]) != Some(std::cmp::Ordering::Less) {
                k += 1;
            }
            if (xs.len() - k) % 2 == 1 {
                mask[row * nx + i] = true;
            }
        }
    }

    // 2. dual cells touched by a segment (also for open / degenerate loops of 1-2 vertices).
    for lp in loops {
        let n = lp.len();
        if n == 0 {
            continue;
        }
        for s in 0..n {
            let a = lp[s];
            let b = lp[(s + 1) % n];
            mark_segment(grid, half, a, b, &mut mask);
        }
    }
    Ok(mask)
}

/// Index range of nodes whose cell [c - half, c + half] can meet [lo, hi] along one axis.
fn index_range(lo: f64, hi: f64, origin: f64, spacing: f64, half: f64, n: usize) -> Option<(usize, usize)> {
    let a = ((lo - half - origin) / spacing).floor() - 1.0;
    let b = ((hi + half - origin) / spacing).ceil() + 1.0;
    let nmax = (n - 1) as f64;
    if a.is_nan() || b.is_nan() || a > nmax || b < 0.0 {
        return None;
    }
    Some((a.max(0.0) as usize, b.min(nmax) as usize))
}

fn mark_segment(grid: &Grid, half: f64, a: Vec2, b: Vec2, mask: &mut [bool]) {
    let (minx, maxx) = (a.x.min(b.x), a.x.max(b.x));
    let (miny, maxy) = (a.y.min(b.y), a.y.max(b.y));
    let Some((i0, i1)) = index_range(minx, maxx, grid.x0, grid.spacing, half, grid.nx) else {
        return;
    };
    let Some((j0, j1)) = index_range(miny, maxy, grid.y0, grid.spacing, half, grid.ny) else {
        return;
    };
    let d = b - a;
    for j in j0..=j1 {
        let yc = grid.y0 + j as f64 * grid.spacing;
        let (ylo, yhi) = (yc - half, yc + half);
        if maxy < ylo || miny > yhi {
            continue;
        }
        for i in i0..=i1 {
            let xc = grid.x0 + i as f64 * grid.spacing;
            let (xlo, xhi) = (xc - half, xc + half);
            if maxx < xlo || minx > xhi {
                continue;
            }
            // separating axis: the segment's normal. The closed square misses the segment's line
            // when all four corners lie strictly on one side.
            let s1 = d.cross(Vec2::new(xlo, ylo) - a);
            let s2 = d.cross(Vec2::new(xhi, ylo) - a);
            let s3 = d.cross(Vec2::new(xhi, yhi) - a);
            let s4 = d.cross(Vec2::new(xlo, yhi) - a);
            let all_pos = s1 > 0.0 && s2 > 0.0 && s3 > 0.0 && s4 > 0.0;
            let all_neg = s1 < 0.0 && s2 < 0.0 && s3 < 0.0 && s4 < 0.0;
            if !all_pos && !all_neg {
                mask[j * grid.nx + i] = true;
            }
        }
    }
}

#[cfg_attr(not(test), allow(dead_code))]
struct Solved {
    field: Vec<f64>,
    residual: f64,
    factorized: bool,
    /// Whether faer used the simplicial factorization (for the notes).
    simplicial: bool,
    /// Stored entries of the factor L.
    l_nnz: usize,
    /// Seconds in symbolic (AMD + etree), numeric factorization, triangular solves.
    times: [f64; 3],
}

/// Solves the unit problem for a given fluid mask (fluid nodes are never outer nodes).
fn solve_unit(
    grid: &Grid,
    outer: &[bool],
    fluid: &[bool],
    threshold: SupernodalThreshold,
) -> Result<Solved> {
    let (nx, n) = (grid.nx, grid.len());
    let mut field = vec![0.0; n];
    for p in 0..n {
        if fluid[p] {
            field[p] = 1.0;
        }
    }
    // free nodes, numbered in node order
    const NONE: usize = usize::MAX;
    let mut idx = vec![NONE; n];
    let mut free: Vec<usize> = Vec::new();
    for p in 0..n {
        if !fluid[p] && !outer[p] {
            idx[p] = free.len();
            free.push(p);
        }
    }
    let m = free.len();
    let mut b: Vec<f64> = vec![0.0; m];
    let mut trips: Vec<Triplet<usize, usize, f64>> = Vec::with_capacity(3 * m);
    for (k, &p) in free.iter().enumerate() {
        // a free node is never on the domain edge (edge nodes are outer), so p +- 1, p +- nx exist
        let nbs = [p - 1, p + 1, p - nx, p + nx];
        let mut bk = 0.0;
        for &q in &nbs {
            if fluid[q] {
                bk += 1.0;
            }
        }
        b[k] = bk;
        trips.push(Triplet::new(k, k, 4.0));
        // lower triangle: neighbours with a smaller free index (left and below)
        for q in [p - 1, p - nx] {
            if idx[q] != NONE {
                trips.push(Triplet::new(k, idx[q], -1.0));
            }
        }
    }
    let bnorm = b.iter().fold(0.0_f64, |acc, v| acc.max(v.abs()));
    if m == 0 || bnorm == 0.0 {
        return Ok(Solved { field, residual: 0.0, factorized: false, simplicial: true, l_nnz: 0, times: [0.0; 3] });
    }
    let solver_err = |what: &str, e: &dyn std::fmt::Debug| DemError::Solver(format!("{what}: {e:?}"));
    let a = SparseColMat::<usize, f64>::try_new_from_triplets(m, m, &trips)
        .map_err(|e| solver_err("building the matrix", &e))?;
    let t0 = std::time::Instant::now();
    let symbolic = factorize_symbolic_cholesky(
        a.symbolic(),
        Side::Lower,
        SymmetricOrdering::Amd,
        CholeskySymbolicParams { supernodal_flop_ratio_threshold: threshold, ..Default::default() },
    )
    .map_err(|e| solver_err("symbolic Cholesky", &e))?;
    let t1 = std::time::Instant::now();
    let simplicial = matches!(symbolic.raw(), SymbolicCholeskyRaw::Simplicial(_));
    let mut l_values = vec![0.0_f64; symbolic.len_val()];
    let mut mem = MemBuffer::try_new(symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()))
        .map_err(|e| solver_err("workspace", &e))?;
    let llt = symbolic
        .factorize_numeric_llt(
            &mut l_values,
            a.as_ref(),
            Side::Lower,
            Default::default(),
            Par::Seq,
            MemStack::new(&mut mem),
            Default::default(),
        )
        .map_err(|e| solver_err("numeric Cholesky (matrix not SPD?)", &e))?;
    let t2 = std::time::Instant::now();
    let mut x = b.clone();
    let mut mem2 = MemBuffer::try_new(llt.solve_in_place_scratch::<f64>(1, Par::Seq))
        .map_err(|e| solver_err("workspace", &e))?;
    llt.solve_in_place_with_conj(
        Conj::No,
        MatMut::from_column_major_slice_mut(&mut x, m, 1),
        Par::Seq,
        MemStack::new(&mut mem2),
    );
    let t3 = std::time::Instant::now();
    let times = [(t1 - t0).as_secs_f64(), (t2 - t1).as_secs_f64(), (t3 - t2).as_secs_f64()];
    // residual from the stencil itself
    let mut rmax = 0.0_f64;
    for (k, &p) in free.iter().enumerate() {
        let mut ax = 4.0 * x[k];
        for q in [p - 1, p + 1, p - nx, p + nx] {
            if idx[q] != NONE {
                ax -= x[idx[q]];
            }
        }
        let r = (ax - b[k]).abs();
        // NaN-propagating max
        if r > rmax || r.is_nan() {
            rmax = r;
        }
    }
    let residual = rmax / bnorm;
    if residual.is_nan() || residual > RESIDUAL_TOL {
        return Err(DemError::Solver(format!(
            "relative residual {residual:e} of the unit solve ({m} unknowns) exceeds {RESIDUAL_TOL:e}"
        )));
    }
    for (k, &p) in free.iter().enumerate() {
        field[p] = x[k];
    }
    Ok(Solved { field, residual, factorized: true, simplicial, l_nnz: l_values.len(), times })
}

/// (G, outer flux): G = sum over links fluid -> non-fluid of (1 - u); outer flux = sum over
/// links non-outer -> outer of u. Fixed summation order (deterministic).
fn fluxes(grid: &Grid, outer: &[bool], fluid: &[bool], field: &[f64]) -> (f64, f64) {
    let (nx, ny) = (grid.nx, grid.ny);
    let mut g = 0.0;
    let mut q = 0.0;
    for j in 0..ny {
        for i in 0..nx {
            let p = j * nx + i;
            let mut nbs = [usize::MAX; 4];
            if i > 0 {
                nbs[0] = p - 1;
            }
            if i + 1 < nx {
                nbs[1] = p + 1;
            }
            if j > 0 {
                nbs[2] = p - nx;
            }
            if j + 1 < ny {
                nbs[3] = p + nx;
            }
            if fluid[p] {
                for &r in nbs.iter().filter(|&&r| r != usize::MAX) {
                    if !fluid[r] {
                        g += 1.0 - field[r];
                    }
                }
            } else if outer[p] {
                for &r in nbs.iter().filter(|&&r| r != usize::MAX) {
                    if !outer[r] {
                        q += field[r];
                    }
                }
            }
        }
    }
    (g, q)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::polygon::contains_point;
    use std::f64::consts::PI;

    const DOMAIN: [f64; 4] = [0.0, 0.0, 120.0, 120.0];
    const C: Vec2 = Vec2 { x: 60.0, y: 60.0 };

    fn ngon(center: Vec2, r: f64, n: usize) -> Vec<Vec2> {
        (0..n)
            .map(|k| {
                let t = 2.0 * PI * k as f64 / n as f64;
                center + Vec2::new(r * t.cos(), r * t.sin())
            })
            .collect()
    }

    /// A hole of radius `a` with a thin crack of length `len`, width `w` going out along +x.
    fn hole_with_crack(center: Vec2, a: f64, len: f64, w: f64, n: usize) -> Vec<Vec2> {
        let d = (0.5 * w / a).asin();
        let mut v: Vec<Vec2> = (0..=n)
            .map(|k| {
                let t = d + (2.0 * PI - 2.0 * d) * k as f64 / n as f64;
                center + Vec2::new(a * t.cos(), a * t.sin())
            })
            .collect();
        v.push(center + Vec2::new(a + len, -0.5 * w));
        v.push(center + Vec2::new(a + len, 0.5 * w));
        v
    }

    fn circle_outer(r: f64) -> OuterBoundary {
        OuterBoundary::Circle { center: C, radius: r }
    }

    fn annulus(spacing: f64) -> UnitSolution {
        unit_conductance(&ngon(C, 5.0, 256), DOMAIN, spacing, circle_outer(50.0)).unwrap()
    }

    #[test]
    fn leakoff_annulus_matches_exact_and_converges() {
        let exact = 2.0 * PI / (50.0_f64 / 5.0).ln();
        let mut errs = Vec::new();
        for &h in &[2.0, 1.0, 0.5] {
            let s = annulus(h);
            let err = (s.conductance - exact).abs() / exact;
            eprintln!("annulus h={h}: G={:.6} exact={exact:.6} err={:.4}% res={:.2e}", s.conductance, err * 100.0, s.residual);
            assert!(s.residual < 1e-12);
            errs.push(err);
            if h == 0.5 {
                assert!(err < 0.03, "G error {err} at h=0.5");
                // field vs ln(R/r)/ln(R/a) at sample nodes on the axes and a diagonal
                let g = s.grid;
                for &(di, dj) in &[(20i64, 0i64), (0, 40), (-60, 0), (0, -80), (40, 40), (-50, 30)] {
                    let i = (60.0 / h) as i64 + di;
                    let j = (60.0 / h) as i64 + dj;
                    let p = g.node(i as usize, j as usize);
                    let r = (p - C).norm();
                    let want = (50.0 / r).ln() / (50.0_f64 / 5.0).ln();
                    let got = s.field[j as usize * g.nx + i as usize];
                    eprintln!("  r={r:.2}: u={got:.5} exact={want:.5}");
                    assert!((got - want).abs() < 0.02, "u at r={r}: {got} vs {want}");
                }
            }
        }
        assert!(errs[2] < errs[0], "error must decrease under refinement: {errs:?}");
        assert!(errs[1] < errs[0], "{errs:?}");
    }

    fn check_conservation(s: &UnitSolution, what: &str) {
        let rel = (s.conductance - s.outer_flux).abs() / s.conductance;
        eprintln!("{what}: G={:.9} outer={:.9} rel={rel:.2e} res={:.2e}", s.conductance, s.outer_flux, s.residual);
        assert!(s.conductance > 0.0);
        assert!(rel < 1e-8, "{what}: G {} vs outer flux {}", s.conductance, s.outer_flux);
    }

    #[test]
    fn leakoff_conservation_rectangle_and_circle() {
        let round = ngon(C, 7.3, 64);
        let crack = hole_with_crack(Vec2::new(57.0, 61.0), 2.4, 25.0, 1e-3, 40);
        // an irregular zig-zag thin crack (zero area: out and back on itself)
        let zig = [Vec2::new(40.0, 50.0), Vec2::new(52.3, 57.1), Vec2::new(61.7, 52.2), Vec2::new(80.1, 71.9)];
        let mut zigzag: Vec<Vec2> = zig.to_vec();
        zigzag.extend(zig.iter().rev().skip(1).take(2).copied());
        for (name, outer) in [("rect", OuterBoundary::Rectangle), ("circle", circle_outer(55.0))] {
            for (fname, f) in [("round", &round), ("hole+crack", &crack), ("zigzag", &zigzag)] {
                for &h in &[1.0, 0.7] {
                    let s = unit_conductance(f, DOMAIN, h, outer).unwrap();
                    check_conservation(&s, &format!("{name}/{fname}/h={h}"));
                }
            }
        }
    }

    #[test]
    fn leakoff_refactorizes_only_on_mask_change() {
        let mut s = LeakoffSolver::new(DOMAIN, 1.0, OuterBoundary::Rectangle).unwrap();
        let lp = ngon(Vec2::new(60.2, 59.9), 6.0, 64);
        assert!(s.update(std::slice::from_ref(&lp)).unwrap());
        assert_eq!(s.factorizations(), 1);
        let g0 = s.conductance();
        assert!(!s.update(std::slice::from_ref(&lp)).unwrap());
        assert_eq!(s.factorizations(), 1);
        // move by much less than a spacing: find a shift that keeps the mask, check it is not refactorized
        let moved: Vec<Vec2> = lp.iter().map(|&v| v + Vec2::new(1e-4, -1e-4)).collect();
        let same = {
            let mut m = rasterize_fluid(&s.grid(), std::slice::from_ref(&moved)).unwrap();
            for (m, &o) in m.iter_mut().zip(s.outer_mask()) {
                *m &= !o;
            }
            m == s.fluid_mask()
        };
        assert!(same, "a 1e-4 m shift should keep the mask of this loop");
        assert!(!s.update(&[moved]).unwrap());
        assert_eq!(s.factorizations(), 1);
        assert_eq!(s.conductance(), g0);
        // grow it
        let grown = ngon(Vec2::new(60.2, 59.9), 9.0, 64);
        assert!(s.update(&[grown]).unwrap());
        assert_eq!(s.factorizations(), 2);
        assert!(s.conductance() > g0);
        // empty region: changed, nothing to factorize, G = 0
        assert!(s.update(&[]).unwrap());
        assert_eq!(s.conductance(), 0.0);
        assert_eq!(s.factorizations(), 2);
    }

    #[test]
    fn leakoff_thin_crack_is_felt() {
        let h = 1.0;
        // slit 20 m x 1e-3 m, between node rows (y = 60.3): no node inside, all by dual cells
        let y = 60.3;
        let slit = vec![
            Vec2::new(50.0, y - 5e-4),
            Vec2::new(70.0, y - 5e-4),
            Vec2::new(70.0, y + 5e-4),
            Vec2::new(50.0, y + 5e-4),
        ];
        let s = unit_conductance(&slit, DOMAIN, h, OuterBoundary::Rectangle).unwrap();
        let count = s.fluid.iter().filter(|&&f| f).count();
        eprintln!("slit: {count} fluid nodes, G={:.4}", s.conductance);
        assert_eq!(count, 21); // x = 50..=70 on row y = 60
        for i in 50..=70 {
            assert!(s.fluid[60 * s.grid.nx + i]);
        }
        // at h = 0.5 ~ 20/0.5 + 1 nodes
        let s2 = unit_conductance(&slit, DOMAIN, 0.5, OuterBoundary::Rectangle).unwrap();
        let c2 = s2.fluid.iter().filter(|&&f| f).count();
        assert_eq!(c2, 41);
        // zero-area out-and-back crack marks the same nodes
        let back = vec![Vec2::new(50.0, y), Vec2::new(70.0, y)];
        let s3 = unit_conductance(&back, DOMAIN, h, OuterBoundary::Rectangle).unwrap();
        assert_eq!(s3.fluid, s.fluid);
        // hole plus crack conducts more than the hole alone
        let hole = ngon(C, 3.0, 64);
        let hc = hole_with_crack(C, 3.0, 20.0, 1e-3, 64);
        let gh = unit_conductance(&hole, DOMAIN, h, OuterBoundary::Rectangle).unwrap();
        let ghc = unit_conductance(&hc, DOMAIN, h, OuterBoundary::Rectangle).unwrap();
        let nh = gh.fluid.iter().filter(|&&f| f).count();
        let nhc = ghc.fluid.iter().filter(|&&f| f).count();
        eprintln!("hole G={:.4} ({nh} nodes), hole+crack G={:.4} ({nhc} nodes)", gh.conductance, ghc.conductance);
        assert!(nhc >= nh + 18, "{nh} -> {nhc}");
        assert!(ghc.conductance > 1.2 * gh.conductance);
    }

    #[test]
    fn leakoff_bad_inputs() {
        let field_of = |e: DemError| match e {
            DemError::InvalidParameter { field, .. } => field,
            other => panic!("unexpected {other:?}"),
        };
        for sp in [0.0, -1.0, f64::NAN, f64::INFINITY, 61.0, 1e-4] {
            let e = LeakoffSolver::new(DOMAIN, sp, OuterBoundary::Rectangle).err().unwrap();
            assert_eq!(field_of(e.clone()), "leakoff_spacing", "{sp}");
            assert!(e.to_string().contains("leakoff_spacing"));
        }
        for d in [[0.0, 0.0, f64::NAN, 1.0], [0.0, 0.0, -1.0, 1.0], [0.0, 0.0, 1.0, f64::INFINITY]] {
            let e = LeakoffSolver::new(d, 0.1, OuterBoundary::Rectangle).err().unwrap();
            assert_eq!(field_of(e), "leakoff_domain");
        }
        for r in [0.0, f64::NAN, -3.0] {
            let e = LeakoffSolver::new(DOMAIN, 1.0, circle_outer(r)).err().unwrap();
            assert_eq!(field_of(e), "leakoff_outer");
        }
        let mut s = LeakoffSolver::new(DOMAIN, 1.0, OuterBoundary::Rectangle).unwrap();
        let mut lp = ngon(C, 4.0, 16);
        lp[3].x = f64::NAN;
        assert_eq!(field_of(s.update(&[lp]).err().unwrap()), "fracture");
        let e = unit_conductance(&[Vec2::new(f64::INFINITY, 1.0)], DOMAIN, 1.0, OuterBoundary::Rectangle).err().unwrap();
        assert_eq!(field_of(e), "fracture");
        // the failed update left the solver usable and unchanged
        assert_eq!(s.conductance(), 0.0);
        // degenerate but finite inputs do not panic
        assert!(s.update(&[vec![], vec![C], vec![C, C]]).unwrap());
        assert!(s.conductance() > 0.0);
        let far = vec![Vec2::new(1e300, -1e300), Vec2::new(-1e300, 1e300), Vec2::new(1e300, 1e300)];
        assert!(s.update(&[far]).is_ok());
        // a region covering the whole domain: everything fluid but the edge, G finite
        let all = vec![Vec2::new(-10.0, -10.0), Vec2::new(130.0, -10.0), Vec2::new(130.0, 130.0), Vec2::new(-10.0, 130.0)];
        let sa = unit_conductance(&all, DOMAIN, 1.0, OuterBoundary::Rectangle).unwrap();
        assert_eq!(sa.conductance, sa.outer_flux);
        assert_eq!(sa.conductance, 4.0 * 119.0);
    }

    #[test]
    fn leakoff_rectangle_symmetry() {
        let h = 1.0;
        let sq = vec![Vec2::new(55.25, 55.25), Vec2::new(64.75, 55.25), Vec2::new(64.75, 64.75), Vec2::new(55.25, 64.75)];
        let s = unit_conductance(&sq, DOMAIN, h, OuterBoundary::Rectangle).unwrap();
        let (nx, ny) = (s.grid.nx, s.grid.ny);
        assert_eq!((nx, ny), (121, 121));
        let mut dmax = 0.0_f64;
        for j in 0..ny {
            for i in 0..nx {
                let u = s.field[j * nx + i];
                dmax = dmax.max((u - s.field[j * nx + (nx - 1 - i)]).abs());
                dmax = dmax.max((u - s.field[(ny - 1 - j) * nx + i]).abs());
                dmax = dmax.max((u - s.field[i * nx + j]).abs()); // diagonal too
            }
        }
        eprintln!("symmetry: max deviation {dmax:e}, G={}", s.conductance);
        assert!(dmax < 1e-10);
        assert!(s.field.iter().all(|&u| (0.0..=1.0 + 1e-12).contains(&u)));
    }

    #[test]
    fn leakoff_inside_matches_contains_point() {
        let g = make_grid(DOMAIN, 1.0).unwrap();
        // an irregular non-convex loop plus an inner loop (hole, even-odd)
        let outer_loop: Vec<Vec2> = (0..37)
            .map(|k| {
                let t = 2.0 * PI * k as f64 / 37.0;
                let r = 20.0 + 7.0 * (3.0 * t).sin() + 3.0 * (7.0 * t).cos();
                C + Vec2::new(r * t.cos(), r * t.sin())
            })
            .collect();
        let inner = ngon(C + Vec2::new(1.3, -0.7), 6.1, 11);
        let loops = vec![outer_loop.clone(), inner.clone()];
        // inside part only: rasterize with the segment marking off, i.e. compare on nodes whose
        // cell no segment touches
        let mut seg = vec![false; g.len()];
        for lp in &loops {
            for s in 0..lp.len() {
                mark_segment(&g, 0.5, lp[s], lp[(s + 1) % lp.len()], &mut seg);
            }
        }
        let mask = rasterize_fluid(&g, &loops).unwrap();
        let mut n_inside = 0;
        for j in 0..g.ny {
            for i in 0..g.nx {
                let p = g.node(i, j);
                let want = contains_point(&outer_loop, p) != contains_point(&inner, p);
                let k = j * g.nx + i;
                if seg[k] {
                    assert!(mask[k]);
                } else {
                    assert_eq!(mask[k], want, "node {i},{j}");
                    n_inside += want as usize;
                }
            }
        }
        assert!(n_inside > 500);
    }

    /// Timings (release): `cargo test -p dem-core --release leakoff_timings -- --ignored --nocapture`
    #[test]
    #[ignore]
    fn leakoff_timings() {
        use std::time::Instant;
        let exact = 2.0 * PI / (50.0_f64 / 5.0).ln();
        for &h in &[2.0, 1.0, 0.5, 0.4, 0.25] {
            let s = annulus(h);
            let err = (s.conductance - exact) / exact;
            eprintln!(
                "| {h} | {}x{} | {:.5} | {exact:.5} | {:+.3}% | {:.1e} | {:.1e} |",
                s.grid.nx,
                s.grid.ny,
                s.conductance,
                err * 100.0,
                s.residual,
                (s.conductance - s.outer_flux).abs() / s.conductance
            );
        }
        for &h in &[1.0, 0.4, 0.25] {
            let g = make_grid(DOMAIN, h).unwrap();
            let outer = outer_mask(&g, OuterBoundary::Rectangle).unwrap();
            let lp = hole_with_crack(C, 3.0, 30.0, 1e-3, 64);
            let mut fluid = rasterize_fluid(&g, std::slice::from_ref(&lp)).unwrap();
            for (m, &o) in fluid.iter_mut().zip(&outer) {
                *m &= !o;
            }
            for (name, thr) in [
                ("simplicial", SupernodalThreshold::FORCE_SIMPLICIAL),
                ("supernodal", SupernodalThreshold::FORCE_SUPERNODAL),
                ("auto", SupernodalThreshold::AUTO),
            ] {
                let mut best = f64::INFINITY;
                let mut info = (0.0, true, 0usize);
                let mut tt = [0.0; 3];
                for _ in 0..5 {
                    let t = Instant::now();
                    let r = solve_unit(&g, &outer, &fluid, thr).unwrap();
                    best = best.min(t.elapsed().as_secs_f64());
                    info = (r.residual, r.simplicial, r.l_nnz);
                    tt = r.times;
                }
                let t = Instant::now();
                let mut sv = LeakoffSolver::new(DOMAIN, h, OuterBoundary::Rectangle).unwrap();
                let tr0 = Instant::now();
                let _ = rasterize_fluid(&g, std::slice::from_ref(&lp)).unwrap();
                let t_rast = tr0.elapsed().as_secs_f64();
                sv.update(std::slice::from_ref(&lp)).unwrap();
                let t_update = t.elapsed().as_secs_f64();
                eprintln!(
                    "{}x{} {name}: factorize+solve best of 5 = {:.1} ms, residual {:.2e}, simplicial={}, L nnz={}, full update {:.1} ms (rasterize {:.2} ms); last: symbolic {:.1} ms, numeric {:.1} ms, solve {:.1} ms",
                    g.nx, g.ny, best * 1e3, info.0, info.1, info.2, t_update * 1e3, t_rast * 1e3, tt[0] * 1e3, tt[1] * 1e3, tt[2] * 1e3
                );
            }
        }
    }
}
