//! Composite Gauss–Legendre quadrature on [0, T]: how the plan optimiser integrates its costs.
//!
//! G points per subinterval integrate polynomials of degree 2G − 1 exactly; for a smooth
//! integrand the error of S equal subintervals is (T/S)^(2G) · T · max|f^(2G)| · (G!)⁴ /
//! ((2G + 1) ((2G)!)³), so it falls like S^(−2G). The optimiser's integrands (squared
//! accelerations, forces and link rates of a polynomial plan through the flat map) are analytic
//! away from the singularities its constraints keep the plan from, but a plan whose LRAP
//! accelerations dip close to zero has sharp peaks; so the optimiser doubles S from 16 until two
//! rules agree to 1e-9 relative or S reaches its cap of 512 (4096 nodes), and reports the figure
//! (`optimize::choose_quadrature`). A rule stopped at the cap is reported as such, with the
//! error it reached: a short plan (0.1 s of the paper's robot) or n = 6 without gravity reach it.

use nalgebra::{DMatrix, SymmetricEigen};

/// Points per subinterval of the default rule.
pub(crate) const POINTS: usize = 8;
/// Subintervals of the default rule.
pub(crate) const SUBINTERVALS: usize = 16;
/// Most subintervals of a chosen rule: 4096 nodes, each a dual pass of the flat map per cost
/// evaluation. A rule that has not met its tolerance by then stops here, and says so.
pub(crate) const MAX_SUBINTERVALS: usize = 512;

/// Nodes (times, s) and weights (s) of a composite rule on [0, T].
#[derive(Debug, Clone, PartialEq)]
pub struct Quadrature {
    pub nodes: Vec<f64>,
    pub weights: Vec<f64>,
}

/// Gauss–Legendre nodes and weights on [−1, 1] by Golub–Welsch: the nodes are the eigenvalues of
/// the Jacobi matrix of the Legendre recurrence (off-diagonal k/√(4k² − 1)), each weight is 2
/// times the squared first component of its unit eigenvector. Sorted by node.
fn gauss_legendre(points: usize) -> (Vec<f64>, Vec<f64>) {
    let mut j = DMatrix::<f64>::zeros(points, points);
    for k in 1..points {
        let b = k as f64 / ((4 * k * k - 1) as f64).sqrt();
        j[(k, k - 1)] = b;
        j[(k - 1, k)] = b;
    }
    let eig = SymmetricEigen::new(j);
    let mut pairs: Vec<(f64, f64)> = (0..points)
        .map(|i| (eig.eigenvalues[i], 2.0 * eig.eigenvectors[(0, i)].powi(2)))
        .collect();
    pairs.sort_by(|a, b| a.0.total_cmp(&b.0));
    // the rule is symmetric: average each node with its mirror image to remove the eigensolver's
    // last-bit asymmetry
    let sym: Vec<(f64, f64)> = (0..points)
        .map(|i| {
            let m = pairs[points - 1 - i];
            (0.5 * (pairs[i].0 - m.0), 0.5 * (pairs[i].1 + m.1))
        })
        .collect();
    sym.into_iter().unzip()
}

impl Quadrature {
    /// `points`-point Gauss–Legendre on `subintervals` equal pieces of [0, `duration`].
    pub fn new(duration: f64, subintervals: usize, points: usize) -> Quadrature {
        let (x, w) = gauss_legendre(points);
        let h = duration / subintervals as f64;
        let mut nodes = Vec::with_capacity(subintervals * points);
        let mut weights = Vec::with_capacity(subintervals * points);
        for s in 0..subintervals {
            let mid = (s as f64 + 0.5) * h;
            for (xi, wi) in x.iter().zip(&w) {
                nodes.push(mid + 0.5 * h * xi);
                weights.push(0.5 * h * wi);
            }
        }
        Quadrature { nodes, weights }
    }

    /// The default rule on [0, `duration`].
    pub fn default_for(duration: f64) -> Quadrature {
        Quadrature::new(duration, SUBINTERVALS, POINTS)
    }

    /// Σ w_i f(t_i).
    pub fn integrate(&self, mut f: impl FnMut(f64) -> f64) -> f64 {
        self.nodes.iter().zip(&self.weights).map(|(&t, &w)| w * f(t)).sum()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;

    /// Exact for degree 2G − 1 per subinterval, and the known 3-point rule.
    #[test]
    fn exact_for_polynomials_up_to_degree_2g_minus_1() {
        let (x, w) = gauss_legendre(3);
        assert_relative_eq!(x[2], (0.6f64).sqrt(), epsilon = 1e-15);
        assert_relative_eq!(w[1], 8.0 / 9.0, epsilon = 1e-15);
        let q = Quadrature::new(2.5, 3, 8);
        for deg in 0..=15 {
            let exact = 2.5f64.powi(deg + 1) / (deg + 1) as f64;
            assert_relative_eq!(q.integrate(|t| t.powi(deg)), exact, max_relative = 1e-13);
        }
    }

    /// A smooth non-polynomial integrand: the default rule's error is at rounding level.
    #[test]
    fn default_rule_integrates_analytic_functions_to_rounding() {
        let q = Quadrature::default_for(10.0);
        let exact = (1.0 - (-10.0f64).exp()) + (10.0f64).sin();
        let got = q.integrate(|t| (-t).exp() + t.cos());
        assert_relative_eq!(got, exact, max_relative = 1e-13);
    }
}
