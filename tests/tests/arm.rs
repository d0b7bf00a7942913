//! The whole robot's joint torques (arm with mass plus passive chain) against an independent
//! model of the same robot: a generic planar multibody, each body given only by where its
//! centre of mass is and how it is turned as functions of the generalised coordinates
//! x = (q1, q2, θ1..θn), written here from the geometry and sharing no code with the runtime.
//!
//! Its equations of motion are Lagrange's, in d'Alembert's form: with r_b(x), φ_b(x) a body's
//! centre of mass and angle,
//!   M(x) = Σ_b m_b J_bᵀ J_b + I_b j_b j_bᵀ,   h(x, ẋ) = Σ_b J_bᵀ m_b (r̈_b⁰ + g0 ŷ) + j_b I_b φ̈_b⁰,
//! where J_b = ∂r_b/∂x and j_b = ∂φ_b/∂x are forward-mode derivatives (exact), and r̈_b⁰, φ̈_b⁰ the
//! accelerations at ẍ = 0, the second derivative of r_b(x + s ẋ) in s (exact, second-order
//! dual numbers). The torques follow from M ẍ + h = (τ, 0): q̈ from the base point's own
//! kinematics, θ̈ from the passive rows, τ from the actuated ones.

use nalgebra::{DMatrix, DVector, Matrix2, Vector2};
use num_dual::{Dual2_64, Dual64, DualNum};
use rand::Rng;
use runtime::model::{ArmDynamics, ArmInertia, ArmLink, Base, BaseKind, ChainPlant, Elbow};
use xynr_tests::*;

/// One rigid body of the planar multibody: mass and inertia about its centre of mass.
#[derive(Clone, Copy)]
struct Body {
    mass: f64,
    inertia: f64,
}

/// The test's own description of the robot: the base's geometry, the arm's bodies (empty for a
/// massless arm) and the chain's links.
struct Model {
    kind: BaseKind,
    origin: [f64; 2],
    /// (mass, com, inertia) of the two actuated links, when they have mass.
    arm: Option<[(f64, f64, f64); 2]>,
    /// (mass, com, inertia) of the passive links and the joint spacings l_1..l_n.
    chain: Vec<(f64, f64, f64)>,
    spacing: Vec<f64>,
    g0: f64,
}

fn e<T: DualNum<f64> + Copy>(a: T) -> [T; 2] {
    [a.cos(), a.sin()]
}

impl Model {
    fn n(&self) -> usize {
        self.chain.len()
    }

    /// The base point of the first passive joint.
    fn base_point<T: DualNum<f64> + Copy>(&self, q: [T; 2]) -> [T; 2] {
        let o = self.origin;
        let p = match self.kind {
            BaseKind::RR { a1, a2, .. } => {
                let (u, v) = (e(q[0]), e(q[0] + q[1]));
                [u[0] * a1 + v[0] * a2, u[1] * a1 + v[1] * a2]
            }
            BaseKind::RP => {
                let u = e(q[0]);
                [u[0] * q[1], u[1] * q[1]]
            }
            BaseKind::PR { a, .. } => {
                let u = e(q[1]);
                [q[0] + u[0] * a, u[1] * a]
            }
            BaseKind::PP => q,
        };
        [p[0] + o[0], p[1] + o[1]]
    }

    /// Every body's (mass, inertia) and (x, y, φ) at coordinates x.
    fn bodies<T: DualNum<f64> + Copy>(&self, x: &[T]) -> Vec<(Body, [T; 3])> {
        let q = [x[0], x[1]];
        let o = self.origin.map(T::from);
        let zero = T::from(0.0);
        let mut out = Vec::new();
        if let Some([(m1, c1, i1), (m2, c2, i2)]) = self.arm {
            let b = |mass, inertia| Body { mass, inertia };
            match self.kind {
                BaseKind::RR { a1, .. } => {
                    let (u, v) = (e(q[0]), e(q[0] + q[1]));
                    out.push((b(m1, i1), [o[0] + u[0] * c1, o[1] + u[1] * c1, q[0]]));
                    out.push((
                        b(m2, i2),
                        [o[0] + u[0] * a1 + v[0] * c2, o[1] + u[1] * a1 + v[1] * c2, q[0] + q[1]],
                    ));
                }
                BaseKind::RP => {
                    let u = e(q[0]);
                    out.push((b(m1, i1), [o[0] + u[0] * c1, o[1] + u[1] * c1, q[0]]));
                    let p = self.base_point(q);
                    out.push((b(m2, 0.0), [p[0], p[1], q[0]]));
                }
                BaseKind::PR { .. } => {
                    out.push((b(m1, 0.0), [o[0] + q[0], o[1], zero]));
                    let v = e(q[1]);
                    out.push((b(m2, i2), [o[0] + q[0] + v[0] * c2, o[1] + v[1] * c2, q[1]]));
                }
                BaseKind::PP => {
                    out.push((b(m1, 0.0), [o[0] + q[0], o[1], zero]));
                    out.push((b(m2, 0.0), [o[0] + q[0], o[1] + q[1], zero]));
                }
            }
        }
        // the chain: link k's centre of mass is p + Σ_{j<k} l_j e_j + d_k e_k
        let mut joint = self.base_point(q);
        for (k, &(mass, com, inertia)) in self.chain.iter().enumerate() {
            let th = x[2 + k];
            let u = e(th);
            out.push((
                Body { mass, inertia },
                [joint[0] + u[0] * com, joint[1] + u[1] * com, th],
            ));
            joint = [joint[0] + u[0] * self.spacing[k], joint[1] + u[1] * self.spacing[k]];
        }
        out
    }

    /// M(x) and h(x, ẋ) of the module docs.
    fn equations(&self, x: &[f64], xd: &[f64]) -> (DMatrix<f64>, DVector<f64>) {
        let dim = x.len();
        let nb = self.bodies(x).len();
        // Jacobian columns: one forward-mode pass per coordinate
        let mut jac = vec![vec![[0.0; 3]; dim]; nb];
        for i in 0..dim {
            let xi: Vec<Dual64> = (0..dim)
                .map(|k| Dual64::new(x[k], if k == i { 1.0 } else { 0.0 }))
                .collect();
            for (b, (_, pose)) in self.bodies(&xi).iter().enumerate() {
                jac[b][i] = pose.map(|v| v.eps);
            }
        }
        // accelerations at ẍ = 0: d²/ds² of the pose along x + s ẋ
        let path: Vec<Dual2_64> = (0..dim).map(|k| Dual2_64::new(x[k], xd[k], 0.0)).collect();
        let acc0: Vec<[f64; 3]> = self.bodies(&path).iter().map(|(_, p)| p.map(|v| v.v2)).collect();
        let mut m = DMatrix::zeros(dim, dim);
        let mut h = DVector::zeros(dim);
        for (b, (body, _)) in self.bodies(x).iter().enumerate() {
            let w = [body.mass, body.mass, body.inertia];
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

    /// τ for joints (q, q̇), chain (θ, θ̇) and base acceleration a = (ẍ0, ÿ0 + g0).
    fn torques(&self, q: [f64; 2], qd: [f64; 2], th: &[f64], thd: &[f64], a: [f64; 2]) -> Vector2<f64> {
        let n = self.n();
        // q̈ from p̈ = J q̈ + (J̇ q̇) with J and J̇ q̇ from the base point's own derivatives
        let mut jp = Matrix2::zeros();
        for i in 0..2 {
            let qi = [0, 1].map(|k| Dual64::new(q[k], if k == i { 1.0 } else { 0.0 }));
            let p = self.base_point(qi);
            jp[(0, i)] = p[0].eps;
            jp[(1, i)] = p[1].eps;
        }
        let p2 = self.base_point([0, 1].map(|k| Dual2_64::new(q[k], qd[k], 0.0)));
        let pdd = Vector2::new(a[0], a[1] - self.g0);
        let qdd = jp.lu().solve(&(pdd - Vector2::new(p2[0].v2, p2[1].v2))).unwrap();
        let x: Vec<f64> = q.iter().chain(th).copied().collect();
        let xd: Vec<f64> = qd.iter().chain(thd).copied().collect();
        let (m, h) = self.equations(&x, &xd);
        // passive rows: M_θθ θ̈ = −h_θ − M_θq q̈
        let mtt = m.view((2, 2), (n, n)).into_owned();
        let rhs = -h.rows(2, n) - m.view((2, 0), (n, 2)) * qdd;
        let thdd = mtt.cholesky().unwrap().solve(&rhs);
        let tau = m.view((0, 0), (2, 2)) * qdd + m.view((0, 2), (2, n)) * &thdd + h.rows(0, 2);
        Vector2::new(tau[0], tau[1])
    }
}

/// A random base of each kind with a random origin.
fn random_base(rng: &mut TestRng, kind: usize) -> Base {
    let elbow = if rng.gen_bool(0.5) { Elbow::Left } else { Elbow::Right };
    let kind = match kind {
        0 => BaseKind::RR {
            a1: rng.gen_range(0.5..3.0),
            a2: rng.gen_range(0.5..3.0),
            elbow,
        },
        1 => BaseKind::RP,
        2 => BaseKind::PR {
            a: rng.gen_range(0.5..2.0),
            elbow,
        },
        _ => BaseKind::PP,
    };
    Base::with_origin(kind, [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)]).unwrap()
}

/// Random (mass, com, inertia) for the two links of `kind` (P links: mass only).
fn random_arm(rng: &mut TestRng, kind: BaseKind) -> [(f64, f64, f64); 2] {
    let mut r = |len: Option<f64>| {
        let mass = rng.gen_range(0.5..5.0);
        match len {
            Some(len) => {
                let com = rng.gen_range(0.0..len);
                (mass, com, mass * len * len * rng.gen_range(0.0..0.2))
            }
            None => (mass, 0.0, 0.0),
        }
    };
    match kind {
        BaseKind::RR { a1, a2, .. } => [r(Some(a1)), r(Some(a2))],
        BaseKind::RP => [r(Some(1.5)), r(None)],
        BaseKind::PR { a, .. } => [r(None), r(Some(a))],
        BaseKind::PP => [r(None), r(None)],
    }
}

fn arm_links(kind: BaseKind, arm: [(f64, f64, f64); 2]) -> [ArmLink; 2] {
    let revolute = match kind {
        BaseKind::RR { .. } => [true, true],
        BaseKind::RP => [true, false],
        BaseKind::PR { .. } => [false, true],
        BaseKind::PP => [false, false],
    };
    [0, 1].map(|j| {
        let (mass, com, inertia) = arm[j];
        if revolute[j] {
            ArmLink::Revolute { mass, com, inertia }
        } else {
            ArmLink::Prismatic { mass }
        }
    })
}

/// Joints q away from the base's singular set.
fn random_joints(rng: &mut TestRng, kind: BaseKind) -> [f64; 2] {
    match kind {
        BaseKind::RR { .. } => [rng.gen_range(-3.0..3.0), rng.gen_range(0.3..2.8) * rng_sign(rng)],
        BaseKind::RP => [rng.gen_range(-3.0..3.0), rng.gen_range(0.3..3.0)],
        BaseKind::PR { .. } => [rng.gen_range(-2.0..2.0), rng.gen_range(-1.2..1.2)],
        BaseKind::PP => [rng.gen_range(-2.0..2.0), rng.gen_range(-2.0..2.0)],
    }
}

fn rng_sign(rng: &mut TestRng) -> f64 {
    if rng.gen_bool(0.5) {
        1.0
    } else {
        -1.0
    }
}

const KINDS: [&str; 4] = ["RR", "RP", "PR", "PP"];

/// τ = M_a q̈ + C q̇ + G + Jᵀ F_chain equals the independent multibody's torques, for the four
/// base kinds, n = 1..4, with and without gravity, with and without arm masses.
#[test]
fn torques_match_the_independent_whole_robot_model() {
    let mut rng = rng(30);
    let mut worst = [0.0f64; 4];
    for (k, name) in KINDS.iter().enumerate() {
        for n in 1..=4 {
            for trial in 0..25 {
                let g0 = if trial % 2 == 0 { 9.81 } else { 0.0 };
                let base = random_base(&mut rng, k);
                let robot = random_robot(&mut rng, n, g0);
                let massless = trial % 5 == 4;
                let arm = random_arm(&mut rng, base.kind());
                let inertia = (!massless).then(|| ArmInertia::new(base.kind(), arm_links(base.kind(), arm)).unwrap());
                let model = Model {
                    kind: base.kind(),
                    origin: base.origin(),
                    arm: (!massless).then_some(arm),
                    chain: robot.links().iter().map(|l| (l.mass, l.com, l.inertia)).collect(),
                    spacing: robot.l().to_vec(),
                    g0,
                };
                let q = random_joints(&mut rng, base.kind());
                let qd = [rng.gen_range(-2.0..2.0), rng.gen_range(-2.0..2.0)];
                let th: Vec<f64> = (0..n).map(|_| rng.gen_range(-3.0..3.0)).collect();
                let thd: Vec<f64> = (0..n).map(|_| rng.gen_range(-2.0..2.0)).collect();
                let a = [rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0) + g0];
                let mut dynamics = ArmDynamics::new(base, inertia, ChainPlant::from_robot(&robot)).unwrap();
                let got = Vector2::from(dynamics.torques(q, qd, &th, &thd, a).unwrap());
                let want = model.torques(q, qd, &th, &thd, a);
                let rel = (got - want).amax() / want.amax();
                worst[k] = worst[k].max(rel);
                assert!(
                    rel <= 1e-9,
                    "{name}, n = {n}, trial {trial}: tau {got:?} vs independent {want:?} (relative {rel:.2e})"
                );
                // and the whole robot's mass matrix and bias forces, which the export is checked against
                let x: Vec<f64> = q.iter().chain(&th).copied().collect();
                let xd: Vec<f64> = qd.iter().chain(&thd).copied().collect();
                let (m, h) = model.equations(&x, &xd);
                let got_m = dynamics.mass_matrix(q, &th).unwrap();
                let got_h = dynamics.bias(q, qd, &th, &thd).unwrap();
                assert!((&got_m - &m).amax() <= 1e-12 * m.amax(), "{name}, n = {n}: mass matrix");
                assert!(
                    (&got_h - &h).amax() <= 1e-11 * h.amax().max(1.0),
                    "{name}, n = {n}: bias forces"
                );
            }
        }
    }
    println!(
        "largest relative torque difference: RR {:.1e}, RP {:.1e}, PR {:.1e}, PP {:.1e}",
        worst[0], worst[1], worst[2], worst[3]
    );
}

/// At rest with the base held still (a = (0, g0)), the torques are the static load: the test
/// model's gravity forces on the actuated joints.
#[test]
fn static_load_is_the_weight_of_arm_and_chain() {
    let mut rng = rng(31);
    for k in 0..4 {
        let base = random_base(&mut rng, k);
        let robot = random_robot(&mut rng, 2, 9.81);
        let arm = random_arm(&mut rng, base.kind());
        let inertia = ArmInertia::new(base.kind(), arm_links(base.kind(), arm)).unwrap();
        let mut dynamics = ArmDynamics::new(base, Some(inertia), ChainPlant::from_robot(&robot)).unwrap();
        let q = random_joints(&mut rng, base.kind());
        // the chain hangs straight down
        let th = [-std::f64::consts::FRAC_PI_2; 2];
        let got = dynamics.static_torques(q, &th).unwrap();
        // virtual work of gravity: Σ m g0 ∂y/∂q over all bodies, from the test's model
        let model = Model {
            kind: base.kind(),
            origin: base.origin(),
            arm: Some(arm),
            chain: robot.links().iter().map(|l| (l.mass, l.com, l.inertia)).collect(),
            spacing: robot.l().to_vec(),
            g0: 9.81,
        };
        let (_, h) = model.equations(&[q[0], q[1], th[0], th[1]], &[0.0; 4]);
        assert_relative_eq!(got[0], h[0], epsilon = 1e-10, max_relative = 1e-10);
        assert_relative_eq!(got[1], h[1], epsilon = 1e-10, max_relative = 1e-10);
    }
}

/// A CSV's rows as (header, rows of numbers).
fn parse_csv(csv: &[u8]) -> (Vec<String>, Vec<Vec<f64>>) {
    let text = String::from_utf8(csv.to_vec()).unwrap();
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header = lines.next().unwrap().split(',').map(String::from).collect();
    let rows = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    (header, rows)
}

fn run_csv(sc: &runtime::Scenario) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut csv = Vec::new();
    let summary = runtime::app::run(&runtime::resolve(sc).unwrap(), runtime::Impl::Auto, &mut csv).unwrap();
    assert_eq!(summary.status(), "ok", "{:?}", summary.hint());
    parse_csv(&csv)
}

/// Without arm masses the CSV's tau1, tau2 are Jᵀ (fx, fy) of the row, bit for bit; on the path
/// the nominal torques are the actual ones.
#[test]
fn csv_torques_of_a_massless_arm_are_jt_f() {
    let (file, text) = runtime::app::paper::SCENARIOS
        .iter()
        .find(|(f, _)| f.starts_with("paper-planning-gravity"))
        .unwrap();
    let sc = runtime::Scenario::parse(file, &text.replace("dt = 0.001", "dt = 0.01")).unwrap();
    assert!(sc.arm.is_none());
    let (header, rows) = run_csv(&sc);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let tail = &header[header.len() - 4..];
    assert_eq!(tail, ["tau1", "tau2", "tau1_ref", "tau2_ref"]);
    for r in &rows {
        let q = [r[col("q1")], r[col("q2")]];
        let tau = runtime::model::joint_torques(sc.base.two("test").unwrap(), q, [r[col("fx")], r[col("fy")]]).unwrap();
        assert_eq!(tau[0].to_bits(), r[col("tau1")].to_bits());
        assert_eq!(tau[1].to_bits(), r[col("tau2")].to_bits());
        for k in 1..=2 {
            let (a, b) = (r[col(&format!("tau{k}"))], r[col(&format!("tau{k}_ref"))]);
            // the plant follows the plan to the integration's accuracy (about 1e-9 here)
            assert_relative_eq!(a, b, epsilon = 1e-7, max_relative = 1e-7);
        }
    }
}

/// With arm masses (scenarios/arm-rr-gravity.toml) every row's tau1, tau2 equal the independent
/// whole-robot model's torques at that row's state and command; off the path the actual torques
/// converge to the nominal ones.
#[test]
fn csv_torques_of_a_massive_arm_match_the_independent_model() {
    let text = include_str!("../../scenarios/arm-rr-gravity.toml").replace("dt = 0.001", "dt = 0.01");
    let sc = runtime::Scenario::parse("arm-rr-gravity.toml", &text).unwrap();
    let arm = sc.arm.expect("the scenario gives the arm's masses");
    let [ArmLink::Revolute {
        mass: m1,
        com: c1,
        inertia: i1,
    }, ArmLink::Revolute {
        mass: m2,
        com: c2,
        inertia: i2,
    }] = arm.links()
    else {
        panic!("an RR arm has two revolute links")
    };
    let n = sc.robot.n();
    let model = Model {
        kind: sc.base.two("test").unwrap().kind(),
        origin: sc.base.origin(),
        arm: Some([(m1, c1, i1), (m2, c2, i2)]),
        chain: sc.robot.links().iter().map(|l| (l.mass, l.com, l.inertia)).collect(),
        spacing: sc.robot.l().to_vec(),
        g0: sc.robot.g0(),
    };
    let (header, rows) = run_csv(&sc);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let mut worst = 0.0f64;
    for r in &rows {
        let q = [r[col("q1")], r[col("q2")]];
        let pd = [r[col("dx0")], r[col("dy0")]];
        let qd = sc.base.two("test").unwrap().inverse_velocity(q, pd).unwrap();
        let th: Vec<f64> = (1..=n).map(|i| r[col(&format!("th{i}"))]).collect();
        let thd: Vec<f64> = (1..=n).map(|i| r[col(&format!("dth{i}"))]).collect();
        let want = model.torques(q, qd, &th, &thd, [r[col("ax")], r[col("ay")]]);
        let got = Vector2::new(r[col("tau1")], r[col("tau2")]);
        let rel = (got - want).amax() / want.amax();
        worst = worst.max(rel);
        assert!(rel <= 1e-9, "t = {}: {got:?} vs {want:?}", r[0]);
    }
    let last = rows.last().unwrap();
    for k in 1..=2 {
        let (a, b) = (last[col(&format!("tau{k}"))], last[col(&format!("tau{k}_ref"))]);
        assert_relative_eq!(a, b, max_relative = 1e-3);
    }
    println!("largest relative difference of the CSV's torques: {worst:.1e}");
}

/// Bad arm data in the scenario file: each error names the field and says what to give.
#[test]
fn bad_arm_fields_name_the_field() {
    let text = include_str!("../../scenarios/arm-rr-gravity.toml");
    let j1 = "joint1 = { mass = 20.0, com = 1.75, inertia = 20.416666666666668 }";
    let j2 = "joint2 = { mass = 10.0, com = 1.25, inertia = 5.208333333333333 }";
    let err = |from: &str, to: &str| {
        assert!(text.contains(from));
        runtime::Scenario::parse("arm.toml", &text.replace(from, to))
            .unwrap_err()
            .to_string()
    };
    let cases = [
        (
            j1,
            "joint1 = { mass = -20.0, com = 1.75, inertia = 20.0 }",
            "robot.base.joint1.mass: must be a positive",
        ),
        (
            j1,
            "joint1 = { mass = 0.0, com = 1.75, inertia = 20.0 }",
            "robot.base.joint1.mass: must be a positive",
        ),
        (
            j1,
            "joint1 = { mass = nan, com = 1.75, inertia = 20.0 }",
            "robot.base.joint1.mass",
        ),
        (
            j2,
            "joint2 = { mass = 10.0, com = 2.6, inertia = 5.0 }",
            "robot.base.joint2.com: the centre of mass 2.6 m is off the link",
        ),
        (
            j2,
            "joint2 = { mass = 10.0, com = -0.1, inertia = 5.0 }",
            "robot.base.joint2.com",
        ),
        (
            j2,
            "joint2 = { mass = 10.0, com = 1.25, inertia = -1.0 }",
            "robot.base.joint2.inertia: must be a finite, non-negative",
        ),
        (
            j2,
            "joint2 = { mass = 10.0, com = 1.25 }",
            "robot.base.joint2.inertia: is missing",
        ),
        (
            j2,
            "joint2 = { com = 1.25, inertia = 5.0 }",
            "robot.base.joint2.mass: is missing",
        ),
        (j2, "", "robot.base.joint2: is missing while robot.base.joint1 is given"),
        (
            j2,
            "joint2 = { mass = 10.0, com = 1.25, inertia = 5.0, length = 1.0 }",
            "length",
        ),
    ];
    for (from, to, want) in cases {
        let e = err(from, to);
        assert!(e.contains(want), "{to}: {e}");
    }
    // a prismatic joint given an inertia (PR: joint 1 is the slide)
    let pr = text
        .replace("kind = \"RR\"", "kind = \"PR\"")
        .replace("links = [3.5, 2.5]", "links = [2.5]")
        .replace(j2, "joint2 = { mass = 10.0, com = 1.25, inertia = 5.0 }");
    let e = runtime::Scenario::parse("arm.toml", &pr).unwrap_err().to_string();
    assert!(e.contains("robot.base.joint1.inertia: joint 1 is prismatic"), "{e}");
    let pr_ok = pr.replace(j1, "joint1 = { mass = 20.0 }");
    assert!(runtime::Scenario::parse("arm.toml", &pr_ok).unwrap().arm.is_some());
}

/// The MJCF and URDF hold every body with its inertia, the joint ranges and the motors; the
/// hinge offset moves each passive hinge along its link and nothing else.
#[test]
fn descriptions_hold_the_robot() {
    use runtime::model::describe::Description;
    let text = include_str!("../../scenarios/arm-rr-gravity.toml").replace(
        "elbow = \"right\"",
        "elbow = \"right\"\nlimits = [[-3.0, 3.0], [0.1, 3.0]]",
    );
    let sc = runtime::Scenario::parse("arm.toml", &text).unwrap();
    let d = |hinge_offset| Description {
        name: &sc.name,
        robot: &sc.robot,
        base: sc.base.two("test").unwrap(),
        arm: sc.arm.as_ref().unwrap(),
        joint_limits: sc.joint_limits,
        torque_limits: Some([500.0, 200.0]),
        hinge_offset,
    };
    let mjcf = d(0.0).mjcf();
    for want in [
        "<body name=\"arm1\" pos=\"0.0 0 0.0\">",
        "<joint name=\"q2\" type=\"hinge\" axis=\"0 -1 0\" range=\"0.1 3.0\"/>",
        "<inertial pos=\"1.75 0 0.0\" mass=\"20.0\" diaginertia=\"1e-6 20.416666666666668",
        "<body name=\"link2\" pos=\"0.6666666666666666 0 0.0\">",
        "<motor name=\"tau1\" joint=\"q1\" gear=\"1\" ctrlrange=\"-500.0 500.0\"/>",
        "gravity=\"0 0 -9.81\"",
    ] {
        assert!(mjcf.contains(want), "{want}\n{mjcf}");
    }
    let moved = d(0.003).mjcf();
    assert!(
        moved.contains("<body name=\"link2\" pos=\"0.6696666666666666 0 0.0\">"),
        "{moved}"
    );
    let diff = mjcf.lines().zip(moved.lines()).filter(|(a, b)| a != b).count();
    // the hinge's position and the drawn length of link 1 change, nothing else
    assert_eq!(diff, 2, "{moved}");
    let urdf = d(0.0).urdf();
    for want in [
        "<joint name=\"q1\" type=\"revolute\">",
        "<limit lower=\"0.1\" upper=\"3.0\" effort=\"200.0\" velocity=\"0\"/>",
        "<joint name=\"theta2\" type=\"continuous\">",
        "<mass value=\"10.0\"/>",
    ] {
        assert!(urdf.contains(want), "{want}\n{urdf}");
    }
}

/// `xynr export` of a scenario whose plan fails (here it breaks `[plan.limits] accel`) is refused
/// for every language with the field that failed, and writes nothing; so are a prismatic
/// carriage given a centre of mass and hinge offsets that are not finite or would put a hinge
/// behind the one before it.
#[test]
fn exports_of_bad_scenarios_are_refused_by_name_and_write_nothing() {
    use runtime::app::command::export::{main, Args, Lang};
    let dir = std::env::temp_dir().join(format!("xynr-arm-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let text = include_str!("../../scenarios/arm-rr-gravity.toml");
    let file = dir.join("arm.toml");
    let out = dir.join("out");
    let export = |body: &str, lang: Lang, hinge_offset: f64| {
        std::fs::write(&file, body).unwrap();
        let r = main(Args {
            file: file.clone(),
            lang,
            hinge_offset,
            out: out.clone(),
        });
        runtime::chain_message(r.unwrap_err().chain())
    };
    // |a| is g0 = 9.81 already at rest: a bound of 5 fails from t = 0
    let failing = text.replace("[track]", "[plan.limits]\naccel = 5.0\n\n[track]");
    for lang in [Lang::C, Lang::Rust, Lang::Mjcf, Lang::Urdf] {
        let e = export(&failing, lang, 0.0);
        assert!(e.contains("plan.limits.accel"), "{lang:?}: {e}");
    }
    let pr = text
        .replace("kind = \"RR\"", "kind = \"PR\"")
        .replace("links = [3.5, 2.5]", "links = [2.5]")
        .replace(
            "joint1 = { mass = 20.0, com = 1.75, inertia = 20.416666666666668 }",
            "joint1 = { mass = 20.0, com = 0.5 }",
        );
    let e = export(&pr, Lang::Mjcf, 0.0);
    assert!(e.contains("robot.base.joint1.com: joint 1 is prismatic"), "{e}");
    for offset in [f64::NAN, f64::INFINITY, -0.7] {
        let e = export(text, Lang::Mjcf, offset);
        assert!(
            e.contains("--hinge-offset") && e.contains("must be a finite distance"),
            "{offset}: {e}"
        );
    }
    let e = export(text, Lang::C, 0.001);
    assert!(e.contains("--hinge-offset applies to --lang mjcf or urdf only"), "{e}");
    assert!(
        !out.exists() || std::fs::read_dir(&out).unwrap().next().is_none(),
        "a refused export wrote a file"
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The whole robot's forward dynamics under joint torques (the torque-held run's plant,
/// `runtime::sim::forward_dynamics`) against the independent multibody: its (q̈, θ̈) solve the
/// test model's M ẍ + h = (τ, 0), and the round trip through the inverse dynamics gives τ back
/// (`ArmDynamics::torques` of the base acceleration p̈ = J q̈ + J̇ q̇ they make), to 1e-9
/// relative, on random arms of the four kinds, n = 1..4, with and without gravity.
#[test]
fn forward_dynamics_solve_the_independent_model_and_invert_the_torques() {
    let mut rng = rng(3030);
    let (mut worst_model, mut worst_trip) = (0.0f64, 0.0f64);
    for (k, name) in KINDS.iter().enumerate() {
        for n in 1..=4 {
            for trial in 0..20 {
                let g0 = if trial % 2 == 0 { 9.81 } else { 0.0 };
                let base = random_base(&mut rng, k);
                let robot = random_robot(&mut rng, n, g0);
                let arm = random_arm(&mut rng, base.kind());
                let inertia = ArmInertia::new(base.kind(), arm_links(base.kind(), arm)).unwrap();
                let model = Model {
                    kind: base.kind(),
                    origin: base.origin(),
                    arm: Some(arm),
                    chain: robot.links().iter().map(|l| (l.mass, l.com, l.inertia)).collect(),
                    spacing: robot.l().to_vec(),
                    g0,
                };
                let q = random_joints(&mut rng, base.kind());
                let qd = [rng.gen_range(-2.0..2.0), rng.gen_range(-2.0..2.0)];
                let th: Vec<f64> = (0..n).map(|_| rng.gen_range(-3.0..3.0)).collect();
                let thd: Vec<f64> = (0..n).map(|_| rng.gen_range(-2.0..2.0)).collect();
                let tau = [rng.gen_range(-50.0..50.0), rng.gen_range(-50.0..50.0)];
                let mut dynamics = ArmDynamics::new(base, Some(inertia), ChainPlant::from_robot(&robot)).unwrap();
                let (qdd, thdd) = runtime::sim::forward_dynamics(&mut dynamics, q, qd, &th, &thd, tau).unwrap();
                // the independent model's residual M ẍ + h − (τ, 0), against the size of its terms
                let x: Vec<f64> = q.iter().chain(&th).copied().collect();
                let xd: Vec<f64> = qd.iter().chain(&thd).copied().collect();
                let (m, h) = model.equations(&x, &xd);
                let xdd = DVector::from_iterator(n + 2, qdd.iter().chain(&thdd).copied());
                let mut load = DVector::zeros(n + 2);
                load[0] = tau[0];
                load[1] = tau[1];
                let scale = (&m * &xdd).amax().max(h.amax()).max(load.amax());
                let residual = (&m * &xdd + &h - &load).amax() / scale;
                worst_model = worst_model.max(residual);
                assert!(
                    residual <= 1e-9,
                    "{name}, n = {n}, trial {trial}: residual {residual:.2e}"
                );
                // the round trip through the inverse dynamics
                let pdd = base.forward_acceleration(q, qd, qdd).unwrap();
                let back = dynamics.torques(q, qd, &th, &thd, [pdd[0], pdd[1] + g0]).unwrap();
                let rel = (Vector2::from(back) - Vector2::from(tau)).amax() / Vector2::from(tau).amax();
                worst_trip = worst_trip.max(rel);
                assert!(
                    rel <= 1e-9,
                    "{name}, n = {n}, trial {trial}: tau {tau:?} back as {back:?}"
                );
            }
        }
    }
    println!("largest relative residual {worst_model:.1e}, largest round-trip difference {worst_trip:.1e}");
}

/// With the torques at zero (and no damping in the model) the whole robot's forward dynamics
/// conserve its energy, written from the independent model's bodies (½ ẋᵀ M ẋ and the bodies'
/// heights): DOP853 over 2 s of free motion, on random arms of the four kinds, n = 1..3.
#[test]
fn free_whole_robot_conserves_the_independent_energy() {
    use runtime::sim::{Dop853, Dop853Options};
    let mut rng = rng(3031);
    for (k, name) in KINDS.iter().enumerate() {
        for n in 1..=3 {
            let g0 = 9.81;
            let base = random_base(&mut rng, k);
            let robot = random_robot(&mut rng, n, g0);
            let arm = random_arm(&mut rng, base.kind());
            let inertia = ArmInertia::new(base.kind(), arm_links(base.kind(), arm)).unwrap();
            let model = Model {
                kind: base.kind(),
                origin: base.origin(),
                arm: Some(arm),
                chain: robot.links().iter().map(|l| (l.mass, l.com, l.inertia)).collect(),
                spacing: robot.l().to_vec(),
                g0,
            };
            let energy = |y: &[f64]| {
                let (x, xd) = y.split_at(n + 2);
                let (m, _) = model.equations(x, xd);
                let xd = DVector::from_column_slice(xd);
                let kinetic = 0.5 * (xd.transpose() * &m * &xd)[0];
                let potential: f64 = model.bodies(x).iter().map(|(b, pose)| b.mass * g0 * pose[1]).sum();
                (kinetic, potential)
            };
            let mut dynamics = ArmDynamics::new(base, Some(inertia), ChainPlant::from_robot(&robot)).unwrap();
            let mut f = |_t: f64, y: &[f64], dy: &mut [f64]| -> runtime::Result<()> {
                let (x, xd) = y.split_at(n + 2);
                let (qdd, thdd) = runtime::sim::forward_dynamics(
                    &mut dynamics,
                    [x[0], x[1]],
                    [xd[0], xd[1]],
                    &x[2..],
                    &xd[2..],
                    [0.0; 2],
                )?;
                dy[..n + 2].copy_from_slice(xd);
                dy[n + 2..n + 4].copy_from_slice(&qdd);
                dy[n + 4..].copy_from_slice(&thdd);
                Ok(())
            };
            let q = random_joints(&mut rng, base.kind());
            let mut y = vec![0.0; 2 * n + 4];
            y[..2].copy_from_slice(&q);
            for v in y[2..n + 2].iter_mut() {
                *v = rng.gen_range(-3.0..3.0);
            }
            for v in y[n + 2..].iter_mut() {
                *v = rng.gen_range(-1.0..1.0);
            }
            let (t0, u0) = energy(&y);
            let opts = Dop853Options {
                rtol: 1e-12,
                atol: 1e-12,
                ..Dop853Options::default()
            };
            let mut ode = Dop853::new(2 * n + 4, opts).unwrap();
            ode.start(&mut f, 0.0, &y, 2.0).unwrap();
            let mut worst = 0.0f64;
            let mut steps = 0;
            while ode.t() < 2.0 {
                ode.step(&mut f, 2.0).unwrap();
                let (t, u) = energy(ode.y());
                // against the energy's moving parts: kinetic energy and the potential's swing
                let scale = t0.max(t).max((u - u0).abs()).max(1e-3);
                worst = worst.max(((t + u) - (t0 + u0)).abs() / scale);
                steps += 1;
            }
            assert!(
                worst <= 1e-8,
                "{name}, n = {n}: energy drift {worst:.2e} over {steps} steps"
            );
            println!("{name}, n = {n}: energy drift {worst:.1e} over {steps} steps");
        }
    }
}

/// The torque-held sampled run (scenarios/arm-rr-gravity.toml at a 20 ms period, rows every
/// 5 ms) holds one torque per period: the inverse dynamics of each row's motion (its state and
/// the base acceleration the whole robot's forward dynamics gave it) are the same τ at every row
/// of one period, to 1e-9, and another after each sample; the CP_n error converges (to 2 % of
/// its start at this long period). And the hold's field errors: no period, a lag, pushes.
#[test]
fn torque_held_run_holds_one_torque_per_period() {
    use runtime::sim::{track_with, Perturbation, Pulse, TorqueHold};
    let text = include_str!("../../scenarios/arm-rr-gravity.toml").replace("dt = 0.001", "dt = 0.005");
    let sc = runtime::Scenario::parse("arm-rr-gravity.toml", &text).unwrap();
    let resolved = runtime::resolve(&sc).unwrap();
    let mut cfg = resolved.track_config(runtime::Impl::Auto);
    cfg.dt = 0.005;
    let hold = TorqueHold {
        base: *sc.base.two("test").unwrap(),
        arm: sc.arm.unwrap(),
    };
    let p = Perturbation {
        period: 0.02,
        torque_hold: Some(hold),
        ..Perturbation::default()
    };
    let n = sc.n();
    let mut dynamics =
        ArmDynamics::new(*sc.base.two("test").unwrap(), sc.arm, ChainPlant::from_robot(&sc.robot)).unwrap();
    let mut rows: Vec<(f64, [f64; 2], f64)> = Vec::new();
    let mut prev = None;
    track_with(&sc.robot, &resolved.plan, &sc.track_start, &cfg, Some(&p), |s| {
        let (q, tau) = dynamics.torques_at(&s.plant[..n + 2], &s.plant[n + 2..], s.a, prev)?;
        prev = Some(q);
        rows.push((s.t, tau, (s.cp_ref[0] - s.cp[0]).hypot(s.cp_ref[1] - s.cp[1])));
        Ok(())
    })
    .unwrap();
    assert_eq!(rows.len(), 2001);
    let (mut same, mut changed) = (0, 0);
    for (i, w) in rows.windows(2).enumerate() {
        let (a, b) = (Vector2::from(w[0].1), Vector2::from(w[1].1));
        let gap = (a - b).amax() / a.amax();
        // a row on a sample instant logs the torque held up to it (the left limit): rows i and
        // i + 1 share a period unless row i sits on a sample (every 4th row)
        if i == 0 || i % 4 != 0 {
            assert!(
                gap <= 1e-9,
                "rows at t = {} and {}: tau {a:?} then {b:?}",
                w[0].0,
                w[1].0
            );
            same += 1;
        } else if gap > 1e-6 {
            changed += 1;
        }
    }
    assert!(
        same > 1000 && changed > 400,
        "{same} rows kept the torque, {changed} samples changed it"
    );
    // converges from the 10 cm start (measured: 2.1e-3 m at the end; a 20 ms torque hold leaves
    // far more than the 1.2e-5 m of a 1 ms one, docs/real-arm.md)
    let (first, last) = (rows[0].2, rows[rows.len() - 1].2);
    let late = rows[rows.len() * 3 / 4..].iter().map(|r| r.2).fold(0.0, f64::max);
    let mid = rows[rows.len() / 4..rows.len() / 2]
        .iter()
        .map(|r| r.2)
        .fold(0.0, f64::max);
    assert!(
        last < 0.05 * first && late < mid,
        "CP_n error {first} at the start, {last} at the end"
    );

    let err = |p: &Perturbation| p.validate(n).unwrap_err().to_string();
    let no_period = Perturbation {
        torque_hold: Some(hold),
        ..Perturbation::default()
    };
    assert!(err(&no_period).contains("perturbation.period"));
    let lag = Perturbation { lag: 0.01, ..p.clone() };
    assert!(err(&lag).contains("perturbation.lag"));
    let pushes = Perturbation {
        pushes: vec![Pulse {
            joint: 1,
            centre: 1.0,
            width: 0.1,
            amplitude: 1.0,
        }],
        ..p.clone()
    };
    assert!(err(&pushes).contains("perturbation.pushes"));
}
