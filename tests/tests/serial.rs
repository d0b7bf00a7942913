//! A serial base's whole-robot joint torques (Newton–Euler arm plus the chain's reaction, with
//! q̈ from the redundancy rule) against an independent model of the same robot: the planar
//! multibody of tests/arm.rs, every body given only by where its centre of mass is and how it is
//! turned as functions of x = (q1..qm, θ1..θn), written here from the chain's geometry and
//! sharing no code with the runtime.
//!
//! Lagrange's equations in d'Alembert's form: M(x) = Σ_b m_b J_bᵀ J_b + I_b j_b j_bᵀ and
//! h(x, ẋ) = Σ_b J_bᵀ m_b (r̈_b⁰ + g0 ŷ) + j_b I_b φ̈_b⁰, with J_b, j_b forward-mode derivatives
//! (exact) and r̈_b⁰, φ̈_b⁰ the accelerations at ẍ = 0 (second-order dual numbers). With q̈ given,
//! the passive rows give θ̈ and the actuated rows τ.
//!
//! The same model checks a run: the RRR example's CSV torques, with its links' masses and without.

use nalgebra::{DMatrix, DVector};
use num_dual::{Dual2_64, Dual64, DualNum};
use rand::Rng;
use runtime::model::{
    default_axes, ArmLink, ChainPlant, JointType, Redundancy, SerialBase, SerialDynamics, SerialInertia, SerialJoint,
};
use xynr_tests::*;

/// The test's own description of the robot.
struct Model {
    /// (is revolute, link length or slide offset, slide axis angle) per actuated joint.
    joints: Vec<(bool, f64, f64)>,
    origin: [f64; 2],
    /// (mass, com, inertia) of each actuated body (P: mass only), when the arm has mass.
    arm: Option<Vec<(f64, f64, f64)>>,
    chain: Vec<(f64, f64, f64)>,
    spacing: Vec<f64>,
    g0: f64,
}

fn e<T: DualNum<f64> + Copy>(a: T) -> [T; 2] {
    [a.cos(), a.sin()]
}

impl Model {
    fn m(&self) -> usize {
        self.joints.len()
    }

    /// Every body's (mass, inertia) and (x, y, angle), and the base point, at coordinates x.
    #[allow(clippy::type_complexity)]
    fn bodies<T: DualNum<f64> + Copy>(&self, x: &[T]) -> (Vec<((f64, f64), [T; 3])>, [T; 2]) {
        let mut out = Vec::new();
        let mut point = self.origin.map(T::from);
        let mut turn = T::from(0.0);
        for (k, &(revolute, len, axis)) in self.joints.iter().enumerate() {
            let q = x[k];
            if revolute {
                turn += q;
                let u = e(turn);
                if let Some(arm) = &self.arm {
                    let (mass, com, inertia) = arm[k];
                    out.push(((mass, inertia), [point[0] + u[0] * com, point[1] + u[1] * com, turn]));
                }
                point = [point[0] + u[0] * len, point[1] + u[1] * len];
            } else {
                let u = e(turn + axis);
                point = [point[0] + u[0] * (q + len), point[1] + u[1] * (q + len)];
                if let Some(arm) = &self.arm {
                    out.push(((arm[k].0, 0.0), [point[0], point[1], turn]));
                }
            }
        }
        let base = point;
        let mut joint = base;
        for (k, &(mass, com, inertia)) in self.chain.iter().enumerate() {
            let th = x[self.m() + k];
            let u = e(th);
            out.push(((mass, inertia), [joint[0] + u[0] * com, joint[1] + u[1] * com, th]));
            joint = [joint[0] + u[0] * self.spacing[k], joint[1] + u[1] * self.spacing[k]];
        }
        (out, base)
    }

    /// M(x) and h(x, ẋ) of the module docs.
    fn equations(&self, x: &[f64], xd: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
        let dim = x.len();
        let (bodies, _) = self.bodies(x);
        let nb = bodies.len();
        let mut jac = vec![vec![[0.0; 3]; dim]; nb];
        for i in 0..dim {
            let xi: Vec<Dual64> = (0..dim)
                .map(|k| Dual64::new(x[k], if k == i { 1.0 } else { 0.0 }))
                .collect();
            for (b, (_, pose)) in self.bodies(&xi).0.iter().enumerate() {
                jac[b][i] = pose.map(|v| v.eps);
            }
        }
        let path: Vec<Dual2_64> = (0..dim).map(|k| Dual2_64::new(x[k], xd[k], 0.0)).collect();
        let acc0: Vec<[f64; 3]> = self.bodies(&path).0.iter().map(|(_, p)| p.map(|v| v.v2)).collect();
        let mut m = DMatrix::zeros(dim, dim);
        let mut h = DVector::zeros(dim);
        for (b, ((mass, inertia), _)) in bodies.iter().enumerate() {
            let w = [*mass, *mass, *inertia];
            let load = [acc0[b][0], acc0[b][1] + self.g0, acc0[b][2]];
            for i in 0..dim {
                for c in 0..3 {
                    h[i] += jac[b][i][c] * w[c] * load[c];
                    for k in 0..dim {
                        m[(i, k)] += jac[b][i][c] * w[c] * jac[b][k][c];
                    }
                }
            }
        }
        (m, h)
    }

    /// The base acceleration of the joint motion (q, q̇, q̈): Jq̈ + J̇q̇ from the model's own
    /// derivatives of the base point.
    fn base_acceleration(&self, q: &[f64], qd: &[f64], qdd: &[f64]) -> [f64; 2] {
        let m = self.m();
        let mut x: Vec<f64> = q.to_vec();
        x.extend(std::iter::repeat(0.0).take(self.chain.len()));
        let mut acc = [0.0; 2];
        for i in 0..m {
            let xi: Vec<Dual64> = (0..x.len())
                .map(|k| Dual64::new(x[k], if k == i { 1.0 } else { 0.0 }))
                .collect();
            let p = self.bodies(&xi).1;
            acc[0] += p[0].eps * qdd[i];
            acc[1] += p[1].eps * qdd[i];
        }
        let path: Vec<Dual2_64> = (0..x.len())
            .map(|k| Dual2_64::new(x[k], if k < m { qd[k] } else { 0.0 }, 0.0))
            .collect();
        let p = self.bodies(&path).1;
        [acc[0] + p[0].v2, acc[1] + p[1].v2]
    }

    /// τ for the joint motion (q, q̇, q̈) with the chain at (θ, θ̇).
    fn torques(&self, q: &[f64], qd: &[f64], qdd: &[f64], th: &[f64], thd: &[f64]) -> DVector<f64> {
        let (m, n) = (self.m(), self.chain.len());
        let x: Vec<f64> = q.iter().chain(th).copied().collect();
        let xd: Vec<f64> = qd.iter().chain(thd).copied().collect();
        let (mm, h) = self.equations(&x, &xd);
        let qdd = DVector::from_column_slice(qdd);
        let mtt = mm.view((m, m), (n, n)).into_owned();
        let rhs = -h.rows(m, n) - mm.view((m, 0), (n, m)) * &qdd;
        let thdd = mtt.cholesky().unwrap().solve(&rhs);
        mm.view((0, 0), (m, m)) * &qdd + mm.view((0, m), (m, n)) * &thdd + h.rows(0, m)
    }
}

/// A random chain of the given letters: R links 0.3..1.5 m, P offsets −0.5..0.5 m about the
/// default axes turned by up to 0.3 rad, a random origin.
fn random_chain(rng: &mut TestRng, letters: &str) -> Vec<(bool, f64, f64)> {
    let kinds: Vec<JointType> = letters
        .chars()
        .map(|c| JointType::from_letter(c).expect("R or P"))
        .collect();
    kinds
        .iter()
        .zip(default_axes(&kinds))
        .map(|(k, axis)| match k {
            JointType::Revolute => (true, rng.gen_range(0.3..1.5), 0.0),
            JointType::Prismatic => (false, rng.gen_range(-0.5..0.5), axis + rng.gen_range(-0.3..0.3)),
        })
        .collect()
}

const CHAINS: [&str; 6] = ["RRR", "RPR", "PRR", "RRRR", "PPR", "RRPRRR"];

/// τ equals the independent model's for random RRR, RPR, PRR, RRRR (and PPR, a six-joint
/// chain) bases, n = 1..4, with and without gravity and arm masses, under every redundancy
/// rule; the resolved q̈ reproduces the commanded base acceleration (the model's own Jq̈ + J̇q̇)
/// to 1e-10, and the whole robot's mass matrix and bias forces match.
#[test]
fn serial_torques_match_the_independent_whole_robot_model() {
    let mut rng = rng(32);
    let mut worst_tau = 0.0f64;
    let mut worst_acc = 0.0f64;
    let mut cases = 0;
    for letters in CHAINS {
        for n in 1..=4 {
            for trial in 0..12 {
                let g0 = if trial % 2 == 0 { 9.81 } else { 0.0 };
                let joints = random_chain(&mut rng, letters);
                let m = joints.len();
                let origin = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
                let rule = match trial % 3 {
                    0 => Redundancy::MinSpeed,
                    1 => Redundancy::JointCentre { gain: 0.8 },
                    _ => Redundancy::Orientation { gain: 1.5 },
                };
                let limits = Some((0..m).map(|_| [-2.0, 2.5]).collect());
                let base = SerialBase::new(
                    joints
                        .iter()
                        .map(|&(r, len, axis)| match r {
                            true => SerialJoint::revolute(len),
                            false => SerialJoint::prismatic(len, axis),
                        })
                        .collect(),
                    origin,
                    limits,
                    rule,
                )
                .unwrap();
                let massless = trial % 4 == 3;
                let arm: Vec<(f64, f64, f64)> = joints
                    .iter()
                    .map(|&(r, len, _)| {
                        let mass = rng.gen_range(0.5..5.0);
                        match r {
                            true => (
                                mass,
                                rng.gen_range(0.0..len),
                                mass * len * len * rng.gen_range(0.0..0.2),
                            ),
                            false => (mass, 0.0, 0.0),
                        }
                    })
                    .collect();
                let links = joints
                    .iter()
                    .zip(&arm)
                    .map(|(&(r, _, _), &(mass, com, inertia))| match r {
                        true => ArmLink::Revolute { mass, com, inertia },
                        false => ArmLink::Prismatic { mass },
                    })
                    .collect();
                let inertia = (!massless).then(|| SerialInertia::new(&base, links).unwrap());
                let robot = random_robot(&mut rng, n, g0);
                let model = Model {
                    joints: joints.clone(),
                    origin,
                    arm: (!massless).then_some(arm),
                    chain: robot.links().iter().map(|l| (l.mass, l.com, l.inertia)).collect(),
                    spacing: robot.l().to_vec(),
                    g0,
                };
                let q: Vec<f64> = (0..m).map(|_| rng.gen_range(-2.0..2.0)).collect();
                if base.check_regular(&q).map_or(true, |r| r < 0.05) {
                    continue;
                }
                let qd: Vec<f64> = (0..m).map(|_| rng.gen_range(-1.5..1.5)).collect();
                let th: Vec<f64> = (0..n).map(|_| rng.gen_range(-3.0..3.0)).collect();
                let thd: Vec<f64> = (0..n).map(|_| rng.gen_range(-2.0..2.0)).collect();
                let a = [rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0) + g0];
                let phi = base.end_angle(&q).unwrap();
                let end = Some([phi + 0.1, 0.3, -0.2]);
                let mut dynamics = SerialDynamics::new(base, inertia, ChainPlant::from_robot(&robot)).unwrap();
                let (qdd, tau) = match dynamics.torques(&q, &qd, &th, &thd, a, end) {
                    Ok(r) => r,
                    // the orientation task's own singular poses
                    Err(runtime::XynrError::Map(runtime::MapError::SerialSingularity { .. })) => continue,
                    Err(e) => panic!("{letters}, n = {n}: {e}"),
                };
                let acc = model.base_acceleration(&q, &qd, &qdd);
                for i in 0..2 {
                    let want = if i == 0 { a[0] } else { a[1] - g0 };
                    worst_acc = worst_acc.max((acc[i] - want).abs());
                    assert_relative_eq!(acc[i], want, epsilon = 1e-10, max_relative = 1e-10);
                }
                let want = model.torques(&q, &qd, &qdd, &th, &thd);
                let got = DVector::from_vec(tau);
                let rel = (&got - &want).amax() / want.amax().max(1.0);
                worst_tau = worst_tau.max(rel);
                assert!(
                    rel <= 1e-9,
                    "{letters}, n = {n}, trial {trial}: tau {got:?} vs independent {want:?} (relative {rel:.2e})"
                );
                let x: Vec<f64> = q.iter().chain(&th).copied().collect();
                let xd: Vec<f64> = qd.iter().chain(&thd).copied().collect();
                let (mm, h) = model.equations(&x, &xd);
                let got_m = dynamics.mass_matrix(&q, &th).unwrap();
                let got_h = dynamics.bias(&q, &qd, &th, &thd).unwrap();
                assert!(
                    (&got_m - &mm).amax() <= 1e-12 * mm.amax(),
                    "{letters}, n = {n}: mass matrix"
                );
                assert!(
                    (&got_h - &h).amax() <= 1e-11 * h.amax().max(1.0),
                    "{letters}, n = {n}: bias forces"
                );
                cases += 1;
            }
        }
    }
    assert!(cases >= 150, "only {cases} regular cases");
    println!(
        "{cases} cases: largest relative torque difference {worst_tau:.1e}, largest |Jq̈ + J̇q̇ − p̈| {worst_acc:.1e}"
    );
}

/// A run's CSV of `text` as (header, rows), its status "ok".
fn run_csv(text: &str) -> (runtime::Scenario, Vec<String>, Vec<Vec<f64>>) {
    let sc = runtime::Scenario::parse("arm-rrr-wrist-level.toml", text).unwrap();
    let mut csv = Vec::new();
    let summary = runtime::app::run(&runtime::resolve(&sc).unwrap(), runtime::Impl::Auto, &mut csv).unwrap();
    assert_eq!(summary.status(), "ok", "{:?}", summary.hint());
    let text = String::from_utf8(csv).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (sc, header, rows)
}

/// The test's model of a scenario's serial robot, the arm's masses as the file gives them.
fn scenario_model(sc: &runtime::Scenario) -> Model {
    let arm = sc.base.serial().expect("a serial base");
    Model {
        joints: arm
            .base
            .joints()
            .iter()
            .map(|j| (j.kind == JointType::Revolute, j.link, j.axis))
            .collect(),
        origin: arm.base.origin(),
        arm: arm.inertia.as_ref().map(|i| {
            i.links()
                .iter()
                .map(|l| match *l {
                    ArmLink::Revolute { mass, com, inertia } => (mass, com, inertia),
                    ArmLink::Prismatic { mass } => (mass, 0.0, 0.0),
                })
                .collect()
        }),
        chain: sc.robot.links().iter().map(|l| (l.mass, l.com, l.inertia)).collect(),
        spacing: sc.robot.l().to_vec(),
        g0: sc.robot.g0(),
    }
}

/// Every row's joint state (q, q̇, q̈) and chain state (θ, θ̇): q from the CSV, q̇ and q̈ by the
/// base's redundancy rule from the row's base velocity and commanded acceleration (checked
/// against the model's own Jq̈ + J̇q̇), with the row's tau1..taum.
type RowState = (Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>);

fn row_states(sc: &runtime::Scenario, model: &Model, header: &[String], rows: &[Vec<f64>]) -> Vec<RowState> {
    let arm = sc.base.serial().unwrap();
    let (m, n, g0) = (arm.base.m(), sc.robot.n(), sc.robot.g0());
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let cols = |stem: &str, k: usize| (1..=k).map(|i| col(&format!("{stem}{i}"))).collect::<Vec<_>>();
    let (cq, ctau, cth, cdth) = (cols("q", m), cols("tau", m), cols("th", n), cols("dth", n));
    let end = arm.phi.map(|phi| [phi, 0.0, 0.0]);
    rows.iter()
        .map(|r| {
            let pick = |c: &[usize]| c.iter().map(|&k| r[k]).collect::<Vec<f64>>();
            let q = pick(&cq);
            let qd = arm.base.rates(&q, [r[col("dx0")], r[col("dy0")]], end).unwrap();
            let pdd = [r[col("ax")], r[col("ay")] - g0];
            let qdd = arm.base.accelerations(&q, &qd, pdd, end).unwrap();
            let acc = model.base_acceleration(&q, &qd, &qdd);
            for i in 0..2 {
                assert_relative_eq!(acc[i], pdd[i], epsilon = 1e-9, max_relative = 1e-9);
            }
            (q, qd, qdd, pick(&cth), pick(&cdth), pick(&ctau))
        })
        .collect()
}

/// The RRR example (scenarios/arm-rrr-wrist-level.toml, with its links' masses): every row's
/// tau1..tau3 equal the independent whole-robot model's torques at the row's joint and chain
/// state to 1e-9 relative, and the masses matter (the massless arm's torques differ).
#[test]
fn csv_torques_of_the_massive_rrr_example_match_the_independent_model() {
    let text = include_str!("../../scenarios/arm-rrr-wrist-level.toml");
    let (sc, header, rows) = run_csv(text);
    let model = scenario_model(&sc);
    assert!(model.arm.is_some(), "the example gives its links' masses");
    let mut massless = scenario_model(&sc);
    massless.arm = None;
    let (mut worst, mut smallest_gap) = (0.0f64, f64::INFINITY);
    for (q, qd, qdd, th, thd, tau) in row_states(&sc, &model, &header, &rows) {
        let want = model.torques(&q, &qd, &qdd, &th, &thd);
        let got = DVector::from_vec(tau);
        let rel = (&got - &want).amax() / want.amax();
        worst = worst.max(rel);
        assert!(rel <= 1e-9, "{got:?} vs independent {want:?} (relative {rel:.2e})");
        let jt_f = massless.torques(&q, &qd, &qdd, &th, &thd);
        smallest_gap = smallest_gap.min((&got - &jt_f).amax() / want.amax());
    }
    assert!(
        smallest_gap > 1e-2,
        "the links' masses change every row's torques ({smallest_gap:.1e})"
    );
    println!(
        "{} rows: largest relative difference of the CSV's torques {worst:.1e}; the massless arm's differ by at least {smallest_gap:.1e} relative",
        rows.len()
    );
}

/// Without the joint tables the example's torques are the massless arm's, Jᵀ (fx, fy), as
/// before the masses were read: J from the independent model, every row to 1e-9 relative.
#[test]
fn csv_torques_of_the_massless_rrr_example_are_jt_f() {
    let text: String = include_str!("../../scenarios/arm-rrr-wrist-level.toml")
        .lines()
        .filter(|l| !(l.starts_with("joint") && l.contains("mass")))
        .map(|l| format!("{l}\n"))
        .collect();
    let (sc, header, rows) = run_csv(&text);
    assert!(sc.base.serial().unwrap().inertia.is_none());
    let model = scenario_model(&sc);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    for ((q, qd, qdd, th, thd, tau), r) in row_states(&sc, &model, &header, &rows).into_iter().zip(&rows) {
        let f = [r[col("fx")], r[col("fy")]];
        let m = q.len();
        // column k of J: the base acceleration of q̈ = e_k at rest
        let jt_f: Vec<f64> = (0..m)
            .map(|k| {
                let e: Vec<f64> = (0..m).map(|i| f64::from(u8::from(i == k))).collect();
                let jk = model.base_acceleration(&q, &vec![0.0; m], &e);
                jk[0] * f[0] + jk[1] * f[1]
            })
            .collect();
        let got = DVector::from_vec(tau);
        let scale = got.amax();
        for k in 0..m {
            assert!(
                (got[k] - jt_f[k]).abs() <= 1e-9 * scale,
                "tau{}: {} vs J^T F {}",
                k + 1,
                got[k],
                jt_f[k]
            );
        }
        // and the independent whole robot with a massless arm agrees
        let want = model.torques(&q, &qd, &qdd, &th, &thd);
        assert!((&got - &want).amax() <= 1e-9 * want.amax());
    }
}
