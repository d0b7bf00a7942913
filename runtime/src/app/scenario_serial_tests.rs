//! Tests of `[robot.base]`'s joint lists through the scenario parser: two-joint lists are the
//! shorthands' bases, each bad list names its field, and a valid redundant base carries its starts' joints.
//! (Its own file, beside scenario_serial.rs: it reads whole scenarios, and scenario.rs imports
//! scenario_serial.rs.)

use crate::app::scenario::Scenario;
use crate::model::base::BaseKind;

/// A scenario whose `[robot.base]` table is `base` (the paper's robot otherwise).
fn with_base(base: &str) -> String {
    format!(
        r#"
name = "serial"
[robot]
gravity = 9.81
[robot.base]
{base}
[[robot.passive]]
rod = 0.4
[[robot.passive]]
rod = 0.4
[plan]
duration = 4.0
start = {{ x0 = 0.6, y0 = 0.3, theta = [-1.5707963267948966, -1.5707963267948966] }}
goal  = {{ x0 = 0.9, y0 = 0.2, theta = [-1.5707963267948966, -1.5707963267948966] }}
zeta_start = [-9.81, 0.0, 0.0, 0.0]
zeta_goal  = [-9.81, 0.0, 0.0, 0.0]
[sim]
dt = 0.01
"#
    )
}

fn err(base: &str) -> String {
    Scenario::parse("serial.toml", &with_base(base))
        .unwrap_err()
        .to_string()
}

/// Two-joint lists are exactly the four kinds, limits from q_min / q_max.
#[test]
fn two_joint_lists_are_the_shorthands() {
    let pairs = [
        (
            "joints = [\"R\", \"R\"]\nlinks = [0.7, 0.5]",
            "kind = \"RR\"\nlinks = [0.7, 0.5]",
        ),
        ("joints = [\"R\", \"P\"]\nlinks = [0, 0]", "kind = \"RP\""),
        (
            "joints = [\"P\", \"R\"]\nlinks = [0.0, 0.5]\nelbow = \"left\"",
            "kind = \"PR\"\nlinks = [0.5]\nelbow = \"left\"",
        ),
        ("joints = [\"P\", \"P\"]\nlinks = [0, 0]", "kind = \"PP\""),
    ];
    for (list, short) in pairs {
        let a = Scenario::parse("a.toml", &with_base(list)).unwrap();
        let b = Scenario::parse("b.toml", &with_base(short)).unwrap();
        assert_eq!(a.base, b.base, "{list}");
        assert_eq!(a.start, b.start);
    }
    let sc = Scenario::parse(
        "l.toml",
        &with_base("joints = [\"R\", \"R\"]\nlinks = [0.7, 0.5]\nq_min = [-3, -3]\nq_max = [3, 3]"),
    )
    .unwrap();
    assert!(matches!(sc.base.two("test").unwrap().kind(), BaseKind::RR { .. }));
    assert_eq!(sc.joint_limits, Some([[-3.0, 3.0], [-3.0, 3.0]]));
}

/// Every bad joint list names its field and says what is valid.
#[test]
fn bad_joint_lists_name_the_field() {
    let rrr = "joints = [\"R\", \"R\", \"R\"]\nlinks = [0.5, 0.4, 0.3]";
    let cases: [(String, &str); 14] = [
        (
            "joints = []\nlinks = []".into(),
            "robot.base.joints: a base needs at least two actuated joints",
        ),
        ("joints = [\"R\"]\nlinks = [0.5]".into(), "got 1"),
        (
            "joints = [\"R\", \"X\"]\nlinks = [0.5, 0.4]".into(),
            "robot.base.joints[1]: unknown joint \"X\": each joint is \"R\" (revolute) or \"P\" (prismatic)",
        ),
        (
            "joints = [\"R\", \"R\", \"R\"]\nlinks = [0.5, 0.4]".into(),
            "robot.base.links: the RRR base needs one entry per joint (3)",
        ),
        (
            "joints = [\"R\", \"R\"]\nlinks = [0.5, 0.4]\nredundancy = \"min_speed\"".into(),
            "robot.base.redundancy: a two-joint base is not redundant",
        ),
        (
            format!("{rrr}\nredundancy = \"orientation\""),
            "robot.base.phi: redundancy = \"orientation\" holds the end-link angle",
        ),
        (
            format!("{rrr}\nredundancy = \"fastest\""),
            "robot.base.redundancy: must be \"min_speed\", \"joint_centre\" or \"orientation\"",
        ),
        (
            format!("{rrr}\nredundancy = \"joint_centre\""),
            "robot.base.redundancy: \"joint_centre\" pulls toward the middle",
        ),
        (
            format!("{rrr}\nphi = 0.0"),
            "robot.base.phi: is only read with robot.base.redundancy",
        ),
        (format!("{rrr}\nq_min = [-1, -1, -1]"), "robot.base.q_max: is missing"),
        (
            format!("{rrr}\nq_min = [-1, -1, -1]\nq_max = [1, 1]"),
            "robot.base.q_max: needs one value per joint (3",
        ),
        // the start lies outside the workspace (reach 1.2 m, start at 0.67 m from a far origin)
        (
            format!("{rrr}\norigin = [3.0, 0.0]"),
            "plan.start.x0: the RRR base cannot reach (0.6, 0.3)",
        ),
        // ... and outside the joint limits
        (
            format!("{rrr}\nq_min = [2.0, -3, -3]\nq_max = [3.0, 3, 3]\nq_start = [2.5, 0.5, 0.5]"),
            "plan.start.x0: reaching (0.6, 0.3) from the start guess (robot.base.q_start, else the middle of the ranges) needs joint 1",
        ),
        (
            "kind = \"RR\"\njoints = [\"R\", \"R\"]\nlinks = [0.5, 0.4]".into(),
            "robot.base.kind: give either kind",
        ),
    ];
    for (base, want) in cases {
        let msg = err(&base);
        assert!(msg.contains(want), "{base}:\n got  {msg}\n want {want}");
    }
    assert!(err("joints = [\"R\", \"P\"]\nlinks = [0.5, 0]")
        .contains("robot.base.links: a two-joint base is one of the four kinds"));
}

/// A valid redundant base parses with the joints of its starts, which place the base point
/// where the plan and the closed loop start (and hold the wrist at phi under "orientation").
#[test]
fn a_valid_redundant_base_carries_its_start_joints() {
    for (base, phi) in [
        (
            "joints = [\"R\", \"R\", \"R\"]\nlinks = [0.5, 0.4, 0.3]\nredundancy = \"orientation\"\nphi = 0.0",
            Some(0.0),
        ),
        (
            "joints = [\"P\", \"P\", \"R\"]\nlinks = [0, 0, 0.3]\nq_min = [-2, -2, -3]\nq_max = [2, 2, 3]\nredundancy = \"joint_centre\"",
            None,
        ),
    ] {
        let sc = Scenario::parse("s.toml", &with_base(base)).unwrap();
        let arm = sc.base.serial().expect("a serial base");
        assert_eq!(arm.phi, phi);
        assert_eq!(sc.base.m(), 3);
        for (q, s) in [(&arm.q_start, &sc.start), (&arm.q_track, &sc.track_start)] {
            let p = arm.base.forward(q).unwrap();
            assert!((p[0] - s[0]).hypot(p[1] - s[1]) < 1e-10, "{base}: {p:?}");
            if let Some(phi) = phi {
                assert!((arm.base.end_angle(q).unwrap() - phi).abs() < 1e-10);
            }
            assert!(arm.base.outside_limits(q).is_none());
        }
        // code that takes two joints only refuses it by field
        let e = sc.base.two("xynr export").unwrap_err().to_string();
        assert!(e.starts_with("robot.base.joints: the "), "{e}");
    }
}

/// A serial base's joint tables, one per joint, become its inertia; each bad table names its
/// field, a table beyond the joint count too, and an unknown key stays refused.
#[test]
fn serial_joint_tables_name_their_fields() {
    use crate::model::arm::ArmLink;
    let list = "joints = [\"R\", \"P\", \"R\"]\nlinks = [0.5, 0, 0.3]\nq_min = [-2, -0.5, -3]\nq_max = [2, 0.5, 3]";
    let j1 = "joint1 = { mass = 2.0, com = 0.25, inertia = 0.05 }";
    let j2 = "joint2 = { mass = 1.0 }";
    let j3 = "joint3 = { mass = 0.5, com = 0.15, inertia = 0.004 }";
    let good = format!("{list}\n{j1}\n{j2}\n{j3}");
    let sc = Scenario::parse("s.toml", &with_base(&good)).unwrap();
    let inertia = sc.base.serial().unwrap().inertia.as_ref().expect("masses");
    assert_eq!(
        inertia.links(),
        [
            ArmLink::Revolute {
                mass: 2.0,
                com: 0.25,
                inertia: 0.05
            },
            ArmLink::Prismatic { mass: 1.0 },
            ArmLink::Revolute {
                mass: 0.5,
                com: 0.15,
                inertia: 0.004
            },
        ]
    );
    let none = Scenario::parse("s.toml", &with_base(list)).unwrap();
    assert!(none.base.serial().unwrap().inertia.is_none());
    let cases = [
        (
            format!("{list}\n{j1}\n{j3}"),
            "robot.base.joint2: is missing while robot.base.joint1 is given",
        ),
        (
            format!("{good}\njoint4 = {{ mass = 1.0 }}"),
            "robot.base.joint4: the RPR base has 3 joints",
        ),
        (
            good.replace("mass = 1.0", "mass = 1.0, inertia = 0.1"),
            "robot.base.joint2.inertia: joint 2 is prismatic",
        ),
        (
            good.replace(", inertia = 0.004", ""),
            "robot.base.joint3.inertia: is missing",
        ),
        (
            good.replace("mass = 0.5", "mass = -0.5"),
            "robot.base.joint3.mass: must be a positive",
        ),
        (
            good.replace("com = 0.25", "com = 0.75"),
            "robot.base.joint1.com: the centre of mass 0.75 m is off the link",
        ),
        (
            good.replace("inertia = 0.05", "inertia = nan"),
            "robot.base.joint1.inertia: must be a finite",
        ),
        (
            good.replace("joint2 = { mass = 1.0 }", "joint2 = { mass = 1.0, spin = 2 }"),
            "robot.base.joint2: unknown field `spin`",
        ),
        (
            format!("{good}\njoint_3 = 1"),
            "robot.base.joint_3: unknown field `joint_3`",
        ),
        (format!("{good}\nlnks = [1]"), "robot.base.lnks: unknown field `lnks`"),
    ];
    for (base, want) in cases {
        let e = err(&base);
        assert!(e.contains(want), "{base}\n{e}");
    }
    // a two-joint base refuses a third table by name too
    let rr = "kind = \"RR\"\nlinks = [0.7, 0.5]\njoint1 = { mass = 1.0, com = 0.3, inertia = 0.01 }\njoint2 = { mass = 1.0, com = 0.2, inertia = 0.01 }\njoint3 = { mass = 1.0 }";
    let e = err(rr);
    assert!(e.contains("robot.base.joint3: the RR base has 2 joints"), "{e}");
}
