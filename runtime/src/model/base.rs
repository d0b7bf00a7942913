//! Kinematics of the actuated base (RR, RP, PR, PP): joints (q1, q2) <-> first passive joint (x0, y0), with rates.
//!
//! The controller and the planner work with the base point (x0, y0) and its derivatives; the
//! actuators need joint values. This module maps both ways, positions, velocities (Jacobian J)
//! and accelerations (J and its time derivative J'), and reports unreachable points and
//! kinematic singularities as errors instead of returning NaN.
//!
//! Kinds (the shoulder / slide frame sits at `origin`, (0, 0) by default):
//! - RR: p = a1 (cos q1, sin q1) + a2 (cos(q1+q2), sin(q1+q2)).
//! - RP: rotation q1, then a prismatic extension q2 along the arm: p = q2 (cos q1, sin q1).
//! - PR: an x slide q1 carrying a rotational link of length a: p = (q1 + a cos q2, a sin q2).
//! - PP: p = (q1, q2).
//!
//! Keeping joint angles continuous along a trajectory is the caller's job; [`Base::inverse_near`]
//! helps by choosing the 2π-representative (and, for RP, the sign) closest to a previous solution.

use crate::error::Result;
use crate::error::{InputError, MapError};
use crate::validate::{check_finite, check_output, field_positive};
use nalgebra::{Matrix2, Vector2};
use num_dual::DualNum;
use std::f64::consts::{PI, TAU};

/// Which of the two inverse-kinematics branches to use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Elbow {
    /// RR: q2 in [-π, 0] — elbow on the left of the shoulder→point line (counter-clockwise of it).
    /// PR: cos q2 <= 0 — the rotational link points towards -x.
    Left,
    /// RR: q2 in [0, π] — elbow on the right of the shoulder→point line, as a right arm seen
    /// from above; this is our reading of the paper's "right-arm" solution (Section 7).
    /// PR: cos q2 >= 0 — the rotational link points towards +x.
    Right,
}

/// The actuated joints' kind and geometry.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum BaseKind {
    /// Two revolute joints with link lengths a1 (shoulder→elbow) and a2 (elbow→first passive joint).
    RR { a1: f64, a2: f64, elbow: Elbow },
    /// Revolute q1, then prismatic q2 along the arm.
    RP,
    /// Prismatic x slide q1, then a revolute link of length a.
    PR { a: f64, elbow: Elbow },
    /// Two orthogonal prismatic joints (x, y).
    PP,
}

/// The actuated base: kind plus the position of its shoulder / slide origin.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Base {
    kind: BaseKind,
    origin: [f64; 2],
}

/// Rejects a matrix with a non-finite entry (overflowing products of huge joint values).
fn finite_mat(what: &'static str, m: Matrix2<f64>) -> Result<Matrix2<f64>> {
    check_output(what, m.as_slice()).map(|()| m)
}

/// Inverse kinematics must not return NaN or inf (squares of huge lengths, offsets past f64::MAX).
fn finite_joints(q: [f64; 2]) -> Result<[f64; 2]> {
    check_output("base inverse kinematics", &q).map(|()| q)
}

/// Relative threshold on |det J| / (|J col 1| |J col 2|) = |sin(angle between the columns)|
/// below which the Jacobian counts as singular: joint rates would exceed 1e10 x the Cartesian ones.
const SINGULAR_TOL: f64 = 1e-10;

fn finite2(what: &'static str, v: [f64; 2]) -> std::result::Result<(), InputError> {
    check_finite(what, &v)
}

/// The representative of angle `a` (mod 2π) closest to `reference`.
pub(crate) fn unwrap_near(a: f64, reference: f64) -> f64 {
    a + TAU * ((reference - a) / TAU).round()
}

/// A point or rate that must come out finite, back to the array form of the public API.
fn finite_out(what: &'static str, v: Vector2<f64>) -> Result<[f64; 2]> {
    check_output(what, v.as_slice()).map(|()| v.into())
}

impl Base {
    /// A base with its shoulder / slide origin at (0, 0).
    pub fn new(kind: BaseKind) -> std::result::Result<Self, InputError> {
        Self::with_origin(kind, [0.0, 0.0])
    }

    /// A base with its shoulder / slide origin at `origin`.
    pub fn with_origin(kind: BaseKind, origin: [f64; 2]) -> std::result::Result<Self, InputError> {
        match kind {
            BaseKind::RR { a1, a2, .. } => {
                field_positive("base.a1", a1)?;
                field_positive("base.a2", a2)?;
            }
            BaseKind::PR { a, .. } => {
                field_positive("base.a", a)?;
            }
            BaseKind::RP | BaseKind::PP => {}
        }
        finite2("base origin", origin)?;
        Ok(Base { kind, origin })
    }

    /// The base kind.
    pub fn kind(&self) -> BaseKind {
        self.kind
    }
    /// The shoulder / slide origin.
    pub fn origin(&self) -> [f64; 2] {
        self.origin
    }
    /// "RR", "RP", "PR" or "PP".
    pub fn kind_name(&self) -> &'static str {
        match self.kind {
            BaseKind::RR { .. } => "RR",
            BaseKind::RP => "RP",
            BaseKind::PR { .. } => "PR",
            BaseKind::PP => "PP",
        }
    }

    /// Base point (x0, y0) of joint values q.
    pub fn forward(&self, q: [f64; 2]) -> Result<[f64; 2]> {
        finite2("base joints q", q)?;
        finite_out("base forward kinematics", Vector2::from(self.forward_of(q)))
    }

    /// [`Base::forward`] in any scalar of the dual-number family, unchecked: the plan
    /// optimiser pushes dual numbers through it for exact gradients of the joint limits.
    fn forward_of<T: DualNum<f64> + Copy>(&self, q: [T; 2]) -> [T; 2] {
        let [o0, o1] = self.origin;
        match self.kind {
            BaseKind::RR { a1, a2, .. } => {
                let (s1, c1) = q[0].sin_cos();
                let (s12, c12) = (q[0] + q[1]).sin_cos();
                [c1 * a1 + c12 * a2 + o0, s1 * a1 + s12 * a2 + o1]
            }
            BaseKind::RP => {
                let (s1, c1) = q[0].sin_cos();
                [q[1] * c1 + o0, q[1] * s1 + o1]
            }
            BaseKind::PR { a, .. } => {
                let (s2, c2) = q[1].sin_cos();
                [q[0] + c2 * a + o0, s2 * a + o1]
            }
            BaseKind::PP => [q[0] + o0, q[1] + o1],
        }
    }

    /// Jacobian J = d(x0, y0)/d(q1, q2) = [[dx/dq1, dx/dq2], [dy/dq1, dy/dq2]].
    pub fn jacobian(&self, q: [f64; 2]) -> Result<Matrix2<f64>> {
        finite2("base joints q", q)?;
        finite_mat("base Jacobian", self.jacobian_raw(q))
    }

    fn jacobian_raw(&self, q: [f64; 2]) -> Matrix2<f64> {
        let [[a, b], [c, d]] = self.jacobian_of(q);
        // Matrix2::new takes its entries row by row.
        Matrix2::new(a, b, c, d)
    }

    /// Jᵀ f in any dual-number scalar: the joint torques that balance the force f at the base
    /// point (the optimiser's torque constraints and cost).
    pub fn transpose_jacobian_times<T: DualNum<f64> + Copy>(&self, q: [T; 2], f: [T; 2]) -> [T; 2] {
        let [[a, b], [c, d]] = self.jacobian_of(q);
        [a * f[0] + c * f[1], b * f[0] + d * f[1]]
    }

    /// The Jacobian's rows [[dx/dq1, dx/dq2], [dy/dq1, dy/dq2]] in any dual-number scalar.
    fn jacobian_of<T: DualNum<f64> + Copy>(&self, q: [T; 2]) -> [[T; 2]; 2] {
        let (zero, one) = (T::from(0.0), T::from(1.0));
        match self.kind {
            BaseKind::RR { a1, a2, .. } => {
                let (s1, c1) = q[0].sin_cos();
                let (s12, c12) = (q[0] + q[1]).sin_cos();
                [[-s1 * a1 - s12 * a2, -s12 * a2], [c1 * a1 + c12 * a2, c12 * a2]]
            }
            BaseKind::RP => {
                let (s1, c1) = q[0].sin_cos();
                [[-q[1] * s1, c1], [q[1] * c1, s1]]
            }
            BaseKind::PR { a, .. } => {
                let (s2, c2) = q[1].sin_cos();
                [[one, -s2 * a], [zero, c2 * a]]
            }
            BaseKind::PP => [[one, zero], [zero, one]],
        }
    }

    /// Time derivative J' of the Jacobian along joint velocity qd.
    pub fn jacobian_dot(&self, q: [f64; 2], qd: [f64; 2]) -> Result<Matrix2<f64>> {
        finite2("base joints q", q)?;
        finite2("base joint rates qd", qd)?;
        let [[a, b], [c, d]] = self.jacobian_dot_of(q, qd);
        finite_mat("base Jacobian derivative", Matrix2::new(a, b, c, d))
    }

    /// [`Base::jacobian_dot`]'s rows in any dual-number scalar, unchecked.
    fn jacobian_dot_of<T: DualNum<f64> + Copy>(&self, q: [T; 2], qd: [T; 2]) -> [[T; 2]; 2] {
        let zero = T::from(0.0);
        match self.kind {
            BaseKind::RR { a1, a2, .. } => {
                let (s1, c1) = q[0].sin_cos();
                let (s12, c12) = (q[0] + q[1]).sin_cos();
                let w12 = qd[0] + qd[1];
                [
                    [-c1 * a1 * qd[0] - c12 * a2 * w12, -c12 * a2 * w12],
                    [-s1 * a1 * qd[0] - s12 * a2 * w12, -s12 * a2 * w12],
                ]
            }
            BaseKind::RP => {
                let (s1, c1) = q[0].sin_cos();
                [
                    [-qd[1] * s1 - q[1] * c1 * qd[0], -s1 * qd[0]],
                    [qd[1] * c1 - q[1] * s1 * qd[0], c1 * qd[0]],
                ]
            }
            BaseKind::PR { a, .. } => {
                let (s2, c2) = q[1].sin_cos();
                [[zero, -c2 * a * qd[1]], [zero, -s2 * a * qd[1]]]
            }
            BaseKind::PP => [[zero; 2]; 2],
        }
    }

    /// Base velocity (xd0, yd0) = J(q) qd.
    pub fn forward_velocity(&self, q: [f64; 2], qd: [f64; 2]) -> Result<[f64; 2]> {
        finite2("base joint rates qd", qd)?;
        finite_out("base forward velocity", self.jacobian(q)? * Vector2::from(qd))
    }

    /// Base acceleration (xdd0, ydd0) = J(q) qdd + J'(q, qd) qd.
    pub fn forward_acceleration(&self, q: [f64; 2], qd: [f64; 2], qdd: [f64; 2]) -> Result<[f64; 2]> {
        finite2("base joint accelerations qdd", qdd)?;
        let acc = self.jacobian(q)? * Vector2::from(qdd) + self.jacobian_dot(q, qd)? * Vector2::from(qd);
        finite_out("base forward acceleration", acc)
    }

    /// Solves J(q) x = v, or reports the kinematic singularity.
    fn solve_jacobian(&self, q: [f64; 2], v: Vector2<f64>) -> Result<[f64; 2]> {
        let j = self.jacobian(q)?;
        let det = self.regular_det(q, &j)?;
        // Cramer's rule with the determinant just checked: adj(J) v / det.
        let adj = Matrix2::new(j[(1, 1)], -j[(0, 1)], -j[(1, 0)], j[(0, 0)]);
        finite_out("base inverse differential kinematics", adj * v / det)
    }

    /// det J(q), or the kinematic singularity error when J is singular relative to its columns.
    fn regular_det(&self, q: [f64; 2], j: &Matrix2<f64>) -> Result<f64> {
        let det = j.determinant();
        // Column norms with hypot, which does not overflow where the squares would.
        let c1 = j[(0, 0)].hypot(j[(1, 0)]);
        let c2 = j[(0, 1)].hypot(j[(1, 1)]);
        if !(det.abs() > SINGULAR_TOL * c1 * c2) {
            let hint = match self.kind {
                BaseKind::RR { .. } => format!(
                    "the arm is stretched or folded (q2 = {:.6} rad, sin q2 ~ 0); keep the base point strictly inside the reachable annulus",
                    q[1]
                ),
                BaseKind::RP => format!("the prismatic extension q2 = {:.3e} is at the rotation axis; keep the base point away from the origin", q[1]),
                BaseKind::PR { .. } => format!(
                    "the rotational link is vertical (q2 = {:.6} rad, cos q2 ~ 0); keep |y0| strictly below the link length",
                    q[1]
                ),
                BaseKind::PP => "unexpected".into(),
            };
            return Err(MapError::KinematicSingularity {
                kind: self.kind_name(),
                det,
                hint,
            }
            .into());
        }
        Ok(det)
    }

    /// Joint rates and accelerations [q̇, q̈] along a base-point jet (p, ṗ, p̈) in any dual-number
    /// scalar, with the derivative parts exact: the plan optimiser's joint limits and their
    /// gradients. q is the configured branch's inverse at the real part, lifted by one Newton
    /// step q + J⁻¹ (p − forward(q)); the step's real part is of rounding size, and its
    /// derivative part is J⁻¹ times p's, exact because a dual number's derivative part enters
    /// linearly. Unreachable points and singular Jacobians are errors, as in [`Base::inverse_jet`].
    pub fn joint_rates_of<T: DualNum<f64> + Copy>(&self, p: [T; 2], pd: [T; 2], pdd: [T; 2]) -> Result<[[T; 2]; 2]> {
        self.joints_of(p, pd, pdd).map(|[_, qd, qdd]| [qd, qdd])
    }

    /// [`Base::joint_rates_of`] with the joints themselves first: [q, q̇, q̈], q's derivative part
    /// exact too (the optimiser's joint ranges).
    pub fn joints_of<T: DualNum<f64> + Copy>(&self, p: [T; 2], pd: [T; 2], pdd: [T; 2]) -> Result<[[T; 2]; 3]> {
        let re = |v: [T; 2]| [v[0].re(), v[1].re()];
        let q0 = self.inverse(re(p))?;
        let solve = |q: [T; 2], v: [T; 2]| -> Result<[T; 2]> {
            let [[a, b], [c, d]] = self.jacobian_of(q);
            self.regular_det(re(q), &Matrix2::new(a.re(), b.re(), c.re(), d.re()))?;
            let det = a * d - b * c;
            Ok([(d * v[0] - b * v[1]) / det, (a * v[1] - c * v[0]) / det])
        };
        let q = q0.map(T::from);
        let f = self.forward_of(q);
        let step = solve(q, [p[0] - f[0], p[1] - f[1]])?;
        let q = [q[0] + step[0], q[1] + step[1]];
        let qd = solve(q, pd)?;
        let jd = self.jacobian_dot_of(q, qd);
        let b = [
            pdd[0] - (jd[0][0] * qd[0] + jd[0][1] * qd[1]),
            pdd[1] - (jd[1][0] * qd[0] + jd[1][1] * qd[1]),
        ];
        let qdd = solve(q, b)?;
        let out = [q, qd, qdd];
        check_output("base joint rates", &out.map(re).concat())?;
        Ok(out)
    }

    /// Joint rates qd with J(q) qd = pd.
    pub fn inverse_velocity(&self, q: [f64; 2], pd: [f64; 2]) -> Result<[f64; 2]> {
        finite2("base velocity", pd)?;
        self.solve_jacobian(q, Vector2::from(pd))
    }

    /// Joint accelerations qdd with J(q) qdd + J'(q, qd) qd = pdd.
    pub fn inverse_acceleration(&self, q: [f64; 2], qd: [f64; 2], pdd: [f64; 2]) -> Result<[f64; 2]> {
        finite2("base acceleration", pdd)?;
        let b = self.jacobian_dot(q, qd)? * Vector2::from(qd);
        self.solve_jacobian(q, Vector2::from(pdd) - b)
    }

    /// Joint values placing the first passive joint at p, on the configured branch. Angles are
    /// returned in (-π, π]; see [`Base::inverse_near`] for continuity along a path.
    pub fn inverse(&self, p: [f64; 2]) -> Result<[f64; 2]> {
        finite_joints(self.inverse_impl(p, None)?)
    }

    /// Like [`Base::inverse`], but revolute coordinates are shifted by multiples of 2π to lie
    /// closest to `q_prev`; at RR / RP points where q1 is undefined (the base point on the
    /// shoulder axis) q1 is taken from `q_prev`; for RP the sign of the extension q2 is chosen
    /// so that q1 moves least (so a path through the axis does not flip q1 by π).
    pub fn inverse_near(&self, p: [f64; 2], q_prev: [f64; 2]) -> Result<[f64; 2]> {
        finite2("previous base joints", q_prev)?;
        finite_joints(self.inverse_impl(p, Some(q_prev))?)
    }

    fn inverse_impl(&self, p: [f64; 2], prev: Option<[f64; 2]>) -> Result<[f64; 2]> {
        finite2("base point", p)?;
        let x = p[0] - self.origin[0];
        let y = p[1] - self.origin[1];
        let unreachable = |reason: String| {
            MapError::Unreachable {
                x: p[0],
                y: p[1],
                reason,
            }
            .into()
        };
        match self.kind {
            BaseKind::RR { a1, a2, elbow } => {
                let r = x.hypot(y);
                let (r_min, r_max) = ((a1 - a2).abs(), a1 + a2);
                // A relative slack of a few ulps so points computed by forward() on the boundary invert.
                let slack = 1e-12 * r_max;
                if r > r_max + slack || r < r_min - slack {
                    return Err(unreachable(format!(
                        "its distance r = {r} from the RR shoulder at ({}, {}) is outside the reachable annulus \
                         |a1 - a2| = {r_min} <= r <= a1 + a2 = {r_max}",
                        self.origin[0], self.origin[1]
                    )));
                }
                // cos q2 from the law of cosines; sin q2 from the factored form
                // 1 - c^2 = (r_max^2 - r^2)(r^2 - r_min^2) / (2 a1 a2)^2, accurate near the boundary.
                let r2 = r * r;
                let c2 = ((r2 - a1 * a1 - a2 * a2) / (2.0 * a1 * a2)).clamp(-1.0, 1.0);
                let prod = ((r_max * r_max - r2).max(0.0)) * ((r2 - r_min * r_min).max(0.0));
                let s2_abs = (prod.sqrt() / (2.0 * a1 * a2)).min(1.0);
                let s2 = match elbow {
                    Elbow::Right => s2_abs,
                    Elbow::Left => -s2_abs,
                };
                let q2 = s2.atan2(c2);
                let q1 = if r == 0.0 {
                    // a1 == a2 and the base point on the shoulder: any q1 works.
                    prev.map_or(0.0, |q| q[0])
                } else {
                    y.atan2(x) - (a2 * s2).atan2(a1 + a2 * c2)
                };
                Ok(match prev {
                    Some(qp) => [unwrap_near(q1, qp[0]), unwrap_near(q2, qp[1])],
                    None => [wrap_pi(q1), q2],
                })
            }
            BaseKind::RP => {
                let r = x.hypot(y);
                match prev {
                    None => Ok([if r == 0.0 { 0.0 } else { y.atan2(x) }, r]),
                    Some(qp) => {
                        if r == 0.0 {
                            return Ok([qp[0], 0.0]);
                        }
                        let phi = unwrap_near(y.atan2(x), qp[0]);
                        let phi_neg = unwrap_near(phi + PI, qp[0]);
                        let (da, db) = ((phi - qp[0]).abs(), (phi_neg - qp[0]).abs());
                        // Tie (exactly π/2 either way): keep the sign of the previous extension.
                        if da < db || (da == db && qp[1] >= 0.0) {
                            Ok([phi, r])
                        } else {
                            Ok([phi_neg, -r])
                        }
                    }
                }
            }
            BaseKind::PR { a, elbow } => {
                let slack = 1e-12 * a;
                if y.abs() > a + slack {
                    return Err(unreachable(format!(
                        "its height |y0 - {}| = {} above the PR slide exceeds the rotational link length a = {a}",
                        self.origin[1],
                        y.abs()
                    )));
                }
                let s2 = (y / a).clamp(-1.0, 1.0);
                let c2_abs = ((1.0 - s2) * (1.0 + s2)).max(0.0).sqrt();
                let c2 = match elbow {
                    Elbow::Right => c2_abs,
                    Elbow::Left => -c2_abs,
                };
                let q2 = s2.atan2(c2);
                let q1 = x - a * c2;
                Ok([q1, prev.map_or(q2, |qp| unwrap_near(q2, qp[1]))])
            }
            BaseKind::PP => Ok([x, y]),
        }
    }

    /// Joint position, velocity and acceleration for a base-point jet (p, pd, pdd), the
    /// position continuous with `q_prev` when given.
    pub fn inverse_jet(
        &self,
        p: [f64; 2],
        pd: [f64; 2],
        pdd: [f64; 2],
        q_prev: Option<[f64; 2]>,
    ) -> Result<[[f64; 2]; 3]> {
        let q = match q_prev {
            Some(qp) => self.inverse_near(p, qp)?,
            None => self.inverse(p)?,
        };
        let qd = self.inverse_velocity(q, pd)?;
        let qdd = self.inverse_acceleration(q, qd, pdd)?;
        Ok([q, qd, qdd])
    }
}

/// Wraps an angle into (-π, π].
fn wrap_pi(a: f64) -> f64 {
    let w = a - TAU * (a / TAU).round();
    if w <= -PI {
        w + TAU
    } else {
        w
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::XynrError;
    // Tolerances: `close` was |a - b| <= tol (1 + |b|) per component; epsilon = max_relative =
    // tol is the same bound up to a factor of at most 2 (tighter), met by every case.
    use approx::{assert_abs_diff_eq, assert_relative_eq};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn all_bases() -> Vec<Base> {
        vec![
            Base::new(BaseKind::RR {
                a1: 3.5,
                a2: 2.5,
                elbow: Elbow::Right,
            })
            .unwrap(),
            Base::new(BaseKind::RR {
                a1: 3.5,
                a2: 2.5,
                elbow: Elbow::Left,
            })
            .unwrap(),
            Base::with_origin(
                BaseKind::RR {
                    a1: 1.0,
                    a2: 1.5,
                    elbow: Elbow::Right,
                },
                [0.5, -0.2],
            )
            .unwrap(),
            Base::new(BaseKind::RP).unwrap(),
            Base::new(BaseKind::PR {
                a: 1.2,
                elbow: Elbow::Right,
            })
            .unwrap(),
            Base::with_origin(
                BaseKind::PR {
                    a: 1.2,
                    elbow: Elbow::Left,
                },
                [1.0, 2.0],
            )
            .unwrap(),
            Base::new(BaseKind::PP).unwrap(),
        ]
    }

    /// A random point the base can reach, away from its singular set.
    fn random_reachable(base: &Base, rng: &mut ChaCha8Rng) -> [f64; 2] {
        let o = base.origin();
        match base.kind() {
            BaseKind::RR { a1, a2, .. } => {
                let (lo, hi) = ((a1 - a2).abs(), a1 + a2);
                let r = rng.gen_range(lo + 0.05 * (hi - lo)..hi - 0.05 * (hi - lo));
                let phi = rng.gen_range(-PI..PI);
                [o[0] + r * phi.cos(), o[1] + r * phi.sin()]
            }
            BaseKind::RP => {
                let r = rng.gen_range(0.2..5.0);
                let phi = rng.gen_range(-PI..PI);
                [o[0] + r * phi.cos(), o[1] + r * phi.sin()]
            }
            BaseKind::PR { a, .. } => [o[0] + rng.gen_range(-3.0..3.0), o[1] + a * rng.gen_range(-0.95..0.95)],
            BaseKind::PP => [rng.gen_range(-3.0..3.0), rng.gen_range(-3.0..3.0)],
        }
    }

    #[test]
    fn position_velocity_acceleration_round_trips() {
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for base in all_bases() {
            for _ in 0..200 {
                let p = random_reachable(&base, &mut rng);
                let q = base.inverse(p).unwrap();
                assert_relative_eq!(
                    &base.forward(q).unwrap()[..],
                    &p[..],
                    epsilon = 1e-12,
                    max_relative = 1e-12
                );
                let pd = [rng.gen_range(-2.0..2.0), rng.gen_range(-2.0..2.0)];
                let pdd = [rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0)];
                let qd = base.inverse_velocity(q, pd).unwrap();
                assert_relative_eq!(
                    &base.forward_velocity(q, qd).unwrap()[..],
                    &pd[..],
                    epsilon = 1e-10,
                    max_relative = 1e-10
                );
                let qdd = base.inverse_acceleration(q, qd, pdd).unwrap();
                assert_relative_eq!(
                    &base.forward_acceleration(q, qd, qdd).unwrap()[..],
                    &pdd[..],
                    epsilon = 1e-10,
                    max_relative = 1e-10
                );
                // And the other way: joint jet -> Cartesian jet -> joint jet.
                let [q2, qd2, qdd2] = base.inverse_jet(p, pd, pdd, Some(q)).unwrap();
                assert_relative_eq!(&q2[..], &q[..], epsilon = 1e-12, max_relative = 1e-12);
                assert_relative_eq!(&qd2[..], &qd[..], epsilon = 1e-10, max_relative = 1e-10);
                assert_relative_eq!(&qdd2[..], &qdd[..], epsilon = 1e-10, max_relative = 1e-10);
            }
        }
    }

    /// J and J' against central finite differences of forward() along a smooth joint path.
    #[test]
    fn jacobian_and_its_derivative_match_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        for base in all_bases() {
            for _ in 0..20 {
                let q0 = [rng.gen_range(-2.0..2.0), rng.gen_range(0.3..2.5)];
                let v = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
                let w = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
                // q(t) = q0 + v t + w t^2 / 2.
                let path = |t: f64| {
                    [
                        q0[0] + v[0] * t + 0.5 * w[0] * t * t,
                        q0[1] + v[1] * t + 0.5 * w[1] * t * t,
                    ]
                };
                let h = 1e-4;
                let (pm, p0, pp) = (
                    base.forward(path(-h)).unwrap(),
                    base.forward(q0).unwrap(),
                    base.forward(path(h)).unwrap(),
                );
                let vel_fd = [(pp[0] - pm[0]) / (2.0 * h), (pp[1] - pm[1]) / (2.0 * h)];
                let acc_fd = [
                    (pp[0] - 2.0 * p0[0] + pm[0]) / (h * h),
                    (pp[1] - 2.0 * p0[1] + pm[1]) / (h * h),
                ];
                assert_relative_eq!(
                    &base.forward_velocity(q0, v).unwrap()[..],
                    &vel_fd[..],
                    epsilon = 1e-7,
                    max_relative = 1e-7
                );
                assert_relative_eq!(
                    &base.forward_acceleration(q0, v, w).unwrap()[..],
                    &acc_fd[..],
                    epsilon = 1e-5,
                    max_relative = 1e-5
                );
            }
        }
    }

    /// The dual-number joint rates equal inverse_jet's in f64, and their derivative parts along
    /// a direction of the base-point jet equal central differences of inverse_jet.
    #[test]
    fn dual_joint_rates_match_inverse_jet_and_central_differences() {
        use num_dual::Dual64;
        let mut rng = ChaCha8Rng::seed_from_u64(9);
        for base in all_bases() {
            for _ in 0..20 {
                let p = random_reachable(&base, &mut rng);
                let r = |rng: &mut ChaCha8Rng| [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
                let (pd, pdd) = (r(&mut rng), r(&mut rng));
                let dir: [[f64; 2]; 3] = [r(&mut rng), r(&mut rng), r(&mut rng)];
                let [_, qd, qdd] = base.inverse_jet(p, pd, pdd, None).unwrap();
                let [qd2, qdd2] = base.joint_rates_of(p, pd, pdd).unwrap();
                assert_relative_eq!(&qd2[..], &qd[..], epsilon = 1e-12, max_relative = 1e-12);
                assert_relative_eq!(&qdd2[..], &qdd[..], epsilon = 1e-12, max_relative = 1e-12);
                let dual = |v: [f64; 2], d: [f64; 2]| [Dual64::new(v[0], d[0]), Dual64::new(v[1], d[1])];
                let [dqd, dqdd] = base
                    .joint_rates_of(dual(p, dir[0]), dual(pd, dir[1]), dual(pdd, dir[2]))
                    .unwrap();
                let h = 1e-6;
                let at = |s: f64| {
                    let m = |v: [f64; 2], d: [f64; 2]| [v[0] + s * d[0], v[1] + s * d[1]];
                    base.inverse_jet(m(p, dir[0]), m(pd, dir[1]), m(pdd, dir[2]), None)
                        .unwrap()
                };
                let (up, dn) = (at(h), at(-h));
                for k in 0..2 {
                    let fd = [(up[1][k] - dn[1][k]) / (2.0 * h), (up[2][k] - dn[2][k]) / (2.0 * h)];
                    assert_relative_eq!(dqd[k].eps, fd[0], epsilon = 1e-6, max_relative = 1e-6);
                    assert_relative_eq!(dqdd[k].eps, fd[1], epsilon = 1e-6, max_relative = 1e-6);
                }
            }
        }
    }

    #[test]
    fn right_arm_rr_has_positive_elbow_angle() {
        let right = Base::new(BaseKind::RR {
            a1: 3.5,
            a2: 2.5,
            elbow: Elbow::Right,
        })
        .unwrap();
        let left = Base::new(BaseKind::RR {
            a1: 3.5,
            a2: 2.5,
            elbow: Elbow::Left,
        })
        .unwrap();
        let p = [1.0, 1.0];
        let qr = right.inverse(p).unwrap();
        let ql = left.inverse(p).unwrap();
        assert!(qr[1] > 0.0 && ql[1] < 0.0);
        assert_relative_eq!(qr[1], -ql[1], epsilon = 1e-12, max_relative = 0.0);
        // Right arm: the elbow lies clockwise of the shoulder->point direction.
        let elbow = [3.5 * qr[0].cos(), 3.5 * qr[0].sin()];
        assert!(p[0] * elbow[1] - p[1] * elbow[0] < 0.0);
    }

    #[test]
    fn unreachable_points_give_clear_errors() {
        let rr = Base::new(BaseKind::RR {
            a1: 3.5,
            a2: 2.5,
            elbow: Elbow::Right,
        })
        .unwrap();
        for p in [[7.0, 0.0], [0.5, 0.0]] {
            match rr.inverse(p) {
                Err(e @ XynrError::Map(MapError::Unreachable { .. })) => {
                    let msg = e.to_string();
                    assert!(
                        msg.contains("annulus") && msg.contains("r = ") && msg.contains("6"),
                        "{msg}"
                    );
                }
                other => panic!("expected Unreachable, got {other:?}"),
            }
        }
        let pr = Base::new(BaseKind::PR {
            a: 1.0,
            elbow: Elbow::Right,
        })
        .unwrap();
        assert!(matches!(
            pr.inverse([0.0, 1.5]),
            Err(XynrError::Map(MapError::Unreachable { .. }))
        ));
        // Boundary points invert; their Jacobian is singular and says so.
        let q = rr.inverse([6.0, 0.0]).unwrap();
        assert_relative_eq!(
            &rr.forward(q).unwrap()[..],
            &[6.0, 0.0][..],
            epsilon = 1e-12,
            max_relative = 1e-12
        );
        assert!(matches!(
            rr.inverse_velocity(q, [0.0, 1.0]),
            Err(XynrError::Map(MapError::KinematicSingularity { .. }))
        ));
        let rp = Base::new(BaseKind::RP).unwrap();
        assert!(matches!(
            rp.inverse_velocity([0.3, 0.0], [1.0, 0.0]),
            Err(XynrError::Map(MapError::KinematicSingularity { .. }))
        ));
        assert!(matches!(
            pr.inverse_velocity([0.0, PI / 2.0], [1.0, 0.0]),
            Err(XynrError::Map(MapError::KinematicSingularity { .. }))
        ));
        // Non-finite input and bad geometry.
        assert!(rr.inverse([f64::NAN, 0.0]).is_err());
        assert!(rr.forward([f64::INFINITY, 0.0]).is_err());
        assert!(Base::new(BaseKind::RR {
            a1: -1.0,
            a2: 1.0,
            elbow: Elbow::Left
        })
        .is_err());
        assert!(Base::new(BaseKind::PR {
            a: 0.0,
            elbow: Elbow::Left
        })
        .is_err());
        // Huge finite values do not panic.
        let _ = rp.inverse_velocity([0.0, 1e-300], [1e300, 1e300]);
        let _ = rr.inverse([1e308, 1e308]);
    }

    /// Following a circle twice around the RR shoulder keeps q1 continuous (it winds by 4π).
    #[test]
    fn inverse_near_keeps_angles_continuous() {
        let rr = Base::new(BaseKind::RR {
            a1: 3.5,
            a2: 2.5,
            elbow: Elbow::Right,
        })
        .unwrap();
        let mut q = rr.inverse([3.0, 0.0]).unwrap();
        let q_start = q;
        let steps = 400;
        for k in 1..=steps {
            let phi = 4.0 * PI * k as f64 / steps as f64;
            let next = rr.inverse_near([3.0 * phi.cos(), 3.0 * phi.sin()], q).unwrap();
            assert_abs_diff_eq!(&next[..], &q[..], epsilon = 0.1);
            q = next;
        }
        assert_relative_eq!(q[0], q_start[0] + 4.0 * PI, epsilon = 1e-9, max_relative = 0.0);
        // RP straight through the origin: q1 stays put and the extension changes sign.
        let rp = Base::new(BaseKind::RP).unwrap();
        let mut q = rp.inverse([1.0, 1.0]).unwrap();
        for k in 1..=20 {
            let s = 1.0 - 0.1 * k as f64;
            let next = rp.inverse_near([s, s], q).unwrap();
            assert_relative_eq!(next[0], PI / 4.0, epsilon = 1e-12, max_relative = 0.0);
            assert_relative_eq!(next[1], s * 2f64.sqrt(), epsilon = 1e-12, max_relative = 0.0);
            q = next;
        }
        // PR continuity in q2 across the wrap.
        let pr = Base::new(BaseKind::PR {
            a: 1.0,
            elbow: Elbow::Left,
        })
        .unwrap();
        let q = pr.inverse_near([0.0, -0.1], [0.0, 3.0 * PI]).unwrap();
        assert_abs_diff_eq!(q[1], 3.0 * PI, epsilon = 0.2);
        assert_relative_eq!(
            &pr.forward(q).unwrap()[..],
            &[0.0, -0.1][..],
            epsilon = 1e-12,
            max_relative = 1e-12
        );
    }
}
