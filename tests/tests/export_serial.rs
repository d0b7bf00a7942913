//! The MJCF and URDF of a robot on a serial base (`runtime::model::describe_serial`): their
//! structure, and the MJCF's physics read back from the file alone.
//!
//! Structure: one body and joint per actuated joint (`q1..qm`, hinges for R and slides for P)
//! then per passive link (`theta1..n`), a motor per actuated joint with the given torque limits,
//! the joint ranges, gravity; the URDF with the same joints and links.
//!
//! Physics: a small reader here takes the MJCF's nested bodies (pos, joint type and axis,
//! inertial pos, mass and the inertia about the hinge axis) and nothing else from xynr. From them
//! it computes the tree's planar kinematics and its mass matrix in the file's coordinates,
//! M_y = Σ_b m_b J_bᵀ J_b + I_b j_bᵀ j_b (J_b, j_b the body's centre-of-mass and angle Jacobians,
//! exact by dual numbers), the same definition MuJoCo's `mj_fullM` evaluates. On random RRR, RPR,
//! PRR, RRRR and PPR bases with random link masses and random chains of 1..3 rods, at random
//! configurations, the first passive joint lies at the base's `forward(q)` and M_y equals
//! Tᵀ M T, M the runtime's `SerialDynamics::mass_matrix` and T the change from the file's
//! relative passive angles to xynr's absolute ones, to 1e-12 of max|M| (rounding: the two sum
//! the same terms in other orders). The file's written inertia of a point mass (1e-12 kg m²,
//! MuJoCo refuses zero) is part of the reader's M_y; it is below that tolerance. A massless arm's
//! stand-in bodies carry exactly the documented mass and inertia; without them the file's matrix
//! is the massless arm's.

use nalgebra::DMatrix;
use num_dual::{Dual64, DualNum};
use rand::Rng;
use runtime::model::describe::POINT_INERTIA;
use runtime::model::describe_serial::{SerialDescription, STANDIN_MASS};
use runtime::model::{default_axes, ArmLink, ChainPlant, JointType, Redundancy, Robot};
use runtime::model::{SerialBase, SerialDynamics, SerialInertia, SerialJoint};
use xynr_tests::*;

/// One body as the MJCF states it.
#[derive(Debug, Clone)]
struct Body {
    parent: Option<usize>,
    pos: [f64; 2],
    /// Some(axis) for a slide, None for a hinge about −y.
    slide: Option<[f64; 2]>,
    com: [f64; 2],
    mass: f64,
    inertia: f64,
}

/// The attribute `name="..."` of a line.
fn attr<'a>(line: &'a str, name: &str) -> &'a str {
    let key = format!(" {name}=\"");
    let start = line.find(&key).unwrap_or_else(|| panic!("no {name} in {line}")) + key.len();
    let len = line[start..].find('"').unwrap();
    &line[start..start + len]
}

fn numbers(s: &str) -> Vec<f64> {
    s.split_whitespace().map(|v| v.parse().unwrap()).collect()
}

/// World "x 0 z" as the plane point (x, z), asserting the y component is 0.
fn plane(s: &str) -> [f64; 2] {
    let v = numbers(s);
    assert_eq!(v.len(), 3);
    assert_eq!(v[1], 0.0, "a point off the plane: {s}");
    [v[0], v[2]]
}

/// The bodies of an MJCF in tree order.
fn read_mjcf(xml: &str) -> Vec<Body> {
    let mut bodies: Vec<Body> = Vec::new();
    let mut stack: Vec<usize> = Vec::new();
    for line in xml.lines().map(str::trim) {
        if line.starts_with("<body ") {
            bodies.push(Body {
                parent: stack.last().copied(),
                pos: plane(attr(line, "pos")),
                slide: None,
                com: [f64::NAN; 2],
                mass: f64::NAN,
                inertia: f64::NAN,
            });
            stack.push(bodies.len() - 1);
        } else if line.starts_with("</body>") {
            stack.pop();
        } else if line.starts_with("<joint ") {
            let b = bodies.last_mut().unwrap();
            match attr(line, "type") {
                "hinge" => assert_eq!(attr(line, "axis"), "0 -1 0"),
                "slide" => b.slide = Some(plane(attr(line, "axis"))),
                t => panic!("joint type {t}"),
            }
        } else if line.starts_with("<inertial ") {
            let b = bodies.last_mut().unwrap();
            b.com = plane(attr(line, "pos"));
            b.mass = attr(line, "mass").parse().unwrap();
            b.inertia = numbers(attr(line, "diaginertia"))[1];
        }
    }
    assert!(stack.is_empty());
    bodies
}

/// Each body's centre of mass and angle at the file's coordinates y (one per body, tree order).
fn tree_kinematics<T: DualNum<f64> + Copy>(bodies: &[Body], y: &[T]) -> Vec<([T; 2], T)> {
    // each body's frame: origin and angle
    let mut frames: Vec<([T; 2], T)> = Vec::new();
    for (b, &yb) in bodies.iter().zip(y) {
        let (o, a) = match b.parent {
            Some(p) => frames[p],
            None => ([T::from(0.0); 2], T::from(0.0)),
        };
        let (s, c) = a.sin_cos();
        let rot = |v: [T; 2]| [c * v[0] - s * v[1], s * v[0] + c * v[1]];
        let p = rot([T::from(b.pos[0]), T::from(b.pos[1])]);
        let mut origin = [o[0] + p[0], o[1] + p[1]];
        let angle = match b.slide {
            None => a + yb,
            Some(u) => {
                let d = rot([T::from(u[0]), T::from(u[1])]);
                origin = [origin[0] + d[0] * yb, origin[1] + d[1] * yb];
                a
            }
        };
        frames.push((origin, angle));
    }
    bodies
        .iter()
        .zip(&frames)
        .map(|(b, &(o, a))| {
            let (s, c) = a.sin_cos();
            let com = [o[0] + c * b.com[0] - s * b.com[1], o[1] + s * b.com[0] + c * b.com[1]];
            (com, a)
        })
        .collect()
}

/// The tree's mass matrix at y, from the file alone.
fn tree_mass_matrix(bodies: &[Body], y: &[f64]) -> DMatrix<f64> {
    let dim = bodies.len();
    let mut jac = vec![vec![[0.0; 3]; dim]; dim]; // [coordinate][body] = (∂x, ∂z, ∂angle)
    for (k, row) in jac.iter_mut().enumerate() {
        let yd: Vec<Dual64> = (0..dim)
            .map(|j| Dual64::new(y[j], if j == k { 1.0 } else { 0.0 }))
            .collect();
        for (b, (com, a)) in tree_kinematics(bodies, &yd).into_iter().enumerate() {
            row[b] = [com[0].eps, com[1].eps, a.eps];
        }
    }
    DMatrix::from_fn(dim, dim, |r, c| {
        bodies
            .iter()
            .enumerate()
            .map(|(b, body)| {
                let (u, v) = (jac[r][b], jac[c][b]);
                body.mass * (u[0] * v[0] + u[1] * v[1]) + body.inertia * u[2] * v[2]
            })
            .sum()
    })
}

/// A random base of `letters` with random link masses.
fn random_base(letters: &str, rng: &mut TestRng) -> (SerialBase, SerialInertia) {
    let kinds: Vec<JointType> = letters
        .chars()
        .map(|c| JointType::from_letter(c).expect("R or P"))
        .collect();
    let mut links = Vec::new();
    let joints = kinds
        .iter()
        .zip(default_axes(&kinds))
        .map(|(k, ax)| match k {
            JointType::Revolute => {
                let a = rng.gen_range(0.3..1.5);
                let mass = rng.gen_range(1.0..20.0);
                let com = a * rng.gen_range(0.0..1.0);
                links.push(ArmLink::Revolute {
                    mass,
                    com,
                    inertia: mass * a * a * rng.gen_range(0.01..0.2),
                });
                SerialJoint::revolute(a)
            }
            JointType::Prismatic => {
                links.push(ArmLink::Prismatic {
                    mass: rng.gen_range(1.0..20.0),
                });
                SerialJoint::prismatic(rng.gen_range(-0.5..0.5), ax + rng.gen_range(-0.3..0.3))
            }
        })
        .collect();
    let limits = (0..letters.len()).map(|_| [-2.5, 2.0]).collect();
    let origin = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
    let base = SerialBase::new(joints, origin, Some(limits), Redundancy::MinSpeed).unwrap();
    let inertia = SerialInertia::new(&base, links).unwrap();
    (base, inertia)
}

/// T with x = T y: y the file's (q, relative passive angles), x xynr's (q, absolute θ).
fn to_absolute(base: &SerialBase, n: usize) -> DMatrix<f64> {
    let m = base.m();
    let mut t = DMatrix::zeros(m + n, m + n);
    for k in 0..m {
        t[(k, k)] = 1.0;
    }
    for i in 0..n {
        for (k, j) in base.joints().iter().enumerate() {
            if j.kind == JointType::Revolute {
                t[(m + i, k)] = 1.0;
            }
        }
        for j in 0..=i {
            t[(m + i, m + j)] = 1.0;
        }
    }
    t
}

fn describe<'a>(
    name: &'a str,
    robot: &'a Robot,
    base: &'a SerialBase,
    arm: &'a SerialInertia,
) -> SerialDescription<'a> {
    SerialDescription {
        name,
        robot,
        base,
        arm: Some(arm),
        torque_limits: None,
        hinge_offset: 0.0,
    }
}

/// One random robot on a `letters` base with n rods: the largest relative gap between the MJCF's
/// mass matrix (read back from the file) and xynr's over 10 configurations.
fn tree_gap(letters: &str, n: usize, massless: bool, rng: &mut TestRng) -> f64 {
    let (base, arm) = random_base(letters, rng);
    let robot = random_robot(rng, n, 9.81);
    let d = SerialDescription {
        arm: (!massless).then_some(&arm),
        ..describe("serial", &robot, &base, &arm)
    };
    let mut bodies = read_mjcf(&d.mjcf());
    let m = base.m();
    assert_eq!(bodies.len(), m + n);
    if massless {
        // the stand-in bodies, exactly as documented, then taken out: what is left must be
        // xynr's massless arm
        for b in &mut bodies[..m] {
            assert_eq!((b.mass, b.inertia), (STANDIN_MASS, POINT_INERTIA), "{b:?}");
            (b.mass, b.inertia) = (0.0, 0.0);
        }
    }
    let inertia = (!massless).then(|| arm.clone());
    let mut dynamics = SerialDynamics::new(base.clone(), inertia, ChainPlant::from_robot(&robot)).unwrap();
    let t = to_absolute(&base, n);
    let mut worst = 0.0f64;
    for _ in 0..10 {
        let q: Vec<f64> = (0..m).map(|_| rng.gen_range(-2.0..2.0)).collect();
        let theta: Vec<f64> = (0..n).map(|_| rng.gen_range(-3.0..3.0)).collect();
        let x: Vec<f64> = q.iter().chain(&theta).copied().collect();
        let y = t.clone().lu().solve(&nalgebra::DVector::from_vec(x)).unwrap();
        let y: Vec<f64> = y.iter().copied().collect();
        // the first passive link's frame is the base point: its com minus d_1 along θ_1
        let (com, a) = tree_kinematics(&bodies, &y)[m];
        let d1 = robot.links()[0].com;
        let p = base.forward(&q).unwrap();
        assert_relative_eq!(a, theta[0], epsilon = 1e-12);
        assert_relative_eq!(com[0] - d1 * a.cos(), p[0], epsilon = 1e-12);
        assert_relative_eq!(com[1] - d1 * a.sin(), p[1], epsilon = 1e-12);
        let m_file = tree_mass_matrix(&bodies, &y);
        let m_x = t.transpose() * dynamics.mass_matrix(&q, &theta).unwrap() * &t;
        let gap = (&m_file - &m_x).amax() / m_x.amax();
        worst = worst.max(gap);
        assert!(gap <= 1e-12, "{letters} n = {n} massless {massless}: {m_file} vs {m_x}");
    }
    worst
}

#[test]
fn the_mjcf_tree_has_xynrs_kinematics_and_mass_matrix() {
    let mut rng = rng(320);
    let mut worst = 0.0f64;
    for letters in ["RRR", "RPR", "PRR", "RRRR", "PPR"] {
        for n in 1..=3 {
            for massless in [false, true] {
                worst = worst.max(tree_gap(letters, n, massless, &mut rng));
            }
        }
    }
    println!("largest relative gap, the MJCF's mass matrix vs SerialDynamics: {worst:.2e}");
}

#[test]
fn the_files_name_every_joint_motor_and_limit() {
    let mut rng = rng(321);
    let (base, arm) = random_base("RPR", &mut rng);
    let robot = random_robot(&mut rng, 2, 4.0);
    let torques = [30.0, 200.0, 12.5];
    let d = SerialDescription {
        torque_limits: Some(&torques),
        ..describe("rpr-two", &robot, &base, &arm)
    };
    let mjcf = d.mjcf();
    assert!(mjcf.contains("<mujoco model=\"rpr-two\">"));
    assert!(mjcf.contains("gravity=\"0 0 -4.0\""));
    for (k, kind) in ["hinge", "slide", "hinge"].iter().enumerate() {
        let line = mjcf
            .lines()
            .find(|l| l.contains(&format!("<joint name=\"q{}\"", k + 1)))
            .unwrap();
        assert_eq!(attr(line, "type"), *kind, "{line}");
        assert_eq!(attr(line, "range"), "-2.5 2.0", "{line}");
        let motor = format!(
            "<motor name=\"tau{0}\" joint=\"q{0}\" gear=\"1\" ctrlrange=\"{1:?} {2:?}\"/>",
            k + 1,
            -torques[k],
            torques[k]
        );
        assert!(mjcf.contains(&motor), "{motor}");
    }
    for i in 1..=2 {
        assert!(mjcf.contains(&format!("<joint name=\"theta{i}\" type=\"hinge\" axis=\"0 -1 0\"/>")));
    }
    assert_eq!(mjcf.matches("<motor ").count(), 3);
    assert_eq!(mjcf.matches("<body ").count(), 5);
    assert_eq!(mjcf.matches("</body>").count(), 5);
    let urdf = d.urdf();
    assert!(urdf.contains("<robot name=\"rpr-two\">") && urdf.contains("g0 = 4.0 m/s^2"));
    for (name, kind) in [
        ("q1", "revolute"),
        ("q2", "prismatic"),
        ("q3", "revolute"),
        ("theta1", "continuous"),
        ("theta2", "continuous"),
    ] {
        assert!(
            urdf.contains(&format!("<joint name=\"{name}\" type=\"{kind}\">")),
            "{name}"
        );
    }
    assert_eq!(urdf.matches("<inertial>").count(), 5);
    assert!(urdf.contains("<limit lower=\"-2.5\" upper=\"2.0\" effort=\"200.0\" velocity=\"0\"/>"));
    assert!(!mjcf.contains("massless") && !urdf.contains("massless"));
    // a massless arm says so, and the URDF's XML declaration stays first
    let bare = SerialDescription { arm: None, ..d };
    assert!(bare
        .mjcf()
        .starts_with("<!-- the RPR arm is massless in xynr: its bodies carry 1e-12 kg each"));
    let urdf = bare.urdf();
    assert!(
        urdf.starts_with("<?xml version=\"1.0\"?>\n<!-- the RPR arm is massless"),
        "{urdf}"
    );
    assert_eq!(urdf.matches("<mass value=\"1e-12\"/>").count(), 3);
}

/// `xynr export --lang mjcf|urdf` of the RRR example (scenarios/arm-rrr-wrist-level.toml) writes
/// the description of its base with the links' masses of its `[robot.base.jointK]` tables, the
/// same text as the library's.
#[test]
fn the_command_exports_a_serial_scenario() {
    use runtime::app::command::export::{main, Args, Lang};
    let text = include_str!("../../scenarios/arm-rrr-wrist-level.toml");
    let sc = runtime::app::Scenario::parse("arm-rrr-wrist-level", text).unwrap();
    let serial = sc.base.serial().expect("a serial base");
    assert!(serial.inertia.is_some(), "the RRR example gives its links' masses");
    let d = SerialDescription {
        name: &sc.name,
        robot: &sc.robot,
        base: &serial.base,
        arm: serial.inertia.as_ref(),
        torque_limits: None,
        hinge_offset: 0.0,
    };
    let dir = std::env::temp_dir().join(format!("xynr-serial-export-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let file = dir.join("arm-rrr-wrist-level.toml");
    std::fs::write(&file, text).unwrap();
    for (lang, name, want) in [
        (Lang::Mjcf, "arm-rrr-wrist-level.xml", d.mjcf()),
        (Lang::Urdf, "arm-rrr-wrist-level.urdf", d.urdf()),
    ] {
        main(Args {
            file: file.clone(),
            lang,
            hinge_offset: 0.0,
            out: dir.join("out"),
        })
        .unwrap();
        assert_eq!(std::fs::read_to_string(dir.join("out").join(name)).unwrap(), want);
    }
    assert_eq!(read_mjcf(&d.mjcf()).len(), 5);
    std::fs::remove_dir_all(&dir).unwrap();
}
