//! The linear algebra shared by the steady (unit) and the transient pore-pressure problems:
//! the free nodes of the grid, the 5-point matrix `(4 + shift) I - neighbours` on them (less on
//! the diagonal next to a sealed node), its
//! sparse Cholesky factor (faer, AMD ordering) and the residual checked from the stencil.

use super::Grid;
use crate::error::{DemError, Result};

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    factorize_symbolic_cholesky, CholeskySymbolicParams, LltRef, SymbolicCholesky, SymbolicCholeskyRaw,
    SymmetricOrdering,
};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::{SparseColMat, Triplet};
use faer::{Conj, MatMut, Par, Side};

/// From this many unknowns on, the factorization is supernodal: 3.2x faster than simplicial at
/// 481 x 481 (229k unknowns: 0.50 against 1.60 s) and 2.2x at 301 x 301 (90k), no faster at
/// 121 x 121 (14.6k), where the bundled injection scenarios' grids are (docs/MODEL.md,
/// Appendix B): below it their results stay bitwise those of the simplicial factor.
pub(super) const SUPERNODAL_FROM: usize = 50_000;

/// The factorization for a problem of `unknowns` (see [`SUPERNODAL_FROM`]).
pub(super) fn factorization_for(unknowns: usize) -> SupernodalThreshold {
    if unknowns >= SUPERNODAL_FROM {
        SupernodalThreshold::FORCE_SUPERNODAL
    } else {
        SupernodalThreshold::FORCE_SIMPLICIAL
    }
}

/// No free-node index (a fluid, outer or sealed node).
pub(super) const NONE: usize = usize::MAX;

/// The unknowns: nodes neither fluid nor outer nor sealed, numbered in node order.
pub(super) struct FreeNodes {
    /// Node index of each unknown.
    pub free: Vec<usize>,
    /// Unknown of each node, or [`NONE`].
    pub index: Vec<usize>,
    /// Number of open (not sealed) fluid neighbours of each unknown (the unit right-hand side).
    pub fluid_neighbours: Vec<f64>,
    /// Diagonal of the Laplacian: 4 minus the sealed neighbours (no flux crosses a link to a
    /// sealed node: the Neumann condition of an impermeable wall).
    pub diagonal: Vec<f64>,
}

impl FreeNodes {
    pub fn new(grid: &Grid, outer: &[bool], fluid: &[bool], sealed: &[bool]) -> FreeNodes {
        let (nx, n) = (grid.nx, grid.len());
        let mut index = vec![NONE; n];
        let mut free = Vec::new();
        for p in 0..n {
            if !fluid[p] && !outer[p] && !sealed[p] {
                index[p] = free.len();
                free.push(p);
            }
        }
        // A free node is never on the domain edge (edge nodes are outer), so p +- 1, p +- nx exist.
        let around = |p: usize| [p - 1, p + 1, p - nx, p + nx];
        let fluid_neighbours =
            free.iter().map(|&p| around(p).iter().filter(|&&q| fluid[q] && !sealed[q]).count() as f64).collect();
        let diagonal = free.iter().map(|&p| 4.0 - around(p).iter().filter(|&&q| sealed[q]).count() as f64).collect();
        FreeNodes { free, index, fluid_neighbours, diagonal }
    }

    pub fn len(&self) -> usize {
        self.free.len()
    }

    /// Lower triangle of `(diagonal + shift) I - (free neighbours)`: SPD for `shift >= 0` as long
    /// as every connected set of free nodes touches a fluid or outer node (see `seal`).
    pub fn matrix(&self, nx: usize, shift: f64) -> Vec<Triplet<usize, usize, f64>> {
        let mut trips = Vec::with_capacity(3 * self.len());
        for (k, &p) in self.free.iter().enumerate() {
            trips.push(Triplet::new(k, k, self.diagonal[k] + shift));
            // lower triangle: neighbours with a smaller free index (left and below)
            for q in [p - 1, p - nx] {
                if self.index[q] != NONE {
                    trips.push(Triplet::new(k, self.index[q], -1.0));
                }
            }
        }
        trips
    }

    /// `max |(diagonal + shift) x - (free neighbours of x) - b|` from the stencil itself (NaN-propagating).
    pub fn residual(&self, nx: usize, shift: f64, x: &[f64], b: &[f64]) -> f64 {
        let mut rmax = 0.0_f64;
        for (k, &p) in self.free.iter().enumerate() {
            let mut ax = (self.diagonal[k] + shift) * x[k];
            for q in [p - 1, p + 1, p - nx, p + nx] {
                if self.index[q] != NONE {
                    ax -= x[self.index[q]];
                }
            }
            let r = (ax - b[k]).abs();
            if r > rmax || r.is_nan() {
                rmax = r;
            }
        }
        rmax
    }
}

/// A sparse Cholesky factor L L^T, kept for repeated solves.
pub(super) struct Factor {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    /// Seconds in the symbolic (AMD + etree) and numeric factorizations.
    pub times: [f64; 2],
}

fn solver_err(what: &str, e: &dyn std::fmt::Debug) -> DemError {
    DemError::Solver(format!("{what}: {e:?}"))
}

impl Factor {
    /// Factorizes the `m x m` SPD matrix given by its lower triangle.
    pub fn new(m: usize, lower: &[Triplet<usize, usize, f64>], threshold: SupernodalThreshold) -> Result<Factor> {
        let a = SparseColMat::<usize, f64>::try_new_from_triplets(m, m, lower)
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
        let mut values = vec![0.0_f64; symbolic.len_val()];
        let mut mem = MemBuffer::try_new(symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()))
            .map_err(|e| solver_err("workspace", &e))?;
        symbolic
            .factorize_numeric_llt(
                &mut values,
                a.as_ref(),
                Side::Lower,
                Default::default(),
                Par::Seq,
                MemStack::new(&mut mem),
                Default::default(),
            )
            .map_err(|e| solver_err("numeric Cholesky (matrix not SPD?)", &e))?;
        let t2 = std::time::Instant::now();
        Ok(Factor { symbolic, values, times: [(t1 - t0).as_secs_f64(), (t2 - t1).as_secs_f64()] })
    }

    /// Whether faer chose the simplicial factorization.
    pub fn simplicial(&self) -> bool {
        matches!(self.symbolic.raw(), SymbolicCholeskyRaw::Simplicial(_))
    }

    /// Stored entries of L.
    pub fn l_nnz(&self) -> usize {
        self.values.len()
    }

    /// Overwrites `x` (the right-hand side) with the solution.
    pub fn solve_in_place(&self, x: &mut [f64]) -> Result<()> {
        let m = x.len();
        let mut mem = MemBuffer::try_new(self.symbolic.solve_in_place_scratch::<f64>(1, Par::Seq))
            .map_err(|e| solver_err("workspace", &e))?;
        LltRef::new(&self.symbolic, &self.values).solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(x, m, 1),
            Par::Seq,
            MemStack::new(&mut mem),
        );
        Ok(())
    }
}
