//! Cartesian force at the base of the first passive link (paper Eq. 3) and the joint torques that produce it.
//!
//! The paper's partial feedback linearisation (Eq. 3) turns the Cartesian force (F_x, F_y) on
//! the first passive joint into the acceleration inputs a = (a_x, a_y) = (xdd0, ydd0 + g0):
//!   F = N_a + g_a - D_au D_u^{-1} (N_u + g_u) + D̂_a [a_x; a_y - g0],   D̂_a = D_a - D_au D_u^{-1} D_au^T.
//! The blocks follow from the kinetic energy after Eq. (6) and from Eq. (8), with
//! S_j = sum_k m_k l_jk (Eq. 5) and M_jk of Eq. (7):
//!   D_a   = D_T0 + (sum_k m_k) I_2                 (D_T0: Cartesian mass of the actuated links, Eq. 2)
//!   D_au  = column j: S_j (-sin th_j, cos th_j)
//!   D_u   = [M_ik cos(th_i - th_k)]
//!   N_a   = -sum_j S_j thd_j^2 (cos th_j, sin th_j)
//!   N_u,i = sum_k M_ik sin(th_i - th_k) thd_k^2
//!   g_a   = (0, g0 sum_k m_k),   g_u,i = g0 S_i cos th_i.
//!
//! Simplification (documented limitation): the actuated links enter only through a *constant*
//! Cartesian mass matrix D_T0 (zero when not given), i.e. they are treated as massless apart
//! from that lumped mass at the base point; the configuration-dependent inertia, Coriolis
//! terms and gravity of a real RR/RP/PR arm are not modelled. Joint torques are then
//! tau = J(q)^T F (virtual work), which is exact under this simplification.

use crate::error::Result;
use crate::error::{InputError, MapError};
use crate::model::base::Base;
use crate::model::eq10::Eq10;
use crate::model::plant::ChainPlant;
use crate::validate::{check_finite, check_len};
use nalgebra::{Dyn, Matrix2, OMatrix, Vector2, U3};

/// Evaluator of Eq. (3) with preallocated work space.
#[derive(Debug, Clone)]
pub struct CartesianForce {
    plant: ChainPlant,
    /// Cartesian mass matrix D_T0 of the actuated links (Eq. 2), constant; zero when absent.
    base_mass: Matrix2<f64>,
    /// The terms of Eq. (10) at the current state (the same assembly as the plant's).
    eq: Eq10,
    /// Three right-hand sides solved against D_u, as columns: the two columns of D_au^T and N_u + g_u.
    rhs: OMatrix<f64, Dyn, U3>,
}

impl CartesianForce {
    /// Builds the evaluator for the chain `plant` with an optional constant, symmetric,
    /// positive semi-definite Cartesian mass matrix of the actuated links (row-major).
    pub fn new(plant: ChainPlant, base_mass: Option<[[f64; 2]; 2]>) -> Result<Self> {
        let bm = base_mass.unwrap_or([[0.0; 2]; 2]);
        check_finite("base mass matrix", bm.as_flattened())?;
        let bm = Matrix2::new(bm[0][0], bm[0][1], bm[1][0], bm[1][1]);
        let sym_ok =
            (bm[(0, 1)] - bm[(1, 0)]).abs() <= 1e-12 * (bm[(0, 0)].abs() + bm[(1, 1)].abs()).max(f64::MIN_POSITIVE);
        let psd_ok =
            bm[(0, 0)] >= 0.0 && bm[(1, 1)] >= 0.0 && bm.determinant() >= -1e-12 * (bm[(0, 0)] * bm[(1, 1)]).abs();
        if !(sym_ok && psd_ok) && bm != Matrix2::zeros() {
            return Err(InputError::InvalidParameter {
                field: "base mass matrix".into(),
                message: format!(
                    "must be symmetric positive semi-definite (a kinetic-energy matrix), got [[{}, {}], [{}, {}]]",
                    bm[(0, 0)],
                    bm[(0, 1)],
                    bm[(1, 0)],
                    bm[(1, 1)]
                ),
            }
            .into());
        }
        let n = plant.n();
        Ok(CartesianForce {
            plant,
            base_mass: bm,
            eq: Eq10::new(n),
            rhs: OMatrix::<f64, Dyn, U3>::zeros(n),
        })
    }

    /// The chain this evaluator belongs to.
    pub fn plant(&self) -> &ChainPlant {
        &self.plant
    }

    /// Force (F_x, F_y) on the first passive joint that yields base acceleration
    /// (xdd0, ydd0) = (a_x, a_y - g0) for the given passive state; `a` = (a_x, a_y) as in the paper.
    pub fn force(&mut self, theta: &[f64], theta_dot: &[f64], a: [f64; 2]) -> Result<[f64; 2]> {
        let n = self.plant.n();
        check_len("theta", n, theta.len())?;
        check_len("theta_dot", n, theta_dot.len())?;
        check_finite("theta", theta)?;
        check_finite("theta_dot", theta_dot)?;
        check_finite("a", &a)?;
        let g0 = self.plant.g0();
        let total_mass = self.plant.total_mass();
        let coef = self.plant.coefficients();
        let eq = &mut self.eq;
        // Lengths checked above; `eq` and `rhs` were built for this n and are never resized.
        eq.fill(coef, g0, theta, theta_dot);
        // N_a = -sum_j S_j thd_j^2 (cos th_j, sin th_j), g_a = (0, g0 sum_k m_k).
        let mut na = Vector2::zeros();
        for (j, thd) in theta_dot.iter().enumerate() {
            let w = coef.s[j] * thd * thd;
            na -= Vector2::new(w * eq.cos[j], w * eq.sin[j]);
        }
        let ga = Vector2::new(0.0, g0 * total_mass);
        // One factorisation, three solves: columns 0, 1 become V = D_u^{-1} D_au^T and
        // column 2 becomes w = D_u^{-1} (N_u + g_u).
        self.rhs.fixed_columns_mut::<2>(0).copy_from(&eq.dau_t);
        for i in 0..n {
            self.rhs[(i, 2)] = eq.nu[i] + eq.gu[i];
        }
        eq.factor_solve("passive-chain mass matrix", &mut self.rhs)?;
        let dau_v: Matrix2<f64> = eq.dau_t.tr_mul(&self.rhs.fixed_columns::<2>(0));
        let dau_w: Vector2<f64> = eq.dau_t.tr_mul(&self.rhs.column(2));
        // D_a = D_T0 + (sum_k m_k) I_2, and the reduced mass D_a - D_au D_u^{-1} D_au^T.
        let da = self.base_mass + Matrix2::from_diagonal_element(total_mass);
        let xdd = Vector2::new(a[0], a[1] - g0);
        let f = na + ga - dau_w + (da - dau_v) * xdd;
        check_finite("Cartesian force", f.as_slice()).map_err(|_| MapError::Overflow {
            what: "Cartesian force",
        })?;
        Ok(f.into())
    }
}

/// One-shot Eq. (3): builds a [`CartesianForce`] (allocates) and evaluates it.
pub fn cartesian_force(
    plant: &ChainPlant,
    base_mass: Option<[[f64; 2]; 2]>,
    theta: &[f64],
    theta_dot: &[f64],
    a: [f64; 2],
) -> Result<[f64; 2]> {
    CartesianForce::new(plant.clone(), base_mass)?.force(theta, theta_dot, a)
}

/// Actuator torques / forces tau = J(q)^T F producing the Cartesian force F at the base point
/// (exact when the actuated links are massless apart from a lumped Cartesian mass, see module docs).
pub fn joint_torques(base: &Base, q: [f64; 2], force: [f64; 2]) -> Result<[f64; 2]> {
    check_finite("Cartesian force", &force)?;
    let tau = base.jacobian(q)?.tr_mul(&Vector2::from(force));
    check_finite("joint torques", tau.as_slice()).map_err(|_| MapError::Overflow { what: "joint torques" })?;
    Ok(tau.into())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::base::{BaseKind, Elbow};
    use crate::model::robot::{PassiveLink, Robot};
    use approx::assert_relative_eq;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Newton's second law for the whole chain, independent of Eq. (3): the only external
    /// forces on the passive links are F at joint 1 and gravity, so
    /// F = sum_k m_k (r_k'' + (0, g0)) + D_T0 (xdd0, ydd0), with r_k'' from the plant's thdd.
    #[test]
    fn force_matches_total_momentum_balance() {
        let mut rng = ChaCha8Rng::seed_from_u64(17);
        for n in 1..=5 {
            for &g0 in &[9.81, 0.0] {
                let links: Vec<PassiveLink> = (0..n)
                    .map(|_| {
                        let (m, len) = (rng.gen_range(0.3..3.0), rng.gen_range(0.4..1.5));
                        PassiveLink {
                            mass: m,
                            com: len * 0.5,
                            inertia: m * len * len * 0.08,
                            spacing: None,
                        }
                    })
                    .collect();
                let robot = Robot::new(links.clone(), g0).unwrap();
                let mut plant = ChainPlant::from_robot(&robot);
                let l = robot.l().to_vec();
                let bm = [[2.0, 0.3], [0.3, 1.5]];
                let mut cf = CartesianForce::new(plant.clone(), Some(bm)).unwrap();
                let th: Vec<f64> = (0..n).map(|_| rng.gen_range(-3.0..3.0)).collect();
                let thd: Vec<f64> = (0..n).map(|_| rng.gen_range(-2.0..2.0)).collect();
                let a = [rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0)];
                let f = cf.force(&th, &thd, a).unwrap();
                let xdd0 = [a[0], a[1] - g0];
                let mut thdd = vec![0.0; n];
                plant.theta_ddot(&th, &thd, xdd0, &mut thdd).unwrap();
                let mut expect = [
                    bm[0][0] * xdd0[0] + bm[0][1] * xdd0[1],
                    bm[1][0] * xdd0[0] + bm[1][1] * xdd0[1],
                ];
                for k in 0..n {
                    let mut acc = xdd0;
                    for j in 0..=k {
                        let len = if j < k { l[j] } else { links[k].com };
                        let (s, c) = th[j].sin_cos();
                        acc[0] += len * (-s * thdd[j] - c * thd[j] * thd[j]);
                        acc[1] += len * (c * thdd[j] - s * thd[j] * thd[j]);
                    }
                    expect[0] += links[k].mass * acc[0];
                    expect[1] += links[k].mass * (acc[1] + g0);
                }
                // 1e-10 absolute or relative (was 1e-10 (1 + |expect|): at most 2x tighter).
                assert_relative_eq!(&f[..], &expect[..], epsilon = 1e-10, max_relative = 1e-10);
                // The free function agrees with the struct.
                let f2 = cartesian_force(&plant, Some(bm), &th, &thd, a).unwrap();
                assert_eq!(f, f2);
            }
        }
    }

    /// A hanging chain at rest with a = (0, g0) (base held still) needs F = total weight, straight up.
    #[test]
    fn hanging_chain_at_rest_needs_its_weight() {
        let robot = Robot::paper(9.81);
        let plant = ChainPlant::from_robot(&robot);
        let th = [-std::f64::consts::FRAC_PI_2; 2];
        let f = cartesian_force(&plant, None, &th, &[0.0, 0.0], [0.0, 9.81]).unwrap();
        assert_relative_eq!(&f[..], &[0.0, 2.0 * 9.81][..], epsilon = 1e-12, max_relative = 0.0);
    }

    /// tau = J^T F equals the power balance tau . qd = F . pd for any joint velocity.
    #[test]
    fn joint_torques_conserve_power() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let bases = [
            Base::new(BaseKind::RR {
                a1: 3.5,
                a2: 2.5,
                elbow: Elbow::Right,
            })
            .unwrap(),
            Base::new(BaseKind::RP).unwrap(),
            Base::new(BaseKind::PR {
                a: 1.0,
                elbow: Elbow::Right,
            })
            .unwrap(),
            Base::new(BaseKind::PP).unwrap(),
        ];
        for base in bases {
            for _ in 0..20 {
                let q = [rng.gen_range(-2.0..2.0), rng.gen_range(0.2..2.0)];
                let qd = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
                let f = [rng.gen_range(-10.0..10.0), rng.gen_range(-10.0..10.0)];
                let tau = joint_torques(&base, q, f).unwrap();
                let pd = base.forward_velocity(q, qd).unwrap();
                let (p_joint, p_cart) = (tau[0] * qd[0] + tau[1] * qd[1], f[0] * pd[0] + f[1] * pd[1]);
                assert_relative_eq!(p_joint, p_cart, epsilon = 1e-12, max_relative = 1e-12);
            }
        }
    }

    #[test]
    fn bad_input_is_an_error() {
        let plant = ChainPlant::from_robot(&Robot::paper(0.0));
        assert!(cartesian_force(&plant, None, &[0.0], &[0.0, 0.0], [0.0, 0.0]).is_err());
        assert!(cartesian_force(&plant, None, &[0.0, f64::NAN], &[0.0, 0.0], [0.0, 0.0]).is_err());
        assert!(cartesian_force(
            &plant,
            Some([[1.0, 0.0], [0.0, -1.0]]),
            &[0.0, 0.0],
            &[0.0, 0.0],
            [0.0, 0.0]
        )
        .is_err());
        assert!(cartesian_force(&plant, None, &[0.0, 1.0], &[1e300, 1e300], [0.0, 0.0]).is_err());
        let base = Base::new(BaseKind::PP).unwrap();
        assert!(joint_torques(&base, [0.0, 0.0], [f64::NAN, 0.0]).is_err());
    }
}
