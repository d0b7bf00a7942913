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

    /// `points`-point Gauss–Legendre on each piece [a, b] of `pieces` (consecutive pieces
    /// covering the interval, in order).
    pub fn on_pieces(pieces: &[(f64, f64)], points: usize) -> Quadrature {
        let (x, w) = gauss_legendre(points);
        let mut nodes = Vec::with_capacity(pieces.len() * points);
        let mut weights = Vec::with_capacity(pieces.len() * points);
        for &(a, b) in pieces {
            let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
            for (xi, wi) in x.iter().zip(&w) {
                nodes.push(mid + half * xi);
                weights.push(half * wi);
            }
        }
        Quadrature { nodes, weights }
    }

    /// An adaptive composite rule for ∫₀^duration f: from `SUBINTERVALS` equal pieces, each
    /// piece's `points`-point value is compared with the sum over its two halves, and the pieces
    /// with the largest differences are halved until the differences sum to at most `tol` of
    /// the integral, or the rule has `MAX_SUBINTERVALS` pieces. Only the pieces where the
    /// integrand is hard are split: a sharp peak costs nodes near it, not over the whole
    /// interval as with [`Quadrature::new`]'s equal pieces. Returns the rule of the pieces (the
    /// coarser of each compared pair) and its estimated relative error, the differences' sum
    /// over the integral: the halves' rule is the reference, so the figure bounds the returned
    /// rule's error. `f` may fail; its first error is returned.
    pub fn adaptive<E>(
        duration: f64,
        points: usize,
        tol: f64,
        mut f: impl FnMut(f64) -> std::result::Result<f64, E>,
    ) -> std::result::Result<(Quadrature, f64), E> {
        let (x, w) = gauss_legendre(points);
        // a piece: its ends, its own rule's value (`whole`, computed when not given) and its two
        // halves' values
        let mut piece = |a: f64, b: f64, whole: Option<f64>| -> std::result::Result<Piece, E> {
            let mut rule = |a: f64, b: f64| -> std::result::Result<f64, E> {
                let (mid, half) = (0.5 * (a + b), 0.5 * (b - a));
                let mut sum = 0.0;
                for (xi, wi) in x.iter().zip(&w) {
                    sum += half * wi * f(mid + half * xi)?;
                }
                Ok(sum)
            };
            let m = 0.5 * (a + b);
            Ok(Piece {
                a,
                b,
                whole: match whole {
                    Some(v) => v,
                    None => rule(a, b)?,
                },
                halves: [rule(a, m)?, rule(m, b)?],
            })
        };
        let h = duration / SUBINTERVALS as f64;
        let mut pieces = Vec::with_capacity(SUBINTERVALS);
        for i in 0..SUBINTERVALS {
            let b = if i + 1 == SUBINTERVALS {
                duration
            } else {
                (i + 1) as f64 * h
            };
            pieces.push(piece(i as f64 * h, b, None)?);
        }
        loop {
            let total: f64 = pieces.iter().map(|p| p.halves[0] + p.halves[1]).sum();
            let error: f64 = pieces.iter().map(Piece::error).sum();
            let rel = if total == 0.0 { 0.0 } else { error / total.abs() };
            if rel <= tol || pieces.len() >= MAX_SUBINTERVALS || !rel.is_finite() {
                let ends: Vec<(f64, f64)> = pieces.iter().map(|p| (p.a, p.b)).collect();
                return Ok((Quadrature::on_pieces(&ends, points), rel));
            }
            // halve the pieces of largest error until the rest sum to half the tolerance (a
            // halved piece's error falls by about 2^(2G)), within the cap
            let mut order: Vec<usize> = (0..pieces.len()).collect();
            order.sort_by(|&i, &j| pieces[j].error().total_cmp(&pieces[i].error()).then(i.cmp(&j)));
            let (mut rest, room) = (error, MAX_SUBINTERVALS - pieces.len());
            let mut split = vec![false; pieces.len()];
            for &i in order.iter().take(room) {
                if rest <= 0.5 * tol * total.abs() {
                    break;
                }
                rest -= pieces[i].error();
                split[i] = true;
            }
            let mut next = Vec::with_capacity(pieces.len() + room);
            for (p, s) in pieces.into_iter().zip(split) {
                if s {
                    let m = 0.5 * (p.a + p.b);
                    next.push(piece(p.a, m, Some(p.halves[0]))?);
                    next.push(piece(m, p.b, Some(p.halves[1]))?);
                } else {
                    next.push(p);
                }
            }
            pieces = next;
        }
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

/// A piece of an adaptive rule: [a, b], its rule's value and its two halves' values.
struct Piece {
    a: f64,
    b: f64,
    whole: f64,
    halves: [f64; 2],
}

impl Piece {
    /// The difference between the piece's rule and its halves': the estimated error.
    fn error(&self) -> f64 {
        (self.whole - self.halves[0] - self.halves[1]).abs()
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

    /// The adaptive rule integrates known functions to its tolerance: a smooth one with the
    /// 16 starting pieces alone, and a sharp peak (a Lorentzian of width 1e-3 at an irrational
    /// point, ∫ = atan terms) to 1e-9 with far fewer nodes than equal pieces need, which stop
    /// at the cap short of it; its error estimate bounds the true error.
    #[test]
    fn adaptive_rule_meets_its_tolerance_where_the_integrand_is_hard() {
        let smooth = |t: f64| Ok::<f64, ()>((-t).exp() + t.cos());
        let (q, err) = Quadrature::adaptive(10.0, POINTS, 1e-9, smooth).unwrap();
        assert_eq!(q.nodes.len(), SUBINTERVALS * POINTS);
        assert!(err <= 1e-9);
        let exact = (1.0 - (-10.0f64).exp()) + (10.0f64).sin();
        assert_relative_eq!(q.integrate(|t| smooth(t).unwrap()), exact, max_relative = 1e-13);

        let (t0, eps) = (std::f64::consts::PI, 1e-3);
        let peak = |t: f64| 1.0 / ((t - t0).powi(2) + eps * eps);
        let exact = (((10.0 - t0) / eps).atan() + (t0 / eps).atan()) / eps;
        let (q, err) = Quadrature::adaptive(10.0, POINTS, 1e-9, |t| Ok::<f64, ()>(peak(t))).unwrap();
        let got = q.integrate(peak);
        assert!(err <= 1e-9, "estimated {err:e}");
        assert!(((got - exact) / exact).abs() <= 1e-9, "{got} vs {exact}");
        assert!(
            ((got - exact) / exact).abs() <= err.max(1e-15) * 10.0,
            "the estimate {err:e} must bound the error"
        );
        assert!(q.nodes.len() < 1000, "{} nodes", q.nodes.len());
        let uniform = Quadrature::new(10.0, MAX_SUBINTERVALS, POINTS);
        let e_uniform = ((uniform.integrate(peak) - exact) / exact).abs();
        assert!(e_uniform > 1e-9, "equal pieces at the cap: {e_uniform:e}");
        // the weights sum to the interval and the nodes are inside it, in order
        assert_relative_eq!(q.weights.iter().sum::<f64>(), 10.0, max_relative = 1e-14);
        assert!(q.nodes.windows(2).all(|w| w[0] < w[1]) && q.nodes[0] > 0.0 && q.nodes[q.nodes.len() - 1] < 10.0);
    }

    /// A rule that reaches the cap stops there with its estimate above the tolerance; an
    /// integrand's error is passed on; equal pieces from `on_pieces` are `new`'s rule.
    #[test]
    fn adaptive_rule_stops_at_the_cap_and_passes_errors_on() {
        let (q, err) =
            Quadrature::adaptive(1.0, POINTS, 1e-9, |t| Ok::<f64, ()>(1.0 + (3000.0 * t).sin().powi(2))).unwrap();
        assert_eq!(q.nodes.len(), MAX_SUBINTERVALS * POINTS);
        assert!(err > 1e-9 && err.is_finite(), "{err:e}");
        let failing = Quadrature::adaptive(1.0, POINTS, 1e-9, |t| if t > 0.5 { Err("beyond") } else { Ok(t) });
        assert_eq!(failing.unwrap_err(), "beyond");
        let pieces: Vec<(f64, f64)> = (0..4).map(|i| (i as f64 * 0.5, (i + 1) as f64 * 0.5)).collect();
        let (a, b) = (Quadrature::on_pieces(&pieces, POINTS), Quadrature::new(2.0, 4, POINTS));
        for (x, y) in a.nodes.iter().zip(&b.nodes).chain(a.weights.iter().zip(&b.weights)) {
            assert_relative_eq!(x, y, max_relative = 1e-15);
        }
    }
}
