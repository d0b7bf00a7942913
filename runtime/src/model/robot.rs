//! The passive chain's physical data and the derived hinge geometry l_i and lambda_ij (Eqs. 12-13, docs/math.md).

use crate::error::InputError;
use crate::validate::field_positive;

/// Relative tolerance of the centre-of-percussion hinge check. Scenario files carry values such
/// as 0.6666666666666666, which are exact to ~1e-16; 1e-9 accepts them and rejects real mistakes.
const HINGE_REL_TOL: f64 = 1e-9;

/// Physical data of one passive link.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PassiveLink {
    /// Mass m_i (kg).
    pub mass: f64,
    /// Distance d_i from the link's joint to its centre of mass (m).
    pub com: f64,
    /// Moment of inertia I_i about the centre of mass (kg m^2).
    pub inertia: f64,
    /// Joint spacing l_i to the next joint (m). `None` derives it from the hinge condition.
    /// For the last link this is the centre-of-percussion distance l_n, checked when given.
    pub spacing: Option<f64>,
}

impl PassiveLink {
    /// A uniform rod of length `length` and mass `mass`: d = L/2, I = m L^2/12, spacing 2L/3.
    pub fn rod(length: f64, mass: f64) -> Self {
        PassiveLink {
            mass,
            com: length / 2.0,
            inertia: mass * length * length / 12.0,
            spacing: Some(2.0 * length / 3.0),
        }
    }

    /// Centre-of-percussion distance K = (I + m d^2) / (m d) from the joint.
    pub fn percussion_distance(&self) -> f64 {
        (self.inertia + self.mass * self.com * self.com) / (self.mass * self.com)
    }
}

/// g0 in the plane of motion for a plane tilted by `psi` from the vertical: 9.81 cos(psi).
pub fn gravity_from_tilt(psi: f64) -> f64 {
    9.81 * psi.cos()
}

/// A validated XYnR passive chain with its derived geometry.
#[derive(Debug, Clone, PartialEq)]
pub struct Robot {
    links: Vec<PassiveLink>,
    /// l_1..l_n; l_n is the centre-of-percussion distance of the last link.
    l: Vec<f64>,
    /// n x n row-major: lambda_ij for i < j, l_i on the diagonal, l_j below (Eq. 12, 13).
    lambda: Vec<f64>,
    g0: f64,
}

impl Robot {
    /// Validates the links (finite, positive, hinged at centres of percussion) and derives l, lambda.
    pub fn new(links: Vec<PassiveLink>, g0: f64) -> std::result::Result<Self, InputError> {
        let n = links.len();
        if n == 0 {
            return Err(InputError::InvalidParameter {
                field: "robot.passive".into(),
                message: "needs at least one passive link (n >= 1)".into(),
            });
        }
        if !g0.is_finite() {
            return Err(InputError::InvalidParameter {
                field: "robot.gravity".into(),
                message: format!("must be a finite number, got {g0}"),
            });
        }
        let mut l = Vec::with_capacity(n);
        for (k, link) in links.iter().enumerate() {
            field_positive(&format!("robot.passive[{k}].mass"), link.mass)?;
            field_positive(&format!("robot.passive[{k}].com"), link.com)?;
            field_positive(&format!("robot.passive[{k}].inertia"), link.inertia)?;
            let cp = link.percussion_distance();
            let spacing = match link.spacing {
                None => cp,
                Some(s) => {
                    field_positive(&format!("robot.passive[{k}].length"), s)?;
                    if s <= link.com {
                        return Err(InputError::InvalidParameter {
                            field: format!("robot.passive[{k}].com"),
                            message: format!(
                                "the centre of mass ({}) must lie closer to the joint than the joint spacing ({s})",
                                link.com
                            ),
                        });
                    }
                    let lhs = link.inertia + link.mass * link.com * link.com;
                    let rhs = link.mass * link.com * s;
                    let rel = (lhs - rhs).abs() / lhs.abs().max(rhs.abs());
                    if rel > HINGE_REL_TOL {
                        return Err(InputError::HingeViolated {
                            link: k + 1,
                            lhs,
                            rhs,
                            rel,
                            inertia_fix: link.mass * link.com * (s - link.com),
                            length_fix: cp,
                        });
                    }
                    s
                }
            };
            l.push(spacing);
        }
        // D_k = m_k d_k + l_k * sum_{q>k} m_q; lambda_ij = l_i D_j / D_i for i < j.
        let mut tail_mass = vec![0.0; n + 1];
        for k in (0..n).rev() {
            tail_mass[k] = tail_mass[k + 1] + links[k].mass;
        }
        let dk: Vec<f64> = (0..n)
            .map(|k| links[k].mass * links[k].com + l[k] * tail_mass[k + 1])
            .collect();
        let mut lambda = vec![0.0; n * n];
        for i in 0..n {
            for j in 0..n {
                lambda[i * n + j] = if i < j {
                    l[i] * dk[j] / dk[i]
                } else if i == j {
                    l[i]
                } else {
                    l[j]
                };
            }
        }
        // The plant's inertia coefficients M_jk (Eq. 7) are bounded by I_j + Σ m_k L², L the
        // longest length: when that bound is finite, so is every M_jk and first moment.
        let longest = links
            .iter()
            .map(|k| k.com)
            .chain(l.iter().copied())
            .fold(0.0f64, f64::max);
        let total_mass: f64 = links.iter().map(|k| k.mass).sum();
        let max_inertia = links.iter().map(|k| k.inertia).fold(0.0f64, f64::max);
        if !(max_inertia + total_mass * longest * longest).is_finite() {
            return Err(InputError::InvalidParameter {
                field: "robot.passive".into(),
                message: "the chain's inertia coefficients overflow f64; masses, lengths and inertias must be of physical size".into(),
            });
        }
        // Extreme link data (m d^2 overflowing, subnormal masses) can pass the checks above and
        // still give non-finite geometry: reject it here rather than hand NaN to the maps.
        for (k, &lk) in l.iter().enumerate() {
            if !(lk.is_finite() && lk > 0.0) {
                return Err(InputError::InvalidParameter {
                    field: format!("robot.passive[{k}]"),
                    message: format!(
                        "the derived joint spacing is {lk}; mass, com and inertia must be of physical size"
                    ),
                });
            }
        }
        if let Some(i) = lambda.iter().position(|v| !v.is_finite()) {
            return Err(InputError::InvalidParameter {
                field: format!("robot.passive[{}]", i / n),
                message: "the derived lambda is not finite; mass, com and inertia must be of physical size".into(),
            });
        }
        Ok(Robot { links, l, lambda, g0 })
    }

    /// The paper's robot (Section 7): two uniform 1 m rods of unit mass, with gravity `g0`.
    pub fn paper(g0: f64) -> Self {
        Robot::new(vec![PassiveLink::rod(1.0, 1.0), PassiveLink::rod(1.0, 1.0)], g0)
            .expect("the paper's robot satisfies the hinge condition")
    }

    /// Number of passive links n.
    pub fn n(&self) -> usize {
        self.links.len()
    }
    /// The physical link data.
    pub fn links(&self) -> &[PassiveLink] {
        &self.links
    }
    /// l_1..l_n (0-based slice); l_n is the last link's centre-of-percussion distance.
    pub fn l(&self) -> &[f64] {
        &self.l
    }
    /// lambda_ij with 0-based i, j (lambda_ii = l_i; for i > j it is l_j).
    pub fn lambda(&self, i: usize, j: usize) -> f64 {
        self.lambda[i * self.n() + j]
    }
    /// Gravity g0 in the plane of motion (m/s^2).
    pub fn g0(&self) -> f64 {
        self.g0
    }
    /// The parameters as one vector, [l_1..l_n, λ_ij row-major (n × n), g0]: the memory layout of
    /// the emitted C's `xynr_nN_params` struct, and the parameter input of the CasADi flat map
    /// `python/bench/casadi_flat_map.py` builds.
    pub fn param_vector(&self) -> Vec<f64> {
        [&self.l[..], &self.lambda[..], &[self.g0]].concat()
    }
    /// Same chain with another gravity.
    pub fn with_gravity(&self, g0: f64) -> std::result::Result<Self, InputError> {
        Robot::new(self.links.clone(), g0)
    }
}
