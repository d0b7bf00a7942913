//! Eq. (10) of the paper assembled in one place (D_u, N_u, g_u and the base coupling D_au), and
//! its Cholesky solve: the plant, the Eq. (3) force and the tests all go through these two calls.
//!
//! For the passive chain, with c_ik = cos(θ_i − θ_k), s_ik = sin(θ_i − θ_k), l_jk of Eq. (5) and
//! M_jk of Eq. (7), Eq. (10) reads, for i = 1..n,
//!   Σ_k M_ik (c_ik θ̈_k + s_ik θ̇_k²) + S_i (cos θ_i (ÿ0 + g0) − sin θ_i ẍ0) = 0,   S_i = Σ_k m_k l_ik,
//! i.e. D_u θ̈ + N_u + g_u + D_auᵀ (ẍ0, ÿ0) = 0 with
//!   D_u = [M_ik c_ik],  N_u,i = Σ_k M_ik s_ik θ̇_k²,  g_u,i = g0 S_i cos θ_i,
//!   row i of D_auᵀ = S_i (−sin θ_i, cos θ_i).
//! [M_ik c_ik] is the kinetic-energy matrix of the chain with the base held still, hence
//! symmetric positive definite; [`Eq10::solve`] factors it with nalgebra's Cholesky.
//!
//! Nothing here uses λ_ij, Eq. (14) or the centre-of-percussion hinge: these are the raw
//! Lagrangian terms, valid for any chain, so the plant built on them stays an independent check
//! of the flat maps and the controller (which share no code with this module).

use crate::error::{InputError, MapError};
use crate::error::{Result, XynrError};
use crate::model::robot::PassiveLink;
use nalgebra::{Cholesky, DMatrix, DVector, Dim, Dyn, Matrix, OMatrix, SMatrix, SVector, StorageMut, U2};

/// l_jk of Eq. (5) with 0-based j, k: l_j (the joint spacing) for j < k, d_j for j = k, 0 for j > k.
fn l_jk(spacing: &[f64], links: &[PassiveLink], j: usize, k: usize) -> f64 {
    use std::cmp::Ordering::*;
    match j.cmp(&k) {
        // j < k <= n - 1, so only l_1..l_{n-1} are read; a missing one counts as 0.
        Less => spacing.get(j).copied().unwrap_or(0.0),
        Equal => links[j].com,
        Greater => 0.0,
    }
}

/// The configuration-independent coefficients of Eq. (10): M_jk of Eq. (7) and the first
/// moments S_j = Σ_k m_k l_jk of the links from joint j onward about joint j.
#[derive(Debug, Clone, PartialEq)]
pub struct Coefficients {
    /// M_jk = δ_jk I_j + Σ_l m_l l_jl l_kl (Eq. 7), n × n, symmetric to the last bit.
    pub m: DMatrix<f64>,
    /// S_j, length n.
    pub s: DVector<f64>,
}

impl Coefficients {
    /// From link data and joint spacings l_1..l_{n-1} (an n-th entry is allowed and unused:
    /// Eq. (5) never reads l_n).
    pub(crate) fn new(links: &[PassiveLink], spacing: &[f64]) -> Self {
        let n = links.len();
        // Filled for j <= k and mirrored, so the matrix is symmetric to the last bit.
        let mut m = DMatrix::zeros(n, n);
        for j in 0..n {
            for k in j..n {
                let mut s = if j == k { links[j].inertia } else { 0.0 };
                for (l, link) in links.iter().enumerate() {
                    s += link.mass * l_jk(spacing, links, j, l) * l_jk(spacing, links, k, l);
                }
                m[(j, k)] = s;
                m[(k, j)] = s;
            }
        }
        let s = DVector::from_fn(n, |j, _| {
            links
                .iter()
                .enumerate()
                .map(|(k, link)| link.mass * l_jk(spacing, links, j, k))
                .sum()
        });
        Coefficients { m, s }
    }

    /// Number of links n.
    pub fn n(&self) -> usize {
        self.s.len()
    }
}

/// The terms of Eq. (10) at one passive state (θ, θ̇), in buffers allocated once:
/// D_u θ̈ + N_u + g_u + D_auᵀ (ẍ0, ÿ0) = 0.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Eq10 {
    /// D_u = [M_ik cos(θ_i − θ_k)], n × n. After [`Eq10::solve`] it holds the Cholesky factor
    /// (lower triangle) instead, until the next [`Eq10::assemble`].
    pub du: DMatrix<f64>,
    /// N_u,i = Σ_k M_ik sin(θ_i − θ_k) θ̇_k².
    pub nu: DVector<f64>,
    /// g_u,i = g0 S_i cos θ_i.
    pub gu: DVector<f64>,
    /// D_auᵀ, n × 2: row i is S_i (−sin θ_i, cos θ_i).
    pub dau_t: OMatrix<f64, Dyn, U2>,
    /// sin θ_i and cos θ_i, one `sin_cos` per link.
    pub sin: DVector<f64>,
    pub cos: DVector<f64>,
}

impl Eq10 {
    /// Zeroed buffers for n links.
    pub(crate) fn new(n: usize) -> Self {
        Eq10 {
            du: DMatrix::zeros(n, n),
            nu: DVector::zeros(n),
            gu: DVector::zeros(n),
            dau_t: OMatrix::<f64, Dyn, U2>::zeros(n),
            sin: DVector::zeros(n),
            cos: DVector::zeros(n),
        }
    }

    /// Number of links n.
    pub(crate) fn n(&self) -> usize {
        self.nu.len()
    }

    /// The fields are public (tests read and set them): a buffer resized to another n is an
    /// error here rather than a panic in the loops. Plain comparisons on the hot path; the error
    /// is built only when one fails.
    fn check_shapes(&self) -> Result<()> {
        let n = self.n();
        let ok = self.du.nrows() == n
            && self.du.ncols() == n
            && self.gu.len() == n
            && self.dau_t.nrows() == n
            && self.sin.len() == n
            && self.cos.len() == n;
        if ok {
            Ok(())
        } else {
            Err(self.shape_error())
        }
    }

    #[cold]
    fn shape_error(&self) -> XynrError {
        let n = self.n();
        let sizes = [
            ("D_u rows", self.du.nrows()),
            ("D_u columns", self.du.ncols()),
            ("g_u", self.gu.len()),
            ("D_au^T rows", self.dau_t.nrows()),
            ("sin", self.sin.len()),
            ("cos", self.cos.len()),
        ];
        let (what, got) = sizes
            .into_iter()
            .find(|&(_, got)| got != n)
            .unwrap_or(("Eq. (10) buffers", n));
        InputError::WrongLength {
            what,
            expected: n,
            got,
            n: None,
        }
        .into()
    }

    /// Fills every term of Eq. (10) for the chain `c` under gravity `g0` at (θ, θ̇). One
    /// `sin_cos` per link: c_ik and s_ik come from the angle-difference identities, which keep
    /// D_u exactly symmetric and N_u's s_ik exactly antisymmetric. Checks lengths only (no
    /// finiteness: the callers check their own inputs and outputs); never allocates.
    pub(crate) fn assemble(&mut self, c: &Coefficients, g0: f64, theta: &[f64], theta_dot: &[f64]) -> Result<()> {
        let n = self.n();
        self.check_shapes()?;
        if c.m.shape() != (n, n) {
            return Err(InputError::WrongLength {
                what: "Eq. (10) coefficients M",
                expected: n,
                got: c.m.nrows(),
                n: None,
            }
            .into());
        }
        if c.n() != n || theta.len() != n || theta_dot.len() != n {
            let (what, got) = if c.n() != n {
                ("Eq. (10) coefficients", c.n())
            } else if theta.len() != n {
                ("theta", theta.len())
            } else {
                ("theta_dot", theta_dot.len())
            };
            return Err(InputError::WrongLength {
                what,
                expected: n,
                got,
                n: None,
            }
            .into());
        }
        self.fill(c, g0, theta, theta_dot);
        Ok(())
    }

    /// [`Eq10::assemble`] without its shape checks, for the plant and the force: they own their
    /// buffers (built by [`Eq10::new`] for their n, never resized) and check the state's lengths
    /// first, so on the hot path the checks would only repeat (about 4% of the closed loop's
    /// instructions, BENCHMARKS.md).
    pub(crate) fn fill(&mut self, c: &Coefficients, g0: f64, theta: &[f64], theta_dot: &[f64]) {
        let n = self.n();
        // Plain column-major slices of the right length: the loops below then index without
        // bounds checks, which nalgebra's (row, column) indexing would repeat per entry.
        let m = &c.m.as_slice()[..n * n];
        let s_coef = &c.s.as_slice()[..n];
        let du = &mut self.du.as_mut_slice()[..n * n];
        let (sin, cos) = (&mut self.sin.as_mut_slice()[..n], &mut self.cos.as_mut_slice()[..n]);
        let (nu, gu) = (&mut self.nu.as_mut_slice()[..n], &mut self.gu.as_mut_slice()[..n]);
        let dau_t = &mut self.dau_t.as_mut_slice()[..2 * n];
        let theta_dot = &theta_dot[..n];
        for i in 0..n {
            let (si, ci) = theta[i].sin_cos();
            sin[i] = si;
            cos[i] = ci;
            dau_t[i] = -s_coef[i] * si;
            dau_t[n + i] = s_coef[i] * ci;
            gu[i] = g0 * s_coef[i] * ci;
            nu[i] = 0.0;
        }
        for i in 0..n {
            let (si, ci) = (sin[i], cos[i]);
            du[i * n + i] = m[i * n + i] * (ci * ci + si * si);
            for k in i + 1..n {
                let (sk, ck) = (sin[k], cos[k]);
                let mik = m[k * n + i];
                let d = mik * (ci * ck + si * sk);
                du[k * n + i] = d;
                du[i * n + k] = d;
                // s_ik = −s_ki: one product serves both rows.
                let ms = mik * (si * ck - ci * sk);
                nu[i] += ms * theta_dot[k] * theta_dot[k];
                nu[k] -= ms * theta_dot[i] * theta_dot[i];
            }
        }
    }

    /// Factors D_u = L Lᵀ with nalgebra's Cholesky and solves D_u X = B for every column of
    /// `b` (overwritten by X). `du` then holds L until the next [`Eq10::assemble`]. A pivot that
    /// is not positive and finite (D_u not positive definite: bad data, NaN or overflow) is an
    /// error, and `b` is left unsolved. Never allocates.
    ///
    /// For n <= 4 the factorisation runs on a fixed-size copy (`SMatrix<f64, N, N>`), which the
    /// compiler unrolls; the dynamic `DMatrix` path costs about 3x the instructions at n = 2
    /// (BENCHMARKS.md). Both are the same nalgebra algorithm and give the same L.
    #[cfg(test)]
    pub(crate) fn solve<C: Dim, S: StorageMut<f64, Dyn, C>>(
        &mut self,
        what: &'static str,
        b: &mut Matrix<f64, Dyn, C, S>,
    ) -> Result<()> {
        let n = self.n();
        self.check_shapes()?;
        if b.nrows() != n {
            return Err(InputError::WrongLength {
                what,
                expected: n,
                got: b.nrows(),
                n: None,
            }
            .into());
        }
        self.factor_solve(what, b)
    }

    /// [`Eq10::solve`] without its shape checks, for the owners of the buffers (see [`Eq10::fill`]);
    /// `b` must have n rows.
    pub(crate) fn factor_solve<C: Dim, S: StorageMut<f64, Dyn, C>>(
        &mut self,
        what: &'static str,
        b: &mut Matrix<f64, Dyn, C, S>,
    ) -> Result<()> {
        let bad = match self.n() {
            1 => solve_fixed::<1, C, S>(&mut self.du, b),
            2 => solve_fixed::<2, C, S>(&mut self.du, b),
            3 => solve_fixed::<3, C, S>(&mut self.du, b),
            4 => solve_fixed::<4, C, S>(&mut self.du, b),
            _ => solve_dynamic(&mut self.du, b),
        };
        match bad {
            Some(row) => Err(MapError::NotPositiveDefinite { what, row }.into()),
            None => Ok(()),
        }
    }
}

/// The first row whose Cholesky pivot (the factor's diagonal) is not positive and finite.
fn bad_pivot(diag: impl Iterator<Item = f64>) -> Option<usize> {
    diag.enumerate()
        .find(|(_, d)| !(*d > 0.0 && d.is_finite()))
        .map(|(j, _)| j)
}

/// [`Eq10::solve`] on a fixed-size copy of D_u (`du` is N x N: the caller matched n).
fn solve_fixed<const N: usize, C: Dim, S: StorageMut<f64, Dyn, C>>(
    du: &mut DMatrix<f64>,
    b: &mut Matrix<f64, Dyn, C, S>,
) -> Option<usize> {
    let chol = Cholesky::new_unchecked(SMatrix::<f64, N, N>::from_column_slice(du.as_slice()));
    let l = chol.l_dirty();
    let bad = bad_pivot(l.diagonal().iter().copied());
    du.copy_from(l);
    if bad.is_none() {
        for mut col in b.column_iter_mut() {
            // Shapes match: b has n = N rows (checked by the caller).
            let mut x = SVector::<f64, N>::zeros();
            x.copy_from(&col);
            chol.solve_mut(&mut x);
            col.copy_from(&x);
        }
    }
    bad
}

/// [`Eq10::solve`] on the `DMatrix` itself, for n > 4.
fn solve_dynamic<C: Dim, S: StorageMut<f64, Dyn, C>>(
    du: &mut DMatrix<f64>,
    b: &mut Matrix<f64, Dyn, C, S>,
) -> Option<usize> {
    // Cholesky takes the matrix by value; a 0 x 0 placeholder does not allocate, and the
    // factor's storage goes back into `du` on every path.
    let chol = Cholesky::new_unchecked(std::mem::replace(du, DMatrix::zeros(0, 0)));
    // Read the diagonal in place: `diagonal()` would build an owned (heap) vector.
    let l = chol.l_dirty();
    let bad = bad_pivot((0..l.nrows()).map(|j| l[(j, j)]));
    if bad.is_none() {
        chol.solve_mut(b);
    }
    *du = chol.unpack_dirty();
    bad
}
