//! Tests of the serial chain's joint torques in dual numbers ([`SerialDynamics::arm_torques_of`]):
//! the f64 route is the pre-generic code to the bit, and the derivatives are the torques' own
//! (central differences), with and without the arm's masses.

use crate::model::arm::ArmLink;
use crate::model::plant::ChainPlant;
use crate::model::robot::Robot;
use crate::model::serial::{default_axes, JointType, Redundancy, SerialBase, SerialJoint};
use crate::model::serial_dynamics::{SerialDynamics, SerialInertia};
use approx::assert_relative_eq;
use nalgebra::SVector;
use num_dual::{Derivative, Dual64, DualSVec64};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The chains the issue names, and a long mixed one.
const CHAINS: [&str; 7] = ["RRR", "RPR", "PRR", "RRRR", "PPR", "RRRRRR", "PRPRRP"];

/// A random chain of `letters` with a random origin; with `masses`, random link inertia (centre
/// of mass anywhere on the link).
fn dynamics(letters: &str, rng: &mut ChaCha8Rng, masses: bool) -> SerialDynamics {
    let kinds: Vec<JointType> = letters.chars().map(|c| JointType::from_letter(c).unwrap()).collect();
    let joints: Vec<SerialJoint> = kinds
        .iter()
        .zip(default_axes(&kinds))
        .map(|(k, ax)| match k {
            JointType::Revolute => SerialJoint::revolute(rng.gen_range(0.3..1.5)),
            JointType::Prismatic => SerialJoint::prismatic(rng.gen_range(-0.5..0.5), ax + rng.gen_range(-0.3..0.3)),
        })
        .collect();
    let links = joints
        .iter()
        .map(|j| match j.kind {
            JointType::Revolute => ArmLink::Revolute {
                mass: rng.gen_range(0.2..4.0),
                com: rng.gen_range(0.0..=j.link),
                inertia: rng.gen_range(0.0..0.5),
            },
            JointType::Prismatic => ArmLink::Prismatic {
                mass: rng.gen_range(0.2..4.0),
            },
        })
        .collect();
    let origin = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
    let base = SerialBase::new(joints, origin, None, Redundancy::MinSpeed).unwrap();
    let inertia = masses.then(|| SerialInertia::new(&base, links).unwrap());
    SerialDynamics::new(base, inertia, ChainPlant::from_robot(&Robot::paper(9.81))).unwrap()
}

/// A random joint state (q, q̇, q̈), gravity and tip load.
fn state(m: usize, rng: &mut ChaCha8Rng) -> ([Vec<f64>; 3], f64, [f64; 2]) {
    let mut v = |r: f64| (0..m).map(|_| rng.gen_range(-r..r)).collect::<Vec<f64>>();
    let x = [v(2.5), v(2.0), v(5.0)];
    (
        x,
        rng.gen_range(0.0..12.0),
        [rng.gen_range(-20.0..20.0), rng.gen_range(-20.0..20.0)],
    )
}

/// The f64 Newton–Euler as it was written before the forward pass and the backward pass became
/// generic, kept verbatim (up to reading the base through its accessors) as the reference the
/// generic code must reproduce to the bit.
fn pre_generic_torques(dy: &SerialDynamics, q: &[f64], qd: &[f64], qdd: &[f64], g0: f64, tip: [f64; 2]) -> Vec<f64> {
    let base = dy.base();
    let m = base.m();
    // the forward pass
    let perp = |v: [f64; 2]| [-v[1], v[0]];
    let o = base.origin();
    let mut point = [[o[0], 0.0, 0.0], [o[1], 0.0, 0.0]];
    let mut angle = [0.0; 3];
    let mut frames = Vec::with_capacity(m);
    for (k, j) in base.joints().iter().enumerate() {
        let pivot = point;
        let (u, r, slide) = match j.kind {
            JointType::Revolute => {
                angle = [angle[0] + q[k], angle[1] + qd[k], angle[2] + qdd[k]];
                let (s, c) = angle[0].sin_cos();
                ([c, s], [c * j.link, s * j.link], [0.0, 0.0])
            }
            JointType::Prismatic => {
                let (s, c) = (angle[0] + j.axis).sin_cos();
                let d = q[k] + j.link;
                ([c, s], [c * d, s * d], [qd[k], qdd[k]])
            }
        };
        let [w, al] = [angle[1], angle[2]];
        let (pu, pr) = (perp(u), perp(r));
        for i in 0..2 {
            point[i][0] = pivot[i][0] + r[i];
            point[i][1] = pivot[i][1] + slide[0] * u[i] + w * pr[i];
            point[i][2] = pivot[i][2] + slide[1] * u[i] + 2.0 * w * slide[0] * pu[i] + al * pr[i] - w * w * r[i];
        }
        frames.push((pivot, point, angle, u));
    }
    // the backward pass
    let cross = |r: [f64; 2], f: [f64; 2]| r[0] * f[1] - r[1] * f[0];
    let last = frames[m - 1].1;
    let p = [last[0][0], last[1][0]];
    let mut force = tip;
    let mut moment = cross(p, tip);
    let mut tau = vec![0.0; m];
    for k in (0..m).rev() {
        let (fp, fe, fa, fu) = frames[k];
        if let Some(arm) = dy.inertia() {
            let (mass, r, acc, spin) = match arm.links()[k] {
                ArmLink::Revolute { mass, com, inertia } => {
                    let (u, [w, al]) = (fu, [fa[1], fa[2]]);
                    let r = [fp[0][0] + com * u[0], fp[1][0] + com * u[1]];
                    let acc = [
                        fp[0][2] - al * com * u[1] - w * w * com * u[0],
                        fp[1][2] + al * com * u[0] - w * w * com * u[1],
                    ];
                    (mass, r, acc, inertia * al)
                }
                ArmLink::Prismatic { mass } => (mass, [fe[0][0], fe[1][0]], [fe[0][2], fe[1][2]], 0.0),
            };
            let load = [mass * acc[0], mass * (acc[1] + g0)];
            force = [force[0] + load[0], force[1] + load[1]];
            moment += cross(r, load) + spin;
        }
        let pivot = [fp[0][0], fp[1][0]];
        tau[k] = match base.joints()[k].kind {
            JointType::Revolute => moment - cross(pivot, force),
            JointType::Prismatic => force[0] * fu[0] + force[1] * fu[1],
        };
    }
    tau
}

/// The f64 torques are the pre-generic code's to the bit, and so are the real parts of the
/// optimiser's two dual types, on random chains with and without masses.
#[test]
fn f64_and_real_parts_are_the_pre_generic_torques_to_the_bit() {
    let mut rng = ChaCha8Rng::seed_from_u64(3201);
    let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<u64>>();
    for letters in CHAINS {
        for masses in [true, false] {
            for _ in 0..40 {
                let dy = dynamics(letters, &mut rng, masses);
                let ([q, qd, qdd], g0, tip) = state(dy.base().m(), &mut rng);
                let want = pre_generic_torques(&dy, &q, &qd, &qdd, g0, tip);
                assert_eq!(bits(&dy.arm_torques(&q, &qd, &qdd, g0, tip)), bits(&want), "{letters}");
                let d = |v: &[f64]| v.iter().map(|&x| Dual64::new(x, 1.0)).collect::<Vec<_>>();
                let dual = dy.arm_torques_of(&d(&q), &d(&qd), &d(&qdd), g0, tip.map(|x| Dual64::new(x, 1.0)));
                assert_eq!(
                    bits(&dual.iter().map(|x| x.re).collect::<Vec<_>>()),
                    bits(&want),
                    "{letters}"
                );
                let lane = |x: f64| DualSVec64::<8>::new(x, Derivative::some(SVector::from_element(1.0)));
                let l = |v: &[f64]| v.iter().map(|&x| lane(x)).collect::<Vec<_>>();
                let lanes = dy.arm_torques_of(&l(&q), &l(&qd), &l(&qdd), g0, tip.map(lane));
                assert_eq!(
                    bits(&lanes.iter().map(|x| x.re).collect::<Vec<_>>()),
                    bits(&want),
                    "{letters}"
                );
            }
        }
    }
}

/// The joint state and tip load moved by s along one direction.
struct Line {
    x: [Vec<f64>; 3],
    dx: [Vec<f64>; 3],
    tip: [f64; 2],
    dtip: [f64; 2],
}

impl Line {
    fn at(&self, s: f64) -> ([Vec<f64>; 3], [f64; 2]) {
        let x = [0, 1, 2].map(|i| self.x[i].iter().zip(&self.dx[i]).map(|(a, b)| a + s * b).collect());
        (x, [0, 1].map(|i| self.tip[i] + s * self.dtip[i]))
    }

    /// Richardson-extrapolated central differences of `f` at s = 0 (truncation O(h⁴)).
    fn derivative(&self, f: impl Fn([Vec<f64>; 3], [f64; 2]) -> Vec<f64>, h: f64) -> Vec<f64> {
        let d = |h: f64| {
            let ((xa, ta), (xb, tb)) = (self.at(h), self.at(-h));
            let (a, b) = (f(xa, ta), f(xb, tb));
            a.iter().zip(&b).map(|(a, b)| (a - b) / (2.0 * h)).collect::<Vec<f64>>()
        };
        let (p, q) = (d(h), d(h / 2.0));
        p.iter().zip(&q).map(|(p, q)| (4.0 * q - p) / 3.0).collect()
    }
}

/// Eight random lines through one random state.
fn lines(m: usize, rng: &mut ChaCha8Rng) -> (Vec<Line>, f64) {
    let ([q, qd, qdd], g0, tip) = state(m, rng);
    let out = (0..8)
        .map(|_| {
            let ([a, b, c], _, dtip) = state(m, rng);
            Line {
                x: [q.clone(), qd.clone(), qdd.clone()],
                dx: [a, b, c],
                tip,
                dtip,
            }
        })
        .collect();
    (out, g0)
}

/// The derivatives of the torques along eight random directions of (q, q̇, q̈, tip), carried by
/// [`Dual64`] one at a time and by `DualSVec64<8>` all at once, equal central differences of
/// the f64 torques to 1e-8 (relative to the torques' scale), on random RRR, RPR, PRR, RRRR and
/// longer chains with masses; and the two dual types agree to rounding.
#[test]
fn dual_derivatives_match_central_differences() {
    let mut rng = ChaCha8Rng::seed_from_u64(3202);
    let mut worst = 0.0f64;
    for letters in CHAINS {
        for masses in [true, false] {
            for _ in 0..10 {
                let dy = dynamics(letters, &mut rng, masses);
                let m = dy.base().m();
                let (lines, g0) = lines(m, &mut rng);
                let seed = |k: usize, i: usize| -> Vec<DualSVec64<8>> {
                    (0..m)
                        .map(|j| {
                            let eps = SVector::<f64, 8>::from_fn(|l, _| lines[l].dx[i][j]);
                            DualSVec64::new(lines[k].x[i][j], Derivative::some(eps))
                        })
                        .collect()
                };
                let tip_lanes = [0, 1].map(|c| {
                    let eps = SVector::<f64, 8>::from_fn(|l, _| lines[l].dtip[c]);
                    DualSVec64::new(lines[0].tip[c], Derivative::some(eps))
                });
                let lanes = dy.arm_torques_of(&seed(0, 0), &seed(0, 1), &seed(0, 2), g0, tip_lanes);
                for (l, line) in lines.iter().enumerate() {
                    let d = |i: usize| -> Vec<Dual64> {
                        (0..m).map(|j| Dual64::new(line.x[i][j], line.dx[i][j])).collect()
                    };
                    let tip = [0, 1].map(|c| Dual64::new(line.tip[c], line.dtip[c]));
                    let dual = dy.arm_torques_of(&d(0), &d(1), &d(2), g0, tip);
                    let fd = line.derivative(|[q, qd, qdd], tip| dy.arm_torques(&q, &qd, &qdd, g0, tip), 1e-3);
                    let scale = 1.0 + dual.iter().map(|t| t.re.abs() + t.eps.abs()).fold(0.0, f64::max);
                    for j in 0..m {
                        let lane = lanes[j].eps.unwrap_generic(nalgebra::Const::<8>, nalgebra::U1)[l];
                        worst = worst.max((dual[j].eps - fd[j]).abs() / scale);
                        assert_relative_eq!(dual[j].eps, fd[j], epsilon = 1e-8 * scale);
                        assert_relative_eq!(lane, dual[j].eps, epsilon = 1e-13 * scale);
                    }
                }
            }
        }
    }
    println!("largest |dτ (dual) − dτ (central differences)| / scale: {worst:.2e}");
}

/// A massless arm's torques are Jᵀ F (the tip load through the Jacobian), and so are their
/// derivatives: the dual torques against central differences of Jᵀ F along random directions.
#[test]
fn a_massless_arm_carries_its_tip_load_through_the_jacobian() {
    let mut rng = ChaCha8Rng::seed_from_u64(3203);
    let jt_f = |dy: &SerialDynamics, q: &[f64], f: [f64; 2]| -> Vec<f64> {
        let j = dy.base().jacobian(q).unwrap();
        (0..q.len()).map(|k| j[(0, k)] * f[0] + j[(1, k)] * f[1]).collect()
    };
    for letters in CHAINS {
        for _ in 0..20 {
            let dy = dynamics(letters, &mut rng, false);
            let m = dy.base().m();
            let (lines, g0) = lines(m, &mut rng);
            let line = &lines[0];
            let d = |i: usize| -> Vec<Dual64> { (0..m).map(|j| Dual64::new(line.x[i][j], line.dx[i][j])).collect() };
            let tip = [0, 1].map(|c| Dual64::new(line.tip[c], line.dtip[c]));
            let tau = dy.arm_torques_of(&d(0), &d(1), &d(2), g0, tip);
            let want = jt_f(&dy, &line.x[0], line.tip);
            let dwant = line.derivative(|[q, _, _], f| jt_f(&dy, &q, f), 1e-3);
            let scale = 1.0 + want.iter().chain(&dwant).map(|v| v.abs()).fold(0.0, f64::max);
            for j in 0..m {
                assert_relative_eq!(tau[j].re, want[j], epsilon = 1e-12 * scale);
                assert_relative_eq!(tau[j].eps, dwant[j], epsilon = 1e-8 * scale);
            }
        }
    }
}
