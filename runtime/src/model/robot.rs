//! The passive chain's physical data and the derived hinge geometry l_i and lambda_ij (Eqs. 12-13, docs/math.md).

use crate::error::InputError;
use crate::validate::field_positive;

/// Shortest uniform rod a passive link may be (m). Below it the link is not a pendulum any
/// integrator can follow at the output rate: its swing time sqrt(l/|a|) at |a| = 10 m/s² is
/// under 0.3 ms, so the closed loop's angle dynamics run orders of magnitude faster than the
/// plan (a rod of 1e-12 m swings in 0.3 µs), and the flat output CP_n sits on the joint to
/// within the rounding of the base coordinates.
pub const MIN_LINK_LENGTH: f64 = 1e-6;

/// Closest a link's centre of mass may lie to its joint (m): the shortest rod's, so that
/// [`Robot::new`] refuses exactly the links a rod shorter than [`MIN_LINK_LENGTH`] would give.
const MIN_COM: f64 = MIN_LINK_LENGTH / 2.0;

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

/// A passive link as a scenario's `[[robot.passive]]` entry or a Python `Robot`'s dict gives
/// it: `mass`, `com`, `inertia` and optionally `length` (the joint spacing), or the shorthand
/// `rod` (a uniform rod of that length, with `mass`, 1 kg unless given). The one constructor
/// of both front ends, so that they refuse the same links with the same messages.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct LinkSpec {
    pub mass: Option<f64>,
    pub com: Option<f64>,
    pub inertia: Option<f64>,
    pub length: Option<f64>,
    pub rod: Option<f64>,
}

impl LinkSpec {
    /// Link `k` (0-based; errors name `robot.passive[k].FIELD`). Refuses what only the written
    /// form shows: a missing field, a rod given with `com` or `inertia`, a rod that is not
    /// positive or shorter than [`MIN_LINK_LENGTH`]. The values themselves are checked where
    /// every link is, in [`Robot::new`].
    pub fn link(&self, k: usize) -> Result<PassiveLink, InputError> {
        let f = |name: &str| format!("robot.passive[{k}].{name}");
        let invalid = |name: &str, message: String| InputError::InvalidParameter {
            field: f(name),
            message,
        };
        if let Some(rod) = self.rod {
            field_positive(&f("rod"), rod)?;
            if rod < MIN_LINK_LENGTH {
                return Err(invalid("rod", too_short(rod, MIN_LINK_LENGTH, "a length")));
            }
            for (name, v) in [("com", self.com), ("inertia", self.inertia)] {
                if v.is_some() {
                    return Err(invalid(
                        name,
                        "a rod fixes com = L/2 and inertia = m L^2/12; remove this key or the `rod` shorthand".into(),
                    ));
                }
            }
            let mut link = PassiveLink::rod(rod, self.mass.unwrap_or(1.0));
            if self.length.is_some() {
                link.spacing = self.length;
            }
            return Ok(link);
        }
        let need = |name: &str, v: Option<f64>| {
            v.ok_or_else(|| {
                invalid(
                    name,
                    "missing; give mass, com and inertia, or the shorthand `rod = LENGTH`".into(),
                )
            })
        };
        Ok(PassiveLink {
            mass: need("mass", self.mass)?,
            com: need("com", self.com)?,
            inertia: need("inertia", self.inertia)?,
            spacing: self.length,
        })
    }
}

/// Why a length `v` under `min` is refused, and what to give instead (`what`).
fn too_short(v: f64, min: f64, what: &str) -> String {
    format!("{v:e} m is shorter than {min:e} m: such a link swings faster than 0.3 ms (sqrt(l/|a|) at 10 m/s^2) and is not a physical pendulum the tracker can follow; use {what} of at least {min:e} m")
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
    /// Validates the links (finite, positive, the centre of mass at least half of
    /// [`MIN_LINK_LENGTH`] from the joint, hinged at centres of percussion) and derives l, lambda.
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
            if link.com < MIN_COM {
                return Err(InputError::InvalidParameter {
                    field: format!("robot.passive[{k}].com"),
                    message: too_short(link.com, MIN_COM, "a centre of mass"),
                });
            }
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

#[cfg(test)]
mod tests {
    use super::*;

    fn link(com: f64) -> PassiveLink {
        PassiveLink {
            mass: 1.0,
            com,
            inertia: com * com / 3.0,
            spacing: None,
        }
    }

    #[test]
    fn robot_new_refuses_a_centre_of_mass_closer_than_the_shortest_rods() {
        // the boundary is the shortest rod's own centre of mass, exactly
        assert_eq!(PassiveLink::rod(MIN_LINK_LENGTH, 1.0).com, MIN_COM);
        assert!(Robot::new(vec![PassiveLink::rod(MIN_LINK_LENGTH, 1.0)], 0.0).is_ok());
        assert!(Robot::new(vec![link(MIN_COM)], 0.0).is_ok());
        let e = Robot::new(vec![link(1.0), link(MIN_COM * 0.999)], 9.81).unwrap_err();
        let InputError::InvalidParameter { field, message } = &e else {
            panic!("{e:?}")
        };
        assert_eq!(field, "robot.passive[1].com");
        assert!(
            message.contains("shorter than 5e-7 m") && message.contains("pendulum"),
            "{e}"
        );
        // a link built directly (not from a written rod) is refused by the same rule
        let rod = PassiveLink::rod(1e-9, 1.0);
        assert!(Robot::new(vec![rod], 0.0)
            .unwrap_err()
            .to_string()
            .starts_with("robot.passive[0].com: "));
    }

    #[test]
    fn link_spec_names_the_field_that_was_written() {
        let rod = |l: f64| LinkSpec {
            rod: Some(l),
            ..LinkSpec::default()
        };
        let e = rod(1e-9).link(2).unwrap_err().to_string();
        assert_eq!(
            e,
            "robot.passive[2].rod: 1e-9 m is shorter than 1e-6 m: such a link swings faster than 0.3 ms (sqrt(l/|a|) at 10 m/s^2) and is not a physical pendulum the tracker can follow; use a length of at least 1e-6 m"
        );
        assert_eq!(rod(1.0).link(0).unwrap(), PassiveLink::rod(1.0, 1.0));
        assert!(rod(-1.0)
            .link(0)
            .unwrap_err()
            .to_string()
            .contains("rod: must be positive"));
        let both = LinkSpec {
            com: Some(0.5),
            ..rod(1.0)
        };
        assert!(both
            .link(0)
            .unwrap_err()
            .to_string()
            .starts_with("robot.passive[0].com: a rod fixes"));
        let partial = LinkSpec {
            mass: Some(1.0),
            com: Some(0.5),
            ..LinkSpec::default()
        };
        assert_eq!(
            partial.link(1).unwrap_err().to_string(),
            "robot.passive[1].inertia: missing; give mass, com and inertia, or the shorthand `rod = LENGTH`"
        );
    }
}
