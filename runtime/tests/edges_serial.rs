//! Serial bases (three or more joints) at their edges, as a hostile user meets them: axis
//! angles written where they are not read, start guesses outside the joint ranges, redundancy
//! gains faster than the joint trajectory's steps, values too large to print in full, chains
//! whose start the search could not find, and failed runs beside an earlier run's files. Each
//! bad input is refused naming its field, without a panic.

use runtime::model::{Redundancy, SerialBase, SerialJoint};
use runtime::Scenario;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

const RRR: &str = include_str!("../../scenarios/arm-rrr-wrist-level.toml");
const PPR: &str = include_str!("../../scenarios/gantry-ppr.toml");
const RR: &str = include_str!("../../scenarios/arm-rr-gravity.toml");

/// `text` with `from` replaced, which must be there.
fn edit(text: &str, from: &str, to: &str) -> String {
    assert!(text.contains(from), "{from:?} is not in the scenario");
    text.replacen(from, to, 1)
}

/// The parse error of `text`, which must be refused.
fn refused(text: &str) -> String {
    let e = Scenario::parse("edge.toml", text)
        .expect_err("the scenario was accepted")
        .to_string();
    assert!(!e.contains("panicked"), "{e}");
    e
}

fn xynr(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_xynr"))
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .output()
        .unwrap()
}

fn said(o: &Output) -> String {
    format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

fn write(dir: &Path, file: &str, text: &str) -> PathBuf {
    let p = dir.join(file);
    std::fs::write(&p, text).unwrap();
    p
}

/// An R joint's entry of `axes` is not read: a value there (a typo for a P joint's, or a NaN)
/// was silently dropped; it is now refused by its index, and so is any non-finite entry.
#[test]
fn an_axis_angle_at_a_revolute_joint_is_refused_by_its_index() {
    let e = refused(&edit(
        RRR,
        "links = [2.0, 1.5, 0.5]",
        "links = [2.0, 1.5, 0.5]\naxes = [0.0, 1.0, 0.0]",
    ));
    assert!(
        e.contains("robot.base.axes[1]: joint 2 is revolute") && e.contains("give 0"),
        "{e}"
    );
    let nan = edit(
        PPR,
        "links = [0.0, 0.0, 0.4]",
        "links = [0.0, 0.0, 0.4]\naxes = [0.0, 1.5707963267948966, nan]",
    );
    let e = refused(&nan);
    assert!(e.contains("robot.base.axes[2]: must be a finite number"), "{e}");
    // the P slides' axes are still taken, the R joint's 0 too
    let fine = edit(
        PPR,
        "links = [0.0, 0.0, 0.4]",
        "links = [0.0, 0.0, 0.4]\naxes = [0.0, 1.5707963267948966, 0.0]",
    );
    Scenario::parse("fine.toml", &fine).unwrap();
}

/// `q_start` is where the start's search begins: outside the joint ranges it could only lead to
/// a solution outside them, which was then refused as the plan's start; it is refused itself.
#[test]
fn a_start_guess_outside_the_joint_ranges_is_refused_by_its_index() {
    let e = refused(&edit(RRR, "q_start = [0.3, 1.8, -2.1]", "q_start = [5.3, 1.8, -2.1]"));
    assert!(
        e.contains("robot.base.q_start[0]: joint 1 starts its search at 5.3, outside its range")
            && e.contains("[-1, 2.5]"),
        "{e}"
    );
    let e = refused(&edit(RRR, "q_start = [0.3, 1.8, -2.1]", "q_start = [0.3, 1.8, 1e300]"));
    assert!(e.contains("robot.base.q_start[2]") && e.contains("at 1e300,"), "{e}");
}

/// A redundancy gain far beyond 1/sim.dt made the joint trajectory's RK4 steps unstable: the
/// joints ran off the base point and the check blamed a singular pose (or overflowed, at 1e300).
/// Such a gain is refused by field with the largest one the steps follow.
#[test]
fn a_redundancy_gain_too_fast_for_the_time_step_is_refused_by_field() {
    let orientation = "redundancy = \"orientation\"\nphi = 0.0";
    for (gain, written) in [("1e6", "1000000"), ("1e300", "1e300")] {
        let e = refused(&edit(
            RRR,
            orientation,
            &format!("{orientation}\nredundancy_gain = {gain}"),
        ));
        assert!(
            e.contains(&format!(
                "robot.base.redundancy_gain: {written} 1/s is too fast for sim.dt = 0.01 s"
            )) && e.contains("at most 16/sim.dt = 1600 1/s"),
            "{e}"
        );
    }
    // joint_centre's gain too; a smaller step takes the same gain
    let e = refused(&edit(PPR, "redundancy_gain = 0.5", "redundancy_gain = 2000.0"));
    assert!(e.contains("robot.base.redundancy_gain: 2000 1/s"), "{e}");
    let finer = edit(
        &edit(PPR, "redundancy_gain = 0.5", "redundancy_gain = 2000.0"),
        "dt = 0.01",
        "dt = 0.005",
    );
    Scenario::parse("finer.toml", &finer).unwrap();
}

/// Values such as 1e300 were printed digit by digit (a 300-digit guess, angle or point in one
/// message); they are written in exponent form, and the unreachable point is said once.
#[test]
fn huge_values_in_start_errors_are_written_in_exponent_form() {
    let e = refused(&edit(RRR, "phi = 0.0", "phi = 1e300"));
    assert!(e.contains("with the end-link angle 1e300 "), "{e}");
    let e = refused(&edit(
        RRR,
        "start = { x0 = 1.0, y0 = 1.0,",
        "start = { x0 = 1e300, y0 = 1.0,",
    ));
    assert!(
        e.contains("plan.start.x0: the RRR base cannot reach (1e300, 1): the RRR base finds no joints"),
        "{e}"
    );
    assert!(e.len() < 400, "{} characters: {e}", e.len());
    // the guess too, when no range bounds it
    let free = edit(
        &edit(RRR, "q_min = [-1.0, 0.2, -3.0]\nq_max = [2.5, 2.8, 0.5]\n", ""),
        "q_start = [0.3, 1.8, -2.1]",
        "q_start = [1e300, 1.8, -2.1]",
    );
    let e = refused(&free);
    assert!(e.contains("from the guess [1e300, 1.8, -2.1]"), "{e}");
}

/// A twelve-link arm (links 0.25 m, reach 3 m) from the default guess (0.5 rad at every joint,
/// the arm curled almost into a circle): the pull toward the guess held the search 6.6 cm short
/// of (1, 1), well inside the workspace. The search now finishes on the task alone.
#[test]
fn a_long_chain_reaches_a_point_inside_its_workspace_from_a_curled_guess() {
    let base = SerialBase::new(
        vec![SerialJoint::revolute(0.25); 12],
        [0.0, 0.0],
        None,
        Redundancy::MinSpeed,
    )
    .unwrap();
    let guess = [0.5; 12];
    for p in [[1.0, 1.0], [2.9, 0.0], [0.0, -1.5]] {
        let q = base.inverse_near(p, None, &guess).unwrap();
        let x = base.forward(&q).unwrap();
        assert!((x[0] - p[0]).hypot(x[1] - p[1]) < 1e-12, "{p:?}: {x:?}");
    }
    // the same through a scenario, whose default guess it is
    let links = format!("joints = {:?}\nlinks = {:?}", ["R"; 12], [0.25; 12]);
    let twelve = edit(
        &edit(
            &edit(RRR, "joints = [\"R\", \"R\", \"R\"]\nlinks = [2.0, 1.5, 0.5]", &links),
            "redundancy = \"orientation\"\nphi = 0.0\nq_min = [-1.0, 0.2, -3.0]\nq_max = [2.5, 2.8, 0.5]\nq_start = [0.3, 1.8, -2.1]",
            "",
        ),
        "joint1 = { mass = 4.0, com = 1.0, inertia = 1.3333333333333333 }\njoint2 = { mass = 3.0, com = 0.75, inertia = 0.5625 }\njoint3 = { mass = 1.0, com = 0.25, inertia = 0.020833333333333332 }",
        "",
    );
    let twelve = edit(
        &twelve,
        "joint_speed = [1.0, 1.0, 1.0]\njoint_accel = [2.0, 2.0, 2.0]\ntorque = [400.0, 300.0, 100.0]",
        "",
    );
    let sc = Scenario::parse("twelve.toml", &twelve).unwrap();
    assert_eq!(sc.base.m(), 12);
}

/// Exactly at the stretched pose a min_speed arm's search stalled 0.64 m away and called the
/// point unreachable; it now reaches it and says what is wrong there: a singular pose.
#[test]
fn a_start_at_the_stretched_pose_is_reported_as_singular() {
    let stretched = edit(
        &edit(
            &edit(
                RRR,
                "redundancy = \"orientation\"\nphi = 0.0",
                "redundancy = \"min_speed\"",
            ),
            "q_min = [-1.0, 0.2, -3.0]\nq_max = [2.5, 2.8, 0.5]\n",
            "",
        ),
        "start = { x0 = 1.0, y0 = 1.0,",
        "start = { x0 = 4.0, y0 = 0.0,",
    );
    let e = refused(&stretched);
    assert!(
        e.contains("plan.start.x0: at (4, 0): RRR base at a kinematic singularity"),
        "{e}"
    );
}

/// A run refused for a serial base's input leaves the files of the earlier run of the same
/// scenario as they were, and never panics.
#[test]
fn a_refused_serial_run_keeps_the_earlier_runs_files() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let good = write(dir.path(), "good.toml", PPR);
    let o = xynr(&["run", good.to_str().unwrap(), "--out", out.to_str().unwrap()]);
    assert!(o.status.success(), "{}", said(&o));
    let csv = out.join("gantry-ppr.csv");
    let before = std::fs::read(&csv).unwrap();
    for (file, text, field) in [
        (
            "gain.toml",
            edit(PPR, "redundancy_gain = 0.5", "redundancy_gain = 1e6"),
            "robot.base.redundancy_gain",
        ),
        (
            "guess.toml",
            edit(PPR, "q_start = [0.67, 0.77, 0.6]", "q_start = [0.67, 0.77, 6.0]"),
            "robot.base.q_start[2]",
        ),
        (
            "axes.toml",
            edit(
                PPR,
                "links = [0.0, 0.0, 0.4]",
                "links = [0.0, 0.0, 0.4]\naxes = [0.0, 1.5707963267948966, 0.3]",
            ),
            "robot.base.axes[2]",
        ),
    ] {
        let bad = write(dir.path(), file, &text);
        let o = xynr(&["run", bad.to_str().unwrap(), "--out", out.to_str().unwrap()]);
        let s = said(&o);
        assert!(
            !o.status.success() && s.contains(field) && !s.contains("panicked"),
            "{file}: {s}"
        );
        assert_eq!(std::fs::read(&csv).unwrap(), before, "{file} replaced the earlier CSV");
    }
}

/// `elbow` picks a two-joint base's branch and was silently ignored by a longer chain; it is
/// refused there, and still taken by a two-joint list.
#[test]
fn an_elbow_given_to_a_longer_chain_is_refused() {
    let b = "joints = [\"R\", \"R\", \"R\"]\nlinks = [2.0, 1.5, 0.5]";
    let e = refused(&edit(RRR, b, &format!("{b}\nelbow = \"left\"")));
    assert!(
        e.contains("robot.base.elbow: picks a two-joint base's branch; the RRR base's start joints are sought from robot.base.q_start"),
        "{e}"
    );
}

/// `kind = "RRR"` was told that its `redundancy` field is only read with a joint list (the
/// kind itself was checked last); the kind is checked first and pointed to the joint list.
#[test]
fn a_kind_of_three_letters_is_pointed_to_the_joint_list() {
    let e = refused(&edit(RRR, "joints = [\"R\", \"R\", \"R\"]", "kind = \"RRR\""));
    assert!(
        e.contains("robot.base.kind: must be one of RR, RP, PR, PP, got \"RRR\"; a base of three or more joints is a joints list instead: joints = [\"R\", \"R\", \"R\"]"),
        "{e}"
    );
    let e = refused(&edit(RRR, "joints = [\"R\", \"R\", \"R\"]", "kind = \"XY\""));
    assert!(
        e.contains("robot.base.kind: must be one of RR, RP, PR, PP, got \"XY\"") && !e.contains("joints list instead"),
        "{e}"
    );
}

/// A range of ±1e300 was taken: under joint_centre the middle of [-1e300, 2.5] is pulled toward
/// at the gain and the joint rates overflowed ("numerical overflow while computing base forward
/// acceleration", no field). Values beyond ±1e6 are refused by index.
#[test]
fn a_joint_range_beyond_any_joints_is_refused_by_its_index() {
    let e = refused(&edit(PPR, "q_min = [0.0, 0.0, -0.8]", "q_min = [-1e300, 0.0, -0.8]"));
    assert!(
        e.contains("robot.base.q_min[0]: -1e300 is beyond ±1e6 (rad for R, m for P)"),
        "{e}"
    );
    let e = refused(&edit(RRR, "q_max = [2.5, 2.8, 0.5]", "q_max = [2.5, 2.8, 1e7]"));
    assert!(e.contains("robot.base.q_max[2]: 10000000 is beyond"), "{e}");
    // a wide range a real joint may have (several turns) is taken
    let wide = edit(RRR, "q_min = [-1.0, 0.2, -3.0]", "q_min = [-20.0, 0.2, -3.0]");
    Scenario::parse("wide.toml", &wide).unwrap();
}

/// `axes = [0, 90, 0]` (degrees) was taken as 90 rad, a slide at 90 − 14·2π = 2.04 rad from its
/// link; an axis beyond a full turn is refused by index with the radian value of a right angle.
#[test]
fn an_axis_angle_in_degrees_is_refused_by_its_index() {
    let e = refused(&edit(
        PPR,
        "links = [0.0, 0.0, 0.4]",
        "links = [0.0, 0.0, 0.4]\naxes = [0.0, 90.0, 0.0]",
    ));
    assert!(
        e.contains("robot.base.axes[1]: 90 rad is more than a full turn") && e.contains("1.5707963267948966"),
        "{e}"
    );
}

/// Under the orientation rule the end-link angle is held at phi: a start that only a joint
/// outside its range reaches with that angle says so, and offers changing phi.
#[test]
fn a_start_out_of_range_under_the_held_angle_names_phi() {
    let e = refused(&edit(RRR, "phi = 0.0", "phi = 3.14159"));
    assert!(
        e.contains("plan.start.x0: reaching (1, 1) with the end-link angle robot.base.phi = 3.14159")
            && e.contains("move the point, change phi or give a q_start"),
        "{e}"
    );
}

/// `min_speed` adds no null-space motion, so a `redundancy_gain` beside it was silently unused;
/// it is refused by field, as `phi` beside a rule that does not read it is.
#[test]
fn a_gain_beside_min_speed_is_refused_by_field() {
    let e = refused(&edit(
        RRR,
        "redundancy = \"orientation\"\nphi = 0.0",
        "redundancy = \"min_speed\"\nredundancy_gain = 5.0",
    ));
    assert!(
        e.contains("robot.base.redundancy_gain: is not read by redundancy = \"min_speed\""),
        "{e}"
    );
}

/// An RRP arm (links 1, 0, 0) holding its end-link angle starts at a pose where that angle
/// cannot turn with the base point held: the start passed, and the joint trajectory failed at
/// t = 0 with no state named. The start's rule is checked with its Jacobian, naming the state.
#[test]
fn a_start_where_the_held_angle_cannot_turn_is_refused_naming_the_state() {
    let rrp = edit(
        &edit(
            &edit(
                RRR,
                "joints = [\"R\", \"R\", \"R\"]\nlinks = [2.0, 1.5, 0.5]",
                "joints = [\"R\", \"R\", \"P\"]\nlinks = [1.0, 0.0, 0.0]",
            ),
            "q_min = [-1.0, 0.2, -3.0]\nq_max = [2.5, 2.8, 0.5]\nq_start = [0.3, 1.8, -2.1]",
            "",
        ),
        "joint1 = { mass = 4.0, com = 1.0, inertia = 1.3333333333333333 }\njoint2 = { mass = 3.0, com = 0.75, inertia = 0.5625 }\njoint3 = { mass = 1.0, com = 0.25, inertia = 0.020833333333333332 }",
        "",
    );
    let e = refused(&rrp);
    assert!(
        e.contains("plan.start.x0: at (1, 1): RRP base at a kinematic singularity")
            && e.contains("the end-link angle cannot turn while the base point is held"),
        "{e}"
    );
}

/// A chain singular at every pose (an RRR arm of zero links, a PPP gantry of parallel slides)
/// was refused only at its start, as unreachable or singular there; it is refused by the field
/// that makes it so.
#[test]
fn a_base_singular_at_every_pose_is_refused_by_field() {
    let zero = edit(RRR, "links = [2.0, 1.5, 0.5]", "links = [0.0, 0.0, 0.0]");
    let e = refused(&edit(
        &zero,
        "joint1 = { mass = 4.0, com = 1.0, inertia = 1.3333333333333333 }\njoint2 = { mass = 3.0, com = 0.75, inertia = 0.5625 }\njoint3 = { mass = 1.0, com = 0.25, inertia = 0.020833333333333332 }",
        "",
    ));
    assert!(
        e.contains("robot.base.links: the RRR base cannot move its base point in two directions at any pose"),
        "{e}"
    );
    let parallel = edit(
        &edit(PPR, "joints = [\"P\", \"P\", \"R\"]", "joints = [\"P\", \"P\", \"P\"]"),
        "links = [0.0, 0.0, 0.4]",
        "links = [0.0, 0.0, 0.0]\naxes = [0.0, 0.0, 3.141592653589793]",
    );
    let e = refused(&parallel);
    assert!(
        e.contains("robot.base.axes: the PPP base cannot move its base point in two directions"),
        "{e}"
    );
    // an origin far away does not make a sound chain look singular
    let far = edit(
        RRR,
        "links = [2.0, 1.5, 0.5]",
        "links = [2.0, 1.5, 0.5]\norigin = [1e300, 0.0]",
    );
    let e = refused(&far);
    assert!(e.contains("plan.start.x0: the RRR base cannot reach (1, 1)"), "{e}");
}

/// A link of 1e300 m beside links of a metre was refused as singular everywhere (the others
/// vanish in its rounding), blaming zero links; it is refused by index as no arm's link.
#[test]
fn a_link_beyond_any_arms_is_refused_by_its_index() {
    let e = refused(&edit(RRR, "links = [2.0, 1.5, 0.5]", "links = [2.0, 1.5, 1e300]"));
    assert!(e.contains("robot.base.links[2]: 1e300 m is beyond ±1e6 m"), "{e}");
    let e = refused(&edit(PPR, "links = [0.0, 0.0, 0.4]", "links = [-1e300, 0.0, 0.4]"));
    assert!(e.contains("robot.base.links[0]: -1e300 m is beyond"), "{e}");
}

/// A per-joint bound list of the wrong length told every bound its units as "rad or N m ...,
/// m or N": each bound now gives its own.
#[test]
fn a_per_joint_bound_of_the_wrong_length_gives_its_own_units() {
    for (line, units) in [
        (
            "joint_speed = [1.0, 1.0, 1.0]",
            "(rad/s for a revolute joint, m/s for a prismatic one)",
        ),
        (
            "joint_accel = [2.0, 2.0, 2.0]",
            "(rad/s^2 for a revolute joint, m/s^2 for a prismatic one)",
        ),
        (
            "torque = [400.0, 300.0, 100.0]",
            "(N m for a revolute joint, N for a prismatic one)",
        ),
    ] {
        let name = line.split(' ').next().unwrap();
        let e = refused(&edit(RRR, line, &format!("{name} = [1.0, 1.0]")));
        assert!(
            e.contains(&format!(
                "plan.limits.{name}: give 3 bounds, one per actuated joint {units}, got 2 values"
            )),
            "{e}"
        );
    }
}

/// Five thousand joints took 40 s to fail at the start (m × m matrices in every step), and more
/// would exhaust memory; a base past 100 joints is refused by field at once, 100 still taken.
#[test]
fn a_base_of_more_than_a_hundred_joints_is_refused_by_field() {
    let chain = |m: usize| {
        let base = format!(
            "joints = {:?}\nlinks = {:?}\nq_start = {:?}",
            vec!["R"; m],
            vec![4.0 / m as f64; m],
            vec![0.01; m]
        );
        format!(
            "name = \"long\"\n[robot]\ngravity = 0.0\n[robot.base]\n{base}\n[[robot.passive]]\nrod = 1.0\n[plan]\nduration = 4.0\nstart = {{ x0 = 1.0, y0 = 1.0, theta = [0.0] }}\ngoal = {{ x0 = 2.0, y0 = 1.0, theta = [0.0] }}\nzeta_start = [0.1, 0.0]\nzeta_goal = [0.1, 0.0]\n[sim]\ndt = 0.01\n"
        )
    };
    let e = refused(&chain(5000));
    assert!(
        e.contains("robot.base.joints: a base takes at most 100 joints, got 5000"),
        "{e}"
    );
    assert_eq!(Scenario::parse("hundred.toml", &chain(100)).unwrap().base.m(), 100);
}

/// A noise σ or a push amplitude of 1e300 overflowed the closed loop's state at t = 0 and the
/// robust CSV's stop_reason said "zeta_1^(0) = NaN" (a period of 1e300 s, "cx[0] is not finite
/// (inf)"): such a range is refused by its field, on a two-joint base and on a serial one, and
/// a sweep at the bounds writes no NaN or inf anywhere.
#[test]
fn a_perturbation_range_beyond_the_physical_is_refused_by_field() {
    for base in [RR, RRR] {
        for (key, range, shown) in [
            ("noise", "[0.0, 1e300]", "[0, 1e300]"),
            ("push", "[-1e300, 0.1]", "[-1e300, 0.1]"),
            ("period", "[0.001, 1e300]", "[0.001, 1e300]"),
        ] {
            let e = refused(&format!("{base}\n[robust]\n{key} = {range}\n"));
            assert!(
                e.contains(&format!("robust.{key}: each end must lie within ±1e3 ("))
                    && e.contains(&format!("got {shown}; sweep up to at most 1e3")),
                "{e}"
            );
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let text =
        format!("{RRR}\n[robust]\nnoise = [1e3, 1e3]\npush = [-1e3, 1e3]\nperiod = [1e3, 1e3]\nquick_points = 2\n");
    let file = write(dir.path(), "bound.toml", &text);
    let out = dir.path().join("out");
    let o = xynr(&[
        "robust",
        "--quick",
        file.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", said(&o));
    let csv = std::fs::read_to_string(out.join("arm-rrr-wrist-level-robust.csv")).unwrap();
    assert!(csv.lines().count() > 5, "{csv}");
    let mut words = csv.split(|c: char| !c.is_alphanumeric());
    assert!(
        !words.any(|w| w == "NaN" || w == "inf"),
        "a non-finite number in the CSV:\n{csv}"
    );
}

/// Values of 1e300 or 1e-300 were written out in full (hundreds of digits) in a serial base's
/// messages: a centre of mass off the link, a joint bound the plan breaks, an unreachable base
/// point. They are written in exponent form.
#[test]
fn tiny_and_huge_values_in_messages_are_written_in_exponent_form() {
    let e = refused(&edit(
        RRR,
        "joint1 = { mass = 4.0, com = 1.0,",
        "joint1 = { mass = 4.0, com = 1e300,",
    ));
    assert!(
        e.contains("robot.base.joint1.com: the centre of mass 1e300 m is off the link"),
        "{e}"
    );
    let dir = tempfile::tempdir().unwrap();
    let slow = write(
        dir.path(),
        "slow.toml",
        &edit(RRR, "joint_speed = [1.0, 1.0, 1.0]", "joint_speed = [1e-300, 1.0, 1.0]"),
    );
    let s = said(&xynr(&["check", slow.to_str().unwrap()]));
    assert!(s.contains("|dq1| exceeds the bound 1e-300 from t"), "{s}");
    for s in [e, s] {
        assert!(!s.contains("00000000000"), "a number in full: {s}");
    }
}

/// The joints losing the base point in mid-plan (an RRR arm folded up at the origin on the
/// way from (1, 1) to (-1, -1)) named no field; the message now says what to change.
#[test]
fn losing_the_base_point_in_mid_plan_names_what_to_change() {
    let mut text = RRR.to_string();
    for line in [
        "q_min = [-1.0, 0.2, -3.0]\n",
        "q_max = [2.5, 2.8, 0.5]\n",
        "q_start = [0.3, 1.8, -2.1]\n",
    ] {
        text = edit(&text, line, "");
    }
    text = edit(
        &text,
        "redundancy = \"orientation\"\nphi = 0.0\n",
        "redundancy = \"min_speed\"\n",
    );
    text = edit(
        &text,
        "joint_speed = [1.0, 1.0, 1.0]\njoint_accel = [2.0, 2.0, 2.0]\ntorque = [400.0, 300.0, 100.0]\n",
        "",
    );
    text = edit(
        &text,
        "goal  = { x0 = 2.0, y0 = 1.0,",
        "goal  = { x0 = -1.0, y0 = -1.0,",
    );
    let dir = tempfile::tempdir().unwrap();
    let file = write(dir.path(), "fold.toml", &text);
    let o = xynr(&["check", file.to_str().unwrap()]);
    let s = said(&o);
    assert!(!o.status.success() && !s.contains("panicked"), "{s}");
    assert!(
        s.contains("the RRR base's joints lose the base point between t = "),
        "{s}"
    );
    assert!(
        s.contains("(plan.start, plan.goal or [[plan.via]] elsewhere") && s.contains("or change robot.base.links"),
        "{s}"
    );
}

/// `xynr export --hinge-offset 1e300` wrote 1e300 into the MJCF; an offset beyond a whole joint
/// spacing (a hinge's error, not another robot) is refused by the flag, and nothing is written.
#[test]
fn a_hinge_offset_beyond_a_joint_spacing_is_refused_by_the_flag() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("out");
    let file = write(dir.path(), "rrr.toml", RRR);
    for offset in ["1e300", "0.7"] {
        let o = xynr(&[
            "export",
            file.to_str().unwrap(),
            "--lang",
            "mjcf",
            "--hinge-offset",
            offset,
            "--out",
            out.to_str().unwrap(),
        ]);
        let s = said(&o);
        assert!(!o.status.success(), "{offset}: {s}");
        assert!(
            s.contains(&format!("--hinge-offset {offset}: must be a finite distance"))
                && s.contains("at most that spacing")
                && s.contains("give a smaller --hinge-offset"),
            "{offset}: {s}"
        );
        assert!(
            !out.join("arm-rrr-wrist-level.xml").exists(),
            "{offset}: a file was written"
        );
    }
    let o = xynr(&[
        "export",
        file.to_str().unwrap(),
        "--lang",
        "mjcf",
        "--hinge-offset",
        "0.05",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", said(&o));
    assert!(out.join("arm-rrr-wrist-level.xml").exists());
}

/// A value of the wrong type (`phi = "0"`) gave a line and column but no field; the error now
/// names the dotted field as well, in a serial base's table and elsewhere.
#[test]
fn a_value_of_the_wrong_type_names_its_dotted_field() {
    for (from, to, key) in [
        ("phi = 0.0", "phi = \"0\"", "robot.base.phi"),
        (
            "joint_speed = [1.0, 1.0, 1.0]",
            "joint_speed = 1",
            "plan.limits.joint_speed",
        ),
        ("duration = 10.0", "duration = [10.0]", "plan.duration"),
        (
            "[[robot.passive]]\nrod = 1.0",
            "[[robot.passive]]\nrod = \"1\"",
            // an array of tables gives no index (the line says which)
            "robot.passive.rod",
        ),
    ] {
        let e = refused(&edit(RRR, from, to));
        assert!(
            e.contains(", line ")
                && e.contains(&format!(": {key}: "))
                && e.contains(&format!("give {key} a value of that type")),
            "{key}: {e}"
        );
    }
    // a syntax error keeps its line and column alone
    let e = refused(&edit(RRR, "phi = 0.0", "phi = = 0.0"));
    assert!(
        e.contains(", line 14, column 7: ") && !e.contains("a value of that type"),
        "{e}"
    );
}
