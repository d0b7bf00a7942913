//! Each bad serial base of the list is refused at parse time with an error that opens
//! with the field to fix: an empty or one-joint base, an unknown joint letter, a links list of
//! the wrong length (short, long or missing), a redundancy mode for a non-redundant base,
//! `orientation` without a φ, and a start (the plan's, its goal, the closed loop's) outside the
//! workspace or outside the joint limits. Each case edits the RRR example, so that everything
//! else in the file is valid; the unedited file parses.

use runtime::app::Scenario;

const RRR: &str = include_str!("../../scenarios/arm-rrr-wrist-level.toml");

/// The RRR example with each (from, to) of `edits` replaced, every `from` present.
fn edited(edits: &[(&str, &str)]) -> String {
    let mut text = RRR.to_string();
    for (from, to) in edits {
        assert!(text.contains(from), "{from:?} is not in the example");
        text = text.replace(from, to);
    }
    text
}

/// The RRR example's other lines cut down to a two-joint base (links, ranges, start guess,
/// masses and per-joint bounds of two joints), its redundancy lines replaced by `redundancy`.
fn two_joints(redundancy: &str) -> String {
    edited(&[
        ("joints = [\"R\", \"R\", \"R\"]", "joints = [\"R\", \"R\"]"),
        ("links = [2.0, 1.5, 0.5]", "links = [2.0, 1.5]"),
        ("redundancy = \"orientation\"\nphi = 0.0\n", redundancy),
        ("q_min = [-1.0, 0.2, -3.0]", "q_min = [-1.0, 0.2]"),
        ("q_max = [2.5, 2.8, 0.5]", "q_max = [2.5, 2.8]"),
        ("q_start = [0.3, 1.8, -2.1]\n", ""),
        (
            "joint3 = { mass = 1.0, com = 0.25, inertia = 0.020833333333333332 }\n",
            "",
        ),
        ("joint_speed = [1.0, 1.0, 1.0]", "joint_speed = [1.0, 1.0]"),
        ("joint_accel = [2.0, 2.0, 2.0]", "joint_accel = [2.0, 2.0]"),
        ("torque = [400.0, 300.0, 100.0]", "torque = [400.0, 300.0]"),
    ])
}

#[test]
fn every_bad_serial_base_names_its_field() {
    assert!(Scenario::parse("rrr.toml", RRR).is_ok());
    // the two-joint cut is itself valid without a redundancy mode
    Scenario::parse("rr.toml", &two_joints("")).unwrap();
    let three = "joints = [\"R\", \"R\", \"R\"]";
    let links = "links = [2.0, 1.5, 0.5]";
    let cases: Vec<(&str, String, &str)> = vec![
        (
            "empty base",
            edited(&[(three, "joints = []"), (links, "links = []")]),
            "robot.base.joints: ",
        ),
        (
            "one joint",
            edited(&[(three, "joints = [\"R\"]"), (links, "links = [2.0]")]),
            "robot.base.joints: ",
        ),
        (
            "unknown letter",
            edited(&[(three, "joints = [\"R\", \"X\", \"R\"]")]),
            "robot.base.joints[1]: ",
        ),
        (
            "lower-case letter",
            edited(&[(three, "joints = [\"R\", \"R\", \"r\"]")]),
            "robot.base.joints[2]: ",
        ),
        (
            "two letters in one entry",
            edited(&[(three, "joints = [\"RR\", \"R\"]")]),
            "robot.base.joints[0]: ",
        ),
        (
            "links too short",
            edited(&[(links, "links = [2.0, 1.5]")]),
            "robot.base.links: ",
        ),
        (
            "links too long",
            edited(&[(links, "links = [2.0, 1.5, 0.5, 0.3]")]),
            "robot.base.links: ",
        ),
        (
            "links missing",
            edited(&[(&format!("{links}\n"), "")]),
            "robot.base.links: ",
        ),
        (
            "min_speed on two joints",
            two_joints("redundancy = \"min_speed\"\n"),
            "robot.base.redundancy: ",
        ),
        (
            "joint_centre on two joints",
            two_joints("redundancy = \"joint_centre\"\n"),
            "robot.base.redundancy: ",
        ),
        (
            "orientation on two joints",
            two_joints("redundancy = \"orientation\"\nphi = 0.0\n"),
            "robot.base.redundancy: ",
        ),
        (
            "orientation without phi",
            edited(&[("phi = 0.0\n", "")]),
            "robot.base.phi: ",
        ),
        (
            "start outside the workspace",
            edited(&[("start = { x0 = 1.0,", "start = { x0 = 9.0,")]),
            "plan.start.x0: ",
        ),
        (
            "goal outside the workspace",
            edited(&[("goal  = { x0 = 2.0,", "goal  = { x0 = 9.0,")]),
            "plan.goal.x0: ",
        ),
        (
            "closed-loop start outside the workspace",
            edited(&[("start = { x0 = 0.95,", "start = { x0 = 9.0,")]),
            "track.start.x0: ",
        ),
        (
            // the plan's start needs q1 = 0.27, below this q_min (the search's guess, q_start,
            // inside the range: a guess outside it is its own error, robot.base.q_start[k])
            "start outside the joint limits",
            edited(&[
                ("q_min = [-1.0, 0.2, -3.0]", "q_min = [0.5, 0.2, -3.0]"),
                ("q_start = [0.3, 1.8, -2.1]", "q_start = [0.6, 1.8, -2.1]"),
            ]),
            "plan.start.x0: ",
        ),
    ];
    for (what, text, field) in cases {
        let e = match Scenario::parse("bad.toml", &text) {
            Ok(_) => panic!("{what}: accepted"),
            Err(e) => e.to_string(),
        };
        assert!(
            e.starts_with(field),
            "{what}: the error does not open with {field:?}:\n{e}"
        );
        // it says what to do, not only what is wrong, and carries no NaN
        assert!(e.len() > field.len() + 20 && !e.contains("NaN"), "{what}: {e}");
    }
}
