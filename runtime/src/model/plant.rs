//! The independent plant of the passive chain: the paper's Lagrangian Eq. (10) with the mass matrix of Eq. (7), for simulation.
//!
//! This module is deliberately the "ground truth" against which the flat maps and the
//! controller are checked, so it is built only from the raw physical data (m_k, d_k, I_k, the
//! joint spacings l_k and g0). It never uses Eq. (14), lambda_ij or any LRAP identity, and it
//! does not assume the centre-of-percussion hinge: Eq. (10) holds for any chain, so a plant
//! that relied on the hinge could not expose a controller that silently relies on it too.
//!
//! The terms of Eq. (10) are assembled by [`crate::model::eq10::Eq10::assemble`] (shared with the
//! Eq. (3) force and the tests) and solved for θ̈ with nalgebra's Cholesky factorisation of the
//! symmetric positive definite D_u, in buffers allocated once in the constructor.
//!
//! Full simulation state (length 2n + 4):
//!   s = (x0, y0, th_1..th_n, xd0, yd0, thd_1..thd_n),
//! driven by the base acceleration (xdd0, ydd0) — the true acceleration, *not* a = (xdd0, ydd0 + g0).

use crate::error::Result;
use crate::error::{InputError, MapError};
use crate::model::eq10::{Coefficients, Eq10};
use crate::model::robot::{PassiveLink, Robot};
use crate::model::state::Layout;
use crate::validate::{check_finite, check_len, field_positive};
use nalgebra::DVectorViewMut;

/// Plant of the passive chain, Eq. (10), with preallocated work space.
#[derive(Debug, Clone)]
pub struct ChainPlant {
    n: usize,
    mass: Vec<f64>,
    com: Vec<f64>,
    inertia: Vec<f64>,
    /// l_1..l_{n-1}: distances between consecutive joints. The last link has no next joint,
    /// so Eq. (5) never uses l_n; we keep n entries (the last is the given value or 0) only
    /// so indices line up with the links.
    spacing: Vec<f64>,
    g0: f64,
    /// M_jk of Eq. (7) and S_j = sum_k m_k l_jk.
    coef: Coefficients,
    /// Work space: the terms of Eq. (10) at the current state, and D_u's Cholesky factor.
    eq: Eq10,
}

impl ChainPlant {
    /// Builds the plant from link data, joint spacings and gravity g0 (m/s^2, may be 0).
    ///
    /// `spacings` holds l_1..l_{n-1} and may carry an (ignored) n-th entry, so both the
    /// `robot.l()` slice (length n) and a bare list of inter-joint distances (length n - 1) work.
    /// The centre-of-percussion hinge is NOT required: Eq. (10) is general.
    pub fn new(links: &[PassiveLink], spacings: &[f64], g0: f64) -> Result<Self> {
        let n = links.len();
        if n == 0 {
            return Err(InputError::InvalidParameter {
                field: "plant.links".into(),
                message: "needs at least one passive link (n >= 1)".into(),
            }
            .into());
        }
        if spacings.len() != n && spacings.len() + 1 != n {
            return Err(InputError::WrongLength {
                what: "plant spacings",
                n: Some(n),
                expected: n - 1,
                got: spacings.len(),
            }
            .into());
        }
        if !g0.is_finite() {
            return Err(InputError::InvalidParameter {
                field: "plant.g0".into(),
                message: format!("must be finite, got {g0}"),
            }
            .into());
        }
        for (k, link) in links.iter().enumerate() {
            field_positive(&format!("plant.links[{k}].mass"), link.mass)?;
            field_positive(&format!("plant.links[{k}].com"), link.com)?;
            field_positive(&format!("plant.links[{k}].inertia"), link.inertia)?;
        }
        for (k, &s) in spacings.iter().enumerate().take(n - 1) {
            field_positive(&format!("plant.spacings[{k}]"), s)?;
        }
        let mut spacing = vec![0.0; n];
        for (k, &s) in spacings.iter().enumerate().take(n) {
            spacing[k] = if s.is_finite() { s } else { 0.0 };
        }
        let plant = Self::build(links, spacing, g0);
        if !plant.coef.m.iter().chain(plant.coef.s.iter()).all(|v| v.is_finite()) || !plant.total_mass().is_finite() {
            return Err(InputError::InvalidParameter {
                field: "plant.links".into(),
                message:
                    "the inertia coefficients M_jk of Eq. (7) overflow; masses and lengths must be of physical size"
                        .into(),
            }
            .into());
        }
        Ok(plant)
    }

    /// Builds the plant of a validated robot (its spacings l and its g0).
    pub fn from_robot(robot: &Robot) -> Self {
        // Robot::new already validated masses, distances, inertias, spacings and g0.
        Self::build(robot.links(), robot.l().to_vec(), robot.g0())
    }

    fn build(links: &[PassiveLink], spacing: Vec<f64>, g0: f64) -> Self {
        let n = links.len();
        let coef = Coefficients::new(links, &spacing);
        ChainPlant {
            n,
            mass: links.iter().map(|l| l.mass).collect(),
            com: links.iter().map(|l| l.com).collect(),
            inertia: links.iter().map(|l| l.inertia).collect(),
            spacing,
            g0,
            coef,
            eq: Eq10::new(n),
        }
    }

    /// Number of passive links n.
    pub fn n(&self) -> usize {
        self.n
    }
    /// Length 2n + 4 of the full simulation state.
    pub fn state_dim(&self) -> usize {
        Layout::new(self.n).plant_len()
    }
    /// Gravity g0 used by the plant.
    pub fn g0(&self) -> f64 {
        self.g0
    }
    /// Total mass of the passive links, sum_k m_k.
    pub fn total_mass(&self) -> f64 {
        self.mass.iter().sum()
    }
    /// The coefficients M_jk (Eq. 7) and S_j of Eq. (10), as `Eq10::assemble` takes them.
    pub fn coefficients(&self) -> &Coefficients {
        &self.coef
    }
    /// Constant inertia coefficient M_jk of Eq. (7) (0-based; 0 when out of range).
    pub fn m_const(&self, j: usize, k: usize) -> f64 {
        if j < self.n && k < self.n {
            self.coef.m[(j, k)]
        } else {
            0.0
        }
    }
    /// S_j = sum_k m_k l_jk (0-based; 0 when out of range): multiplies the base acceleration in Eq. (10).
    pub fn first_moment(&self, j: usize) -> f64 {
        self.coef.s.get(j).copied().unwrap_or(0.0)
    }

    /// Writes the passive-link mass matrix D_u = [M_ik cos(th_i - th_k)] (n x n row-major) into
    /// `out`, from the same `Eq10::assemble` the solver uses. Allocates its own work space
    /// (it takes `&self`); the simulation path is [`ChainPlant::theta_ddot`], which does not.
    pub fn mass_matrix(&self, theta: &[f64], out: &mut [f64]) -> Result<()> {
        let n = self.n;
        check_len("theta", n, theta.len())?;
        check_len("mass matrix output", n * n, out.len())?;
        check_finite("theta", theta)?;
        let mut eq = Eq10::new(n);
        eq.assemble(&self.coef, self.g0, theta, &vec![0.0; n])?;
        for i in 0..n {
            for k in 0..n {
                out[i * n + k] = eq.du[(i, k)];
            }
        }
        check_finite("mass matrix", out).map_err(|_| MapError::Overflow { what: "mass matrix" }.into())
    }

    /// Passive joint accelerations thdd from Eq. (10) for base acceleration (xdd0, ydd0):
    /// D_u thdd = -(N_u + g_u + D_au^T (xdd0, ydd0)), solved by Cholesky. Never allocates.
    pub fn theta_ddot(&mut self, theta: &[f64], theta_dot: &[f64], base_acc: [f64; 2], out: &mut [f64]) -> Result<()> {
        self.theta_ddot_with(theta, theta_dot, base_acc, None, out)
    }

    /// [`ChainPlant::theta_ddot`] with a generalized force Q on the passive coordinates θ on the
    /// right-hand side of Eq. (10): D_u thdd = Q - (N_u + g_u + D_au^T (xdd0, ydd0)). Q_i is the
    /// virtual work per δθ_i (N m): a torque τ at joint j (between links j−1 and j) is Q_j = τ,
    /// Q_{j−1} = −τ. Used by the robustness sweep's pushes (`sim::perturb`).
    pub fn theta_ddot_forced(
        &mut self,
        theta: &[f64],
        theta_dot: &[f64],
        base_acc: [f64; 2],
        force: &[f64],
        out: &mut [f64],
    ) -> Result<()> {
        check_len("generalized force", self.n, force.len())?;
        check_finite("generalized force", force)?;
        self.theta_ddot_with(theta, theta_dot, base_acc, Some(force), out)
    }

    // inlined into both callers, so the unforced path compiles as before the forced variant existed
    #[inline(always)]
    fn theta_ddot_with(
        &mut self,
        theta: &[f64],
        theta_dot: &[f64],
        base_acc: [f64; 2],
        force: Option<&[f64]>,
        out: &mut [f64],
    ) -> Result<()> {
        let n = self.n;
        check_len("theta", n, theta.len())?;
        check_len("theta_dot", n, theta_dot.len())?;
        check_len("theta_ddot output", n, out.len())?;
        check_finite("theta", theta)?;
        check_finite("theta_dot", theta_dot)?;
        check_finite("base_acc", &base_acc)?;
        let [xdd0, ydd0] = base_acc;
        let eq = &mut self.eq;
        // Lengths checked above; `eq` was built for this n and is never resized.
        eq.fill(&self.coef, self.g0, theta, theta_dot);
        for (i, o) in out.iter_mut().enumerate() {
            *o = -(eq.nu[i] + eq.gu[i] + eq.dau_t[(i, 0)] * xdd0 + eq.dau_t[(i, 1)] * ydd0);
        }
        if let Some(q) = force {
            // added after the unforced sum, so a zero force changes no bit of the result
            out.iter_mut().zip(q).for_each(|(o, q)| *o += q);
        }
        eq.factor_solve("passive-chain mass matrix", &mut DVectorViewMut::from_slice(out, n))?;
        if out.iter().any(|v| !v.is_finite()) {
            return Err(MapError::Overflow {
                what: "passive joint accelerations",
            }
            .into());
        }
        Ok(())
    }

    /// Time derivative of the full state s = (x0, y0, th, xd0, yd0, thd) under base acceleration (xdd0, ydd0).
    pub fn derivative(&mut self, state: &[f64], base_acc: [f64; 2], ds: &mut [f64]) -> Result<()> {
        self.derivative_with(state, base_acc, None, ds)
    }

    /// [`ChainPlant::derivative`] with the generalized force `force` on θ (see
    /// [`ChainPlant::theta_ddot_forced`]).
    pub fn derivative_forced(
        &mut self,
        state: &[f64],
        base_acc: [f64; 2],
        force: &[f64],
        ds: &mut [f64],
    ) -> Result<()> {
        check_len("generalized force", self.n, force.len())?;
        check_finite("generalized force", force)?;
        self.derivative_with(state, base_acc, Some(force), ds)
    }

    #[inline(always)]
    fn derivative_with(
        &mut self,
        state: &[f64],
        base_acc: [f64; 2],
        force: Option<&[f64]>,
        ds: &mut [f64],
    ) -> Result<()> {
        let n = self.n;
        let dim = self.state_dim();
        check_len("plant state", dim, state.len())?;
        check_len("plant state derivative", dim, ds.len())?;
        check_finite("plant state", state)?;
        let (q, qd) = state.split_at(Layout::new(n).q_len());
        let (dq, dqd) = ds.split_at_mut(Layout::new(n).q_len());
        dq.copy_from_slice(qd);
        dqd[0] = base_acc[0];
        dqd[1] = base_acc[1];
        // q and q̇ share one layout: the base pair, then the angles (or their rates).
        let th = Layout::new(n).theta();
        self.theta_ddot_with(&q[th.clone()], &qd[th.clone()], base_acc, force, &mut dqd[th])
    }

    /// Kinetic and potential energy (T, U) of the passive links, written directly from the
    /// geometry of Eq. (6) and Eq. (8) (U_0 = 0, T_0 excluded): centres of mass
    /// r_k = joint_k + d_k e_k, joint_{k+1} = joint_k + l_k e_k, velocities by differentiation,
    /// plus I_k thd_k^2 / 2. Deliberately not via M_jk, so it checks Eq. (7) independently.
    pub fn kinetic_potential(&self, state: &[f64]) -> Result<(f64, f64)> {
        let n = self.n;
        check_len("plant state", self.state_dim(), state.len())?;
        check_finite("plant state", state)?;
        // Only heights enter U (Eq. 8), so the x coordinate of the joints is not tracked.
        let v = Layout::new(n).view(state)?;
        let mut py = v.base()[1];
        let [mut vx, mut vy] = v.base_velocity();
        let (mut t, mut u) = (0.0, 0.0);
        for k in 0..n {
            let th = v.theta()[k];
            let thd = v.theta_dot()[k];
            let (s, c) = th.sin_cos();
            let d = self.com[k];
            let ry = py + d * s;
            let (rvx, rvy) = (vx - d * s * thd, vy + d * c * thd);
            t += 0.5 * self.mass[k] * (rvx * rvx + rvy * rvy) + 0.5 * self.inertia[k] * thd * thd;
            u += self.mass[k] * self.g0 * ry;
            let l = self.spacing[k];
            py += l * s;
            vx -= l * s * thd;
            vy += l * c * thd;
        }
        if !(t.is_finite() && u.is_finite()) {
            return Err(MapError::Overflow { what: "chain energy" }.into());
        }
        Ok((t, u))
    }

    /// Total mechanical energy T + U of the passive links (see [`ChainPlant::kinetic_potential`]).
    /// Conserved when the base is held still (zero base velocity and acceleration).
    pub fn energy(&self, state: &[f64]) -> Result<f64> {
        self.kinetic_potential(state).map(|(t, u)| t + u)
    }

    /// Positions of the passive joints 1..n and the last link's tip at distance `tip` along it,
    /// written into `out` as n + 1 points (for plotting and tests).
    pub fn joint_positions(&self, base: [f64; 2], theta: &[f64], tip: f64, out: &mut [[f64; 2]]) -> Result<()> {
        let n = self.n;
        check_len("theta", n, theta.len())?;
        check_len("joint positions output", n + 1, out.len())?;
        check_finite("theta", theta)?;
        check_finite("base", &base)?;
        let mut p = base;
        for k in 0..n {
            out[k] = p;
            let l = if k + 1 < n { self.spacing[k] } else { tip };
            p = [p[0] + l * theta[k].cos(), p[1] + l * theta[k].sin()];
        }
        out[n] = p;
        if out.iter().flatten().all(|v| v.is_finite()) {
            Ok(())
        } else {
            Err(MapError::Overflow {
                what: "joint positions",
            }
            .into())
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::error::XynrError;
    use approx::{assert_abs_diff_eq, assert_relative_eq};
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Random physical links: mass, centre-of-mass distance and inertia of plausible size.
    fn random_links(rng: &mut ChaCha8Rng, n: usize) -> Vec<PassiveLink> {
        (0..n)
            .map(|_| {
                let mass = rng.gen_range(0.3..3.0);
                let length = rng.gen_range(0.4..1.5);
                let com = length * rng.gen_range(0.3..0.7);
                let inertia = mass * length * length * rng.gen_range(0.02..0.15);
                PassiveLink {
                    mass,
                    com,
                    inertia,
                    spacing: None,
                }
            })
            .collect()
    }

    /// A random motion of n links: angles in (−3, 3) rad, rates in (−2, 2) rad/s and a base
    /// acceleration in (−5, 5)² m/s².
    fn random_motion(rng: &mut ChaCha8Rng, n: usize) -> (Vec<f64>, Vec<f64>, [f64; 2]) {
        let th = (0..n).map(|_| rng.gen_range(-3.0..3.0)).collect();
        let thd = (0..n).map(|_| rng.gen_range(-2.0..2.0)).collect();
        (th, thd, [rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0)])
    }

    /// Absolute acceleration of the centre of mass of link k and the position of joint i,
    /// from direct differentiation of the chain geometry (not from Eq. 10).
    fn com_accel(plant: &ChainPlant, th: &[f64], thd: &[f64], thdd: &[f64], a0: [f64; 2], k: usize) -> [f64; 2] {
        let mut acc = a0;
        for j in 0..=k {
            let l = if j < k { plant.spacing[j] } else { plant.com[j] };
            let (s, c) = th[j].sin_cos();
            acc[0] += l * (-s * thdd[j] - c * thd[j] * thd[j]);
            acc[1] += l * (c * thdd[j] - s * thd[j] * thd[j]);
        }
        acc
    }
    fn com_pos(plant: &ChainPlant, th: &[f64], k: usize) -> [f64; 2] {
        let mut p = [0.0, 0.0];
        for j in 0..=k {
            let l = if j < k { plant.spacing[j] } else { plant.com[j] };
            p[0] += l * th[j].cos();
            p[1] += l * th[j].sin();
        }
        p
    }
    fn joint_pos(plant: &ChainPlant, th: &[f64], i: usize) -> [f64; 2] {
        let mut p = [0.0, 0.0];
        for j in 0..i {
            p[0] += plant.spacing[j] * th[j].cos();
            p[1] += plant.spacing[j] * th[j].sin();
        }
        p
    }

    /// Newton-Euler check, independent of the Lagrangian: for every sub-chain i..n the moments
    /// about (moving) joint i of the inertial forces plus gravity vanish, because the passive
    /// joint transmits no torque and the joint reaction has no moment about itself.
    #[test]
    fn newton_euler_moment_balance_holds_for_any_chain() {
        let mut rng = ChaCha8Rng::seed_from_u64(11);
        for n in 1..=5 {
            for trial in 0..20 {
                // Not hinged at centres of percussion on purpose: Eq. (10) is general.
                let links = random_links(&mut rng, n);
                let spacings: Vec<f64> = links.iter().map(|l| l.com * rng.gen_range(1.2..2.5)).collect();
                let g0 = if trial % 2 == 0 { 9.81 } else { 0.0 };
                let mut plant = ChainPlant::new(&links, &spacings, g0).unwrap();
                let (th, thd, a0) = random_motion(&mut rng, n);
                let mut thdd = vec![0.0; n];
                plant.theta_ddot(&th, &thd, a0, &mut thdd).unwrap();
                for i in 0..n {
                    let pi = joint_pos(&plant, &th, i);
                    let mut moment = 0.0;
                    let mut scale = 0.0;
                    for k in i..n {
                        let r = com_pos(&plant, &th, k);
                        let acc = com_accel(&plant, &th, &thd, &thdd, a0, k);
                        let f = [links[k].mass * acc[0], links[k].mass * (acc[1] + g0)];
                        let arm = [r[0] - pi[0], r[1] - pi[1]];
                        let term = arm[0] * f[1] - arm[1] * f[0];
                        moment += term + links[k].inertia * thdd[k];
                        scale += term.abs() + (links[k].inertia * thdd[k]).abs();
                    }
                    assert_abs_diff_eq!(moment, 0.0, epsilon = 1e-11 * scale.max(1.0));
                }
            }
        }
    }

    /// The solver's own path: `Eq10::assemble` then `Eq10::solve` (nalgebra's Cholesky). D_u is
    /// symmetric to the last bit, every pivot is positive (solve is Ok), the solution satisfies
    /// D_u x = b, and x^T D_u x > 0; `mass_matrix` returns the same D_u.
    #[test]
    fn mass_matrix_is_symmetric_positive_definite() {
        let mut rng = ChaCha8Rng::seed_from_u64(3);
        for n in 1..=6 {
            let robot = Robot::new(random_links(&mut rng, n), 9.81).unwrap();
            let plant = ChainPlant::from_robot(&robot);
            let (th, thd, _) = random_motion(&mut rng, n);
            let mut eq = Eq10::new(n);
            eq.assemble(plant.coefficients(), plant.g0(), &th, &thd).unwrap();
            let du = eq.du.clone();
            assert_eq!(du, du.transpose(), "D_u not symmetric");
            let mut m = vec![0.0; n * n];
            plant.mass_matrix(&th, &mut m).unwrap();
            assert_eq!(m.as_slice(), du.as_slice(), "mass_matrix differs from the solver's D_u");
            let b = nalgebra::DVector::from_fn(n, |i, _| rng.gen_range(-1.0..1.0) + i as f64);
            let mut x = b.clone();
            eq.solve("test", &mut x).unwrap();
            approx::assert_relative_eq!(&du * &x, b, epsilon = 1e-12, max_relative = 1e-12);
            assert!(x.dot(&(&du * &x)) > 0.0);
        }
    }

    /// An indefinite matrix is refused, naming the first failing row, and leaves b alone.
    #[test]
    fn indefinite_matrix_is_an_error() {
        let mut eq = Eq10::new(3);
        eq.du = nalgebra::DMatrix::from_row_slice(3, 3, &[2.0, 0.0, 0.0, 0.0, 1.0, 2.0, 0.0, 2.0, 1.0]);
        let mut b = nalgebra::DVector::from_element(3, 1.0);
        let err = eq.solve("test matrix", &mut b).unwrap_err();
        assert_eq!(
            err,
            MapError::NotPositiveDefinite {
                what: "test matrix",
                row: 2
            }
            .into()
        );
        assert_eq!(b, nalgebra::DVector::from_element(3, 1.0));
        // The buffer survives the failure: the next assembly and solve work.
        let plant = ChainPlant::from_robot(&Robot::paper(9.81));
        let mut eq = Eq10::new(2);
        eq.du = nalgebra::DMatrix::from_element(2, 2, f64::NAN);
        assert!(eq.solve("nan", &mut nalgebra::DVector::from_element(2, 1.0)).is_err());
        eq.assemble(plant.coefficients(), 9.81, &[0.1, 0.2], &[0.0, 0.0])
            .unwrap();
        assert!(eq.solve("paper", &mut nalgebra::DVector::from_element(2, 1.0)).is_ok());
        // A buffer of the wrong size is an error, not a panic.
        eq.du = nalgebra::DMatrix::zeros(3, 3);
        assert!(matches!(
            eq.solve("resized", &mut nalgebra::DVector::from_element(2, 1.0)),
            Err(XynrError::Input(InputError::WrongLength { .. }))
        ));
        assert!(matches!(
            eq.assemble(plant.coefficients(), 9.81, &[0.1, 0.2], &[0.0, 0.0]),
            Err(XynrError::Input(InputError::WrongLength { .. }))
        ));
    }

    /// With the CP hinge, Eq. (7) gives M_ii / S_i = l_i and M_ij / S_i = l_j for i > j (Eq. 12).
    /// A cross-check of the plant's M against the paper's claims (tests may use lambda; the plant may not).
    #[test]
    fn hinged_chain_matches_eq_12_and_13() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        for n in 1..=5 {
            let robot = Robot::new(random_links(&mut rng, n), 0.0).unwrap();
            let plant = ChainPlant::from_robot(&robot);
            for i in 0..n {
                for j in 0..n {
                    let ratio = plant.m_const(i, j) / plant.first_moment(i);
                    let expect = robot.lambda(i, j);
                    assert_relative_eq!(ratio, expect, epsilon = 1e-12, max_relative = 1e-12);
                }
            }
        }
    }

    /// LRAP property (Eq. 18, docs/math.md) as an outside check of the plant: with the CP hinge,
    /// P_i'' + (0, g0) is parallel to e_i for every link.
    #[test]
    fn lrap_accelerations_are_parallel_to_links() {
        let mut rng = ChaCha8Rng::seed_from_u64(8);
        for n in 1..=5 {
            let robot = Robot::new(random_links(&mut rng, n), 9.81).unwrap();
            let mut plant = ChainPlant::from_robot(&robot);
            let l = robot.l();
            let (th, thd, a0) = random_motion(&mut rng, n);
            let mut thdd = vec![0.0; n];
            plant.theta_ddot(&th, &thd, a0, &mut thdd).unwrap();
            for i in 0..n {
                let mut acc = [a0[0], a0[1] + 9.81];
                for j in 0..n {
                    let coef = if j <= i { l[j] } else { robot.lambda(i, j) };
                    let (s, c) = th[j].sin_cos();
                    acc[0] += coef * (-s * thdd[j] - c * thd[j] * thd[j]);
                    acc[1] += coef * (c * thdd[j] - s * thd[j] * thd[j]);
                }
                let (s, c) = th[i].sin_cos();
                let cross = c * acc[1] - s * acc[0];
                let norm = acc[0].hypot(acc[1]);
                assert_abs_diff_eq!(cross, 0.0, epsilon = 1e-10 * norm.max(1.0));
            }
        }
    }

    /// A base acceleration perpendicular to link 1 changes thdd_1 alone, by -a_perp / l_1
    /// (docs/math.md, "Which input acts where").
    #[test]
    fn perpendicular_base_acceleration_moves_only_link_one() {
        let mut rng = ChaCha8Rng::seed_from_u64(21);
        for n in 1..=5 {
            let robot = Robot::new(random_links(&mut rng, n), 9.81).unwrap();
            let mut plant = ChainPlant::from_robot(&robot);
            let (th, thd, a0) = random_motion(&mut rng, n);
            let (s1, c1) = th[0].sin_cos();
            let dperp = 1.7;
            let a1 = [a0[0] - s1 * dperp, a0[1] + c1 * dperp];
            let (mut u, mut v) = (vec![0.0; n], vec![0.0; n]);
            plant.theta_ddot(&th, &thd, a0, &mut u).unwrap();
            plant.theta_ddot(&th, &thd, a1, &mut v).unwrap();
            assert_relative_eq!(v[0], u[0] - dperp / robot.l()[0], epsilon = 1e-10, max_relative = 0.0);
            assert_relative_eq!(&v[1..], &u[1..], epsilon = 1e-10, max_relative = 0.0);
        }
    }

    /// An accelerating base in zero gravity is, for the chain, the same as gravity of the
    /// opposite sign (equivalence principle): thdd(g0, a = 0) == thdd(0, ydd0 = g0).
    #[test]
    fn base_acceleration_is_equivalent_to_gravity() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let links = random_links(&mut rng, 3);
        let robot = Robot::new(links, 9.81).unwrap();
        let mut with_g = ChainPlant::from_robot(&robot);
        let mut without = ChainPlant::from_robot(&robot.with_gravity(0.0).unwrap());
        let th = [0.3, -1.0, 2.0];
        let thd = [0.5, 0.1, -0.7];
        let (mut u, mut v) = ([0.0; 3], [0.0; 3]);
        with_g.theta_ddot(&th, &thd, [0.0, 0.0], &mut u).unwrap();
        without.theta_ddot(&th, &thd, [0.0, 9.81], &mut v).unwrap();
        assert_relative_eq!(&u[..], &v[..], epsilon = 1e-12, max_relative = 0.0);
    }

    #[test]
    fn bad_input_returns_errors_not_panics() {
        let robot = Robot::paper(9.81);
        let mut plant = ChainPlant::from_robot(&robot);
        let mut out = [0.0; 2];
        assert!(matches!(
            plant.theta_ddot(&[0.0], &[0.0, 0.0], [0.0, 0.0], &mut out),
            Err(XynrError::Input(InputError::WrongLength { .. }))
        ));
        assert!(matches!(
            plant.theta_ddot(&[0.0, f64::NAN], &[0.0, 0.0], [0.0, 0.0], &mut out),
            Err(XynrError::Input(InputError::NonFinite { .. }))
        ));
        let mut ds = [0.0; 8];
        assert!(plant.derivative(&[0.0; 7], [0.0, 0.0], &mut ds).is_err());
        assert!(plant.energy(&[0.0; 3]).is_err());
        // Huge but finite input overflows instead of panicking.
        let r = plant.theta_ddot(&[0.0, 1.0], &[1e200, 1e200], [0.0, 0.0], &mut out);
        assert!(r.is_err());
        assert!(ChainPlant::new(&[], &[], 0.0).is_err());
        let bad = PassiveLink {
            mass: -1.0,
            com: 0.5,
            inertia: 0.1,
            spacing: None,
        };
        assert!(ChainPlant::new(&[bad], &[], 0.0).is_err());
        let good = PassiveLink {
            mass: 1.0,
            com: 0.5,
            inertia: 0.1,
            spacing: None,
        };
        assert!(ChainPlant::new(&[good, good], &[], 0.0).is_err());
        assert!(ChainPlant::new(&[good, good], &[0.0], 0.0).is_err());
        assert!(ChainPlant::new(&[good, good], &[1.0], f64::INFINITY).is_err());
    }
}
