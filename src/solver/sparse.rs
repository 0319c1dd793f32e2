//! The sparse symmetric stiffness of a disc assembly and its Cholesky factorisation (faer's
//! supernodal LLᵀ with an approximate-minimum-degree ordering), for the quasi-static solver.
//!
//! Unknowns are three per disc (x, y displacement and rotation) and optionally one more (the
//! common travel of load-controlled rollers). The pattern is the upper triangle of the
//! disc-pair graph in 3 × 3 blocks, built once per pair list: every entry of a pair's 6 × 6
//! element matrix has a fixed slot, so an assembly is a pass of additions into one value
//! array, and the symbolic analysis (ordering, elimination tree, supernodes) is kept until the
//! pair list changes. Factorisation and solves run sequentially (`Par::Seq`), so results do not
//! depend on the thread count.

use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, LltRef, SymbolicCholesky, SymmetricOrdering,
    factorize_symbolic_cholesky,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

/// Why a factorisation failed.
#[derive(Debug, Clone, PartialEq)]
pub enum FactorError {
    /// The matrix is not numerically positive definite (a mechanism the regularisation did
    /// not reach, or a non-finite entry).
    NotPositiveDefinite,
    /// faer could not allocate or analyse the pattern.
    Analysis(String),
}

/// Upper-triangular block pattern of the stiffness and its slot tables.
#[derive(Debug)]
pub struct Pattern {
    discs: usize,
    /// Unknowns: 3 per disc, plus 1 if there is a travel unknown.
    pub dofs: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// Lower-index neighbours of each disc (sorted), as offsets into `nbr`.
    nbr_start: Vec<usize>,
    /// Block index of disc i in the neighbour list of disc j, for each pair (i < j) in the
    /// order the pattern was built from.
    pair_slot: Vec<usize>,
    /// Discs coupled with the travel unknown (sorted).
    travel_rows: Vec<u32>,
}

impl Pattern {
    /// The pattern of `discs` discs coupled by `pairs` (i < j, no duplicates), with a travel
    /// unknown coupled to the y displacement of `travel_discs` if `travel` is true.
    pub fn new(discs: usize, pairs: &[(u32, u32)], travel: bool, travel_discs: &[u32]) -> Self {
        let mut lower: Vec<Vec<u32>> = vec![Vec::new(); discs];
        for &(i, j) in pairs {
            lower[j as usize].push(i);
        }
        for l in &mut lower {
            l.sort_unstable();
            l.dedup();
        }
        let mut nbr_start = Vec::with_capacity(discs + 1);
        let mut nbr = Vec::new();
        nbr_start.push(0);
        for l in &lower {
            nbr.extend_from_slice(l);
            nbr_start.push(nbr.len());
        }
        let pair_slot = pairs
            .iter()
            .map(|&(i, j)| {
                let l = &nbr[nbr_start[j as usize]..nbr_start[j as usize + 1]];
                l.binary_search(&i).unwrap_or(0)
            })
            .collect();
        let mut travel_rows = travel_discs.to_vec();
        travel_rows.sort_unstable();
        travel_rows.dedup();
        if !travel {
            travel_rows.clear();
        }
        let dofs = 3 * discs + usize::from(travel);
        let mut col_ptr = Vec::with_capacity(dofs + 1);
        let mut row_idx = Vec::new();
        col_ptr.push(0);
        for c in 0..discs {
            let l = &nbr[nbr_start[c]..nbr_start[c + 1]];
            for q in 0..3 {
                for &r in l {
                    row_idx.extend((0..3).map(|p| 3 * r as usize + p));
                }
                row_idx.extend((0..=q).map(|p| 3 * c + p));
                col_ptr.push(row_idx.len());
            }
        }
        if travel {
            row_idx.extend(travel_rows.iter().map(|&k| 3 * k as usize + 1));
            row_idx.push(3 * discs);
            col_ptr.push(row_idx.len());
        }
        Self {
            discs,
            dofs,
            col_ptr,
            row_idx,
            nbr_start,
            pair_slot,
            travel_rows,
        }
    }

    /// Stored entries (upper triangle).
    pub fn nnz(&self) -> usize {
        self.row_idx.len()
    }

    /// Slot of entry (row 3c + p, column 3c + q) of disc c's diagonal block, p ≤ q.
    #[inline]
    fn diag(&self, c: usize, p: usize, q: usize) -> usize {
        let lower = self.nbr_start[c + 1] - self.nbr_start[c];
        self.col_ptr[3 * c + q] + 3 * lower + p
    }

    /// Adds a pair's symmetric 6 × 6 element matrix (unknowns of i, then of j) for the
    /// `pair`-th pair of the pattern's list, which joins discs i < j.
    #[inline]
    pub fn add_pair(
        &self,
        values: &mut [f64],
        pair: usize,
        i: usize,
        j: usize,
        ke: &[[f64; 6]; 6],
    ) {
        for q in 0..3 {
            for p in 0..=q {
                values[self.diag(i, p, q)] += ke[p][q];
                values[self.diag(j, p, q)] += ke[3 + p][3 + q];
            }
            let base = self.col_ptr[3 * j + q] + 3 * self.pair_slot[pair];
            for p in 0..3 {
                values[base + p] += ke[p][3 + q];
            }
        }
    }

    /// Adds `k` to the diagonal entry of unknown `dof`.
    #[inline]
    pub fn add_diagonal(&self, values: &mut [f64], dof: usize, k: f64) {
        if dof == 3 * self.discs {
            let end = self.col_ptr[dof + 1];
            values[end - 1] += k;
        } else {
            let (c, q) = (dof / 3, dof % 3);
            values[self.diag(c, q, q)] += k;
        }
    }

    /// Multiplies every diagonal entry by `factor`.
    pub fn scale_diagonal(&self, values: &mut [f64], factor: f64) {
        for c in 0..self.discs {
            for q in 0..3 {
                values[self.diag(c, q, q)] *= factor;
            }
        }
        if self.dofs > 3 * self.discs {
            let end = self.col_ptr[self.dofs];
            values[end - 1] *= factor;
        }
    }

    /// Adds a spring of stiffness `k` between disc `disc`'s y displacement and the travel
    /// unknown, whose displacement enters the spring with the opposite sign.
    #[inline]
    pub fn add_travel_spring(&self, values: &mut [f64], disc: u32, k: f64) {
        self.add_diagonal(values, 3 * disc as usize + 1, k);
        self.add_diagonal(values, 3 * self.discs, k);
        if let Ok(pos) = self.travel_rows.binary_search(&disc) {
            values[self.col_ptr[3 * self.discs] + pos] -= k;
        }
    }

    /// Replaces row and column `dof` by `scale` times the identity's (a prescribed unknown
    /// whose increment is known: its solve gives zero where its residual is zero). Scans the
    /// stored entries once.
    pub fn constrain(&self, values: &mut [f64], dof: usize, scale: f64) {
        for c in dof..self.dofs {
            for e in self.col_ptr[c]..self.col_ptr[c + 1] {
                let r = self.row_idx[e];
                if c == dof || r == dof {
                    values[e] = if r == c { scale } else { 0.0 };
                }
            }
        }
    }

    /// The full symmetric matrix of `values` as dense rows (tests of small systems).
    #[cfg(test)]
    pub(crate) fn dense(&self, values: &[f64]) -> Vec<Vec<f64>> {
        let mut a = vec![vec![0.0; self.dofs]; self.dofs];
        for c in 0..self.dofs {
            for e in self.col_ptr[c]..self.col_ptr[c + 1] {
                let r = self.row_idx[e];
                a[r][c] += values[e];
                if r != c {
                    a[c][r] += values[e];
                }
            }
        }
        a
    }

    fn symbolic(&self) -> SymbolicSparseColMatRef<'_, usize> {
        SymbolicSparseColMatRef::new_checked(
            self.dofs,
            self.dofs,
            &self.col_ptr,
            None,
            &self.row_idx,
        )
    }
}

/// A Cholesky factorisation kept across assemblies of one pattern.
pub struct Factor {
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    stack: MemBuffer,
    /// Entries of the factor L.
    pub factor_entries: usize,
}

impl std::fmt::Debug for Factor {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Factor")
            .field("dofs", &self.symbolic.nrows())
            .field("factor_entries", &self.factor_entries)
            .finish_non_exhaustive()
    }
}

impl Factor {
    /// The symbolic analysis of `pattern` (ordering and elimination structure).
    pub fn analyse(pattern: &Pattern) -> Result<Self, FactorError> {
        let symbolic = factorize_symbolic_cholesky(
            pattern.symbolic(),
            Side::Upper,
            SymmetricOrdering::Amd,
            CholeskySymbolicParams::default(),
        )
        .map_err(|e| FactorError::Analysis(format!("{e:?}")))?;
        let req = symbolic
            .factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default())
            .or(symbolic.solve_in_place_scratch::<f64>(1, Par::Seq));
        let stack = MemBuffer::try_new(req).map_err(|e| FactorError::Analysis(format!("{e:?}")))?;
        let n = symbolic.len_val();
        Ok(Self {
            symbolic,
            values: vec![0.0; n],
            stack,
            factor_entries: n,
        })
    }

    /// Factorises the matrix with `pattern` and `values` (upper triangle).
    pub fn factorise(&mut self, pattern: &Pattern, values: &[f64]) -> Result<(), FactorError> {
        if !values.iter().all(|v| v.is_finite()) {
            return Err(FactorError::NotPositiveDefinite);
        }
        let a = SparseColMatRef::new(pattern.symbolic(), values);
        self.symbolic
            .factorize_numeric_llt(
                &mut self.values,
                a,
                Side::Upper,
                Default::default(),
                Par::Seq,
                MemStack::new(&mut self.stack),
                Default::default(),
            )
            .map(|_| ())
            .map_err(|_| FactorError::NotPositiveDefinite)
    }

    /// Solves K x = b in place with the last factorisation.
    pub fn solve(&mut self, b: &mut [f64]) {
        let n = b.len();
        let llt = LltRef::new(&self.symbolic, &self.values);
        let rhs = MatMut::from_column_major_slice_mut(b, n, 1);
        llt.solve_in_place_with_conj(Conj::No, rhs, Par::Seq, MemStack::new(&mut self.stack));
    }
}
