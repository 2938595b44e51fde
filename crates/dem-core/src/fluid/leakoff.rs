//! Darcy leak-off, Eqs. (10)-(13): steady Laplace for the pore pressure on a finite-difference
//! grid, `p = p(t)` on nodes inside the fluid region, `p_res` on the outer boundary.
//!
//! Guarantees:
//! - grid nodes at `x0 + i*spacing`, `y0 + j*spacing`, i in 0..nx, j in 0..ny, covering the domain
//!   (nx = round((x1-x0)/spacing) + 1); node index = j*nx + i (row-major, (ny, nx) in numpy);
//! - fluid nodes: inside any loop (even-odd) or whose dual cell (the square of side `spacing`
//!   centred on the node) is crossed by a loop segment — so thin cracks are felt;
//! - the problem is linear in `p - p_res`, so only the unit problem (u = 1 on fluid nodes, 0 on the
//!   outer boundary) is solved; it is re-factorized only when the set of fluid nodes changes;
//! - 5-point Laplacian, sparse Cholesky from faer (simplicial below 50,000 unknowns, supernodal
//!   from there), residual checked after each solve;
//! - conductance G = sum over grid links fluid->free of (1 - u_free); dV_lost/dt = h (k/mu) (p - p_res) G;
//! - a sealed wall ([`LeakoffSolver::seal`], the well's wall with `well_wall = "sealed"`) is a set
//!   of nodes no flux enters: a sealed node, fluid or not, is neither a Dirichlet node nor an
//!   unknown, and a link to one is dropped from the stencil (Neumann) and from every flux sum.
//!
//! Details settled here:
//! - outer-boundary nodes take precedence over fluid nodes: a rasterized fluid node that lies on
//!   the outer boundary is held at u = 0 and is not reported in [`LeakoffSolver::fluid_mask`]
//!   (breakthrough); a direct link fluid -> outer then counts 1 in both G and the outer flux, so
//!   G sums `1 - u` over every link from a fluid node to a non-fluid node;
//! - with [`OuterBoundary::Circle`] the domain edge nodes are outer nodes too (u = 0), so that
//!   every free node has its four neighbours (relevant only when the circle leaves the domain);
//! - the matrix is the negative 5-point Laplacian on the free nodes (4 on the diagonal, less one
//!   per sealed neighbour, -1 per free neighbour), right-hand side = number of open (not sealed)
//!   fluid neighbours; ordering AMD, factorization forced simplicial below
//!   `linear::SUPERNODAL_FROM` unknowns and supernodal from there (a steady solve whose supernodal
//!   factor misses the residual is redone simplicial), `Par::Seq`;
//! - the relative residual `||A x - b||_inf / ||b||_inf` is computed from the stencil (not from
//!   faer's matrix) after each solve and must be <= [`RESIDUAL_TOL`], else `DemError::Solver`;
//!   on any error the previous solution is kept unchanged.

use crate::error::{DemError, Result};
use crate::geometry::Vec2;

use faer::sparse::linalg::SupernodalThreshold;
use linear::{Factor, FreeNodes};

mod linear;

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
    /// Impermeable nodes (the sealed well's wall), all false unless [`LeakoffSolver::seal`]ed.
    sealed: Vec<bool>,
    field: Vec<f64>,
    conductance: f64,
    outer_flux: f64,
    residual: f64,
    factorizations: usize,
    /// The transient problem's unknowns and factor for the current fluid nodes and shift.
    diffusion: Option<(FreeNodes, Factor, f64)>,
    /// For the transient loss: (open links fluid -> non-fluid, sum of the field over their far
    /// ends) of the current fluid nodes and field; `None` when either changed.
    loss_links: Option<(f64, f64)>,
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
            sealed: vec![false; n],
            field: vec![0.0; n],
            conductance: 0.0,
            outer_flux: 0.0,
            residual: 0.0,
            factorizations: 0,
            diffusion: None,
            loss_links: None,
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
        let sol = solve_unit(&self.grid, &self.outer, &mask, &self.sealed, None)?;
        if sol.factorized {
            self.factorizations += 1;
        }
        self.fluid = mask;
        self.diffusion = None;
        self.loss_links = None;
        self.field = sol.field;
        self.residual = sol.residual;
        let (g, q) = fluxes(&self.grid, &self.outer, &self.fluid, &self.sealed, &self.field, 1.0);
        self.conductance = g;
        self.outer_flux = q;
        Ok(true)
    }
    /// Seals the wall of the closed loop `wall` (the well): the nodes it rasterizes to, the ring
    /// of their grid neighbours (so that the wall's small elastic motion never uncovers an open
    /// node) and any pocket this encloses let no flux through. Outer nodes are never sealed.
    /// The current solution is forgotten (no fluid nodes, G = 0) until the next
    /// [`LeakoffSolver::update`] solves again.
    pub fn seal(&mut self, wall: &[Vec2]) -> Result<()> {
        let inside = rasterize_fluid(&self.grid, &[wall.to_vec()])?;
        let mut sealed = inside.clone();
        for p in (0..self.grid.len()).filter(|&p| inside[p]) {
            for q in neighbours(&self.grid, p) {
                sealed[q] = true;
            }
        }
        for (s, &o) in sealed.iter_mut().zip(&self.outer) {
            *s &= !o;
        }
        // Nodes the outer boundary cannot reach without crossing the seal are sealed too: a pocket
        // of unknowns with only sealed links around it would make the matrix singular.
        let mut reached = self.outer.clone();
        let mut stack: Vec<usize> = (0..self.grid.len()).filter(|&p| self.outer[p]).collect();
        while let Some(p) = stack.pop() {
            for q in neighbours(&self.grid, p) {
                if !reached[q] && !sealed[q] {
                    reached[q] = true;
                    stack.push(q);
                }
            }
        }
        for (s, &r) in sealed.iter_mut().zip(&reached) {
            *s |= !r;
        }
        self.sealed = sealed;
        self.fluid.fill(false);
        self.field.fill(0.0);
        self.conductance = 0.0;
        self.outer_flux = 0.0;
        self.residual = 0.0;
        self.diffusion = None;
        self.loss_links = None;
        Ok(())
    }
    /// Sealed nodes per node, row-major (all false unless [`LeakoffSolver::seal`]ed).
    pub fn sealed_mask(&self) -> &[bool] {
        &self.sealed
    }
    /// Whether any node is sealed (after a [`LeakoffSolver::seal`] whose wall lies on the grid).
    pub fn is_sealed(&self) -> bool {
        self.sealed.iter().any(|&s| s)
    }
    /// One backward-Euler step of the transient pore pressure (docs/MODEL.md §9, "Transient
    /// leak-off"): `excess` (pore pressure above `p_res` at every node, row-major) goes from
    /// time n to n + 1 with the fluid nodes at `boundary_excess` (`p - p_res`) and the outer
    /// nodes at 0. `shift = h^2 storage mu / (k dt)`; the factor of `(4 + shift) I - neighbours`
    /// (less on the diagonal next to a sealed node) is kept until the fluid nodes or the shift
    /// change.
    pub fn advance_pore_pressure(&mut self, excess: &mut [f64], boundary_excess: f64, shift: f64) -> Result<()> {
        if excess.len() != self.grid.len() {
            return Err(DemError::Solver(format!(
                "pore-pressure field has {} values for {} grid nodes",
                excess.len(),
                self.grid.len()
            )));
        }
        if !(shift.is_finite() && shift > 0.0) || !boundary_excess.is_finite() {
            return Err(DemError::Solver(format!(
                "transient pore pressure needs a finite shift > 0 and a finite fluid pressure, got {shift:e}, {boundary_excess:e}"
            )));
        }
        if !matches!(&self.diffusion, Some((_, _, s)) if *s == shift) {
            let nodes = FreeNodes::new(&self.grid, &self.outer, &self.fluid, &self.sealed);
            let factor =
                Factor::new(nodes.len(), &nodes.matrix(self.grid.nx, shift), linear::factorization_for(nodes.len()))?;
            self.factorizations += 1;
            self.diffusion = Some((nodes, factor, shift));
        }
        let (nodes, factor, _) =
            self.diffusion.as_ref().ok_or_else(|| DemError::Solver("transient pore-pressure factor missing".into()))?;
        let b: Vec<f64> =
            nodes.free.iter().zip(&nodes.fluid_neighbours).map(|(&p, &nf)| shift * excess[p] + boundary_excess * nf).collect();
        let mut x = b.clone();
        if !x.is_empty() {
            factor.solve_in_place(&mut x)?;
        }
        let bnorm = b.iter().fold(0.0_f64, |acc, v| acc.max(v.abs()));
        let residual = if bnorm > 0.0 { nodes.residual(self.grid.nx, shift, &x, &b) / bnorm } else { 0.0 };
        if residual.is_nan() || residual > RESIDUAL_TOL {
            return Err(DemError::Solver(format!(
                "relative residual {residual:e} of the transient pore-pressure solve ({} unknowns) exceeds {RESIDUAL_TOL:e}",
                x.len()
            )));
        }
        for (value, (&f, &o)) in excess.iter_mut().zip(self.fluid.iter().zip(&self.outer)) {
            if f {
                *value = boundary_excess;
            } else if o {
                *value = 0.0;
            }
        }
        for (&p, &v) in nodes.free.iter().zip(&x) {
            excess[p] = v;
        }
        self.residual = residual;
        self.loss_links = None;
        Ok(())
    }
    /// Flux of the transient field out of the fluid region with the fluid nodes at
    /// `boundary_excess`, and into the outer boundary, in units of `h (k/mu)` (Pa):
    /// `dV_lost/dt = h (k/mu) * .0`. One pass over the grid.
    pub fn transient_flux(&self, excess: &[f64], boundary_excess: f64) -> (f64, f64) {
        fluxes(&self.grid, &self.outer, &self.fluid, &self.sealed, excess, boundary_excess)
    }
    /// The flux out of the fluid region of [`LeakoffSolver::transient_flux`] for the field of the
    /// last [`LeakoffSolver::advance_pore_pressure`], at any fluid pressure without a pass over
    /// the grid: `boundary_excess L - W` with L links fluid -> non-fluid and W the field summed
    /// over their far ends, both kept until the fluid nodes or the field change (the step
    /// calls this every time the pressure moves).
    pub fn transient_loss(&mut self, excess: &[f64], boundary_excess: f64) -> f64 {
        let (grid, fluid, sealed) = (&self.grid, &self.fluid, &self.sealed);
        let (links, far_field) = *self.loss_links.get_or_insert_with(|| fluid_links(grid, fluid, sealed, excess));
        boundary_excess * links - far_field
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

/// Solves the unit problem for a given fluid mask (fluid nodes are never outer nodes), with the
/// factorization `threshold` or, for `None`, the one for its size (`linear::factorization_for`).
fn solve_unit(
    grid: &Grid,
    outer: &[bool],
    fluid: &[bool],
    sealed: &[bool],
    threshold: Option<SupernodalThreshold>,
) -> Result<Solved> {
    let mut field: Vec<f64> = fluid.iter().map(|&f| if f { 1.0 } else { 0.0 }).collect();
    let nodes = FreeNodes::new(grid, outer, fluid, sealed);
    let m = nodes.len();
    let b = &nodes.fluid_neighbours;
    let bnorm = b.iter().fold(0.0_f64, |acc, v| acc.max(v.abs()));
    if m == 0 || bnorm == 0.0 {
        return Ok(Solved { field, residual: 0.0, factorized: false, simplicial: true, l_nnz: 0, times: [0.0; 3] });
    }
    let chosen = threshold.unwrap_or_else(|| linear::factorization_for(m));
    let (factor, x, residual, solve_time) = match factor_and_solve(&nodes, grid.nx, bnorm, chosen) {
        // The supernodal path is checked like the simplicial one; should it ever miss the
        // residual, the simplicial factor (the reference of every test) decides.
        Err(DemError::Solver(_)) if threshold.is_none() && chosen != SupernodalThreshold::FORCE_SIMPLICIAL => {
            factor_and_solve(&nodes, grid.nx, bnorm, SupernodalThreshold::FORCE_SIMPLICIAL)?
        }
        other => other?,
    };
    for (k, &p) in nodes.free.iter().enumerate() {
        field[p] = x[k];
    }
    let times = [factor.times[0], factor.times[1], solve_time];
    Ok(Solved { field, residual, factorized: true, simplicial: factor.simplicial(), l_nnz: factor.l_nnz(), times })
}

/// Factorizes the unit problem on `nodes` and solves it: the factor, the solution on the free
/// nodes, its relative residual (checked against [`RESIDUAL_TOL`]) and the solve's seconds.
fn factor_and_solve(
    nodes: &FreeNodes,
    nx: usize,
    bnorm: f64,
    threshold: SupernodalThreshold,
) -> Result<(Factor, Vec<f64>, f64, f64)> {
    let (m, b) = (nodes.len(), &nodes.fluid_neighbours);
    let factor = Factor::new(m, &nodes.matrix(nx, 0.0), threshold)?;
    let start = std::time::Instant::now();
    let mut x = b.clone();
    factor.solve_in_place(&mut x)?;
    let solve_time = start.elapsed().as_secs_f64();
    let residual = nodes.residual(nx, 0.0, &x, b) / bnorm;
    if residual.is_nan() || residual > RESIDUAL_TOL {
        return Err(DemError::Solver(format!(
            "relative residual {residual:e} of the unit solve ({m} unknowns) exceeds {RESIDUAL_TOL:e}"
        )));
    }
    Ok((factor, x, residual, solve_time))
}

/// The grid neighbours of node `p` (4, fewer on the domain edge), in a fixed order.
#[inline]
fn neighbours(grid: &Grid, p: usize) -> impl Iterator<Item = usize> {
    let (nx, ny) = (grid.nx, grid.ny);
    let (i, j) = (p % nx, p / nx);
    [(i > 0, p.wrapping_sub(1)), (i + 1 < nx, p + 1), (j > 0, p.wrapping_sub(nx)), (j + 1 < ny, p + nx)]
        .into_iter()
        .filter_map(|(inside, q)| inside.then_some(q))
}

/// (G, outer flux): G = sum over links open fluid -> open non-fluid of (boundary - u) (the unit
/// problem: boundary = 1); outer flux = sum over links open non-outer -> outer of u; links to or
/// from a sealed node carry nothing. Fixed summation order (deterministic).
fn fluxes(grid: &Grid, outer: &[bool], fluid: &[bool], sealed: &[bool], field: &[f64], boundary: f64) -> (f64, f64) {
    let mut g = 0.0;
    let mut q = 0.0;
    for p in 0..grid.len() {
        if sealed[p] {
            continue;
        }
        if fluid[p] {
            for r in neighbours(grid, p).filter(|&r| !fluid[r] && !sealed[r]) {
                g += boundary - field[r];
            }
        } else if outer[p] {
            for r in neighbours(grid, p).filter(|&r| !outer[r] && !sealed[r]) {
                q += field[r];
            }
        }
    }
    (g, q)
}

/// (number of open links fluid -> non-fluid, sum of `field` over their far ends), in the order
/// of [`fluxes`]: the flux out of the fluid region is `boundary * links - sum`.
fn fluid_links(grid: &Grid, fluid: &[bool], sealed: &[bool], field: &[f64]) -> (f64, f64) {
    let (mut links, mut sum) = (0.0, 0.0);
    for p in (0..grid.len()).filter(|&p| fluid[p] && !sealed[p]) {
        for r in neighbours(grid, p).filter(|&r| !fluid[r] && !sealed[r]) {
            links += 1.0;
            sum += field[r];
        }
    }
    (links, sum)
}

#[cfg(test)]
mod tests;
#[cfg(test)]
mod tests_transient;
#[cfg(test)]
mod tests_sealed;
