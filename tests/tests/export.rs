//! `xynr export` round-trips the plan. The C header is written by the command's function, compiled
//! with `xynr_plan.c` under `-std=c99 -Wall -Wextra -Werror -pedantic` into a program that
//! evaluates the exported plan's jet at times read from stdin; at 1000 random times (and both
//! ends) every order 0..=2n+2 equals the runtime's `Plan::jet_at` within 1e-12 of that order's
//! scale (its largest magnitude over the samples). The Rust module's numbers read back to the
//! planner's bits, and its `PlanJet` gives the same jet. A serial base in the export reaches the
//! on-board joint-rate resolution with the same bits in C and Rust. Without a C compiler the C
//! half prints why and passes.

use std::io::Write;
use std::path::Path;
use std::process::{Command, Stdio};

use rand::Rng;
use runtime::app::Scenario;
use runtime::plan::Plan;
use runtime::plan::{ident, Export};
use runtime::sim::gains_from_poles;
use xynr_tests::c::{c_dir, compiler, link};

const TIMES: usize = 1000;

fn scenario(name: &str) -> Scenario {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("../scenarios/{name}.toml"));
    Scenario::parse(name, &std::fs::read_to_string(path).unwrap()).unwrap()
}

fn plan_of(sc: &Scenario) -> Plan {
    runtime::app::resolve(sc).unwrap().plan
}

/// 1000 random times in [0, T] and the two ends.
fn times(t_end: f64) -> Vec<f64> {
    let mut r = xynr_tests::rng(25);
    let mut v: Vec<f64> = (0..TIMES).map(|_| r.gen_range(0.0..t_end)).collect();
    v.extend([0.0, t_end]);
    v
}

/// Asserts that `got[i]` (orders of both axes per time) is `plan.jet_at(times[i])` within 1e-12
/// of each order's scale.
fn assert_jets(plan: &Plan, times: &[f64], got: &[Vec<f64>], what: &str) {
    let k = 2 * plan.n() + 3;
    let want: Vec<Vec<f64>> = times
        .iter()
        .map(|&t| {
            let (mut cx, mut cy) = (vec![0.0; k], vec![0.0; k]);
            plan.jet_at(t, &mut cx, &mut cy);
            [cx, cy].concat()
        })
        .collect();
    let scale: Vec<f64> = (0..2 * k)
        .map(|j| {
            want.iter()
                .map(|w| w[j].abs())
                .fold(0.0, f64::max)
                .max(f64::MIN_POSITIVE)
        })
        .collect();
    let mut worst = 0.0f64;
    for (i, (w, g)) in want.iter().zip(got).enumerate() {
        assert_eq!(g.len(), 2 * k, "{what}: {} values at t = {}", g.len(), times[i]);
        for j in 0..2 * k {
            let e = (w[j] - g[j]).abs() / scale[j];
            worst = worst.max(e);
            assert!(
                e <= 1e-12,
                "{what}: t = {}, value {j}: {} against {} ({e:e} of scale)",
                times[i],
                g[j],
                w[j]
            );
        }
    }
    println!(
        "{what}: worst deviation {worst:.1e} of each order's scale over {} times",
        times.len()
    );
}

#[test]
fn the_exported_c_header_reproduces_the_plan_jet() {
    let Some(cc) = compiler() else {
        println!("no C compiler (set CC): the C round trip did not run");
        return;
    };
    let dir = std::env::temp_dir().join(format!("xynr-export-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for name in ["paper-tracking-gravity", "via-points", "n3-low-zeta", "arm-rr-gravity"] {
        let sc = scenario(name);
        // a scenario with the arm's masses exports the arm for the torque output too
        let arm = if sc.arm.is_some() {
            format!("(void)xynr_plan_{}_arm; ", ident(&sc.name))
        } else {
            String::new()
        };
        // what `xynr export SCENARIO --lang c --out DIR` runs
        let resolved = runtime::app::resolve(&sc).unwrap();
        let written =
            runtime::app::command::export::export(&resolved, runtime::app::command::export::Lang::C, &dir).unwrap();
        assert_eq!(written, dir.join(format!("xynr_plan_{}.h", ident(&sc.name))));
        let plan = plan_of(&sc);
        let id = ident(&sc.name);
        let cdir = c_dir();
        let main = dir.join(format!("{id}.c"));
        std::fs::write(
            &main,
            format!(
                "#include <stdio.h>\n#include \"xynr_plan_{id}.h\"\n\
                 int main(void) {{\n    double t, cx[{k}], cy[{k}];\n    int i;\n\
                 if (xynr_plan_check(&xynr_plan_{id}) != 0) return 2;\n\
                 (void)xynr_plan_{id}_params; (void)xynr_plan_{id}_gains; (void)xynr_plan_{id}_zeta0; (void)xynr_plan_{id}_sigma; (void)xynr_plan_{id}_masses; {arm}\n\
                 while (scanf(\"%lf\", &t) == 1) {{\n        xynr_plan_jet(&xynr_plan_{id}, t, cx, cy);\n\
                 for (i = 0; i < {k}; i++) printf(\"%.17g \", cx[i]);\n\
                 for (i = 0; i < {k}; i++) printf(\"%.17g \", cy[i]);\n        printf(\"\\n\");\n    }}\n    return 0;\n}}\n",
                k = 2 * plan.n() + 3
            ),
        )
        .unwrap();
        let exe = dir.join(&id);
        let plan_c = cdir.join("xynr_plan.c");
        let args = [Path::new("-I"), &cdir, Path::new("-I"), &dir, &main, &plan_c];
        link(
            &cc,
            args,
            &exe,
            &format!("{name}: the exported header does not compile"),
        );
        let ts = times(plan.duration());
        let mut child = Command::new(&exe)
            .stdin(Stdio::piped())
            .stdout(Stdio::piped())
            .spawn()
            .unwrap();
        let input: String = ts.iter().map(|t| format!("{t:?}\n")).collect();
        child.stdin.take().unwrap().write_all(input.as_bytes()).unwrap();
        let out = child.wait_with_output().unwrap();
        assert!(out.status.success());
        let got: Vec<Vec<f64>> = String::from_utf8(out.stdout)
            .unwrap()
            .lines()
            .map(|l| l.split_whitespace().map(|v| v.parse().unwrap()).collect())
            .collect();
        assert_eq!(got.len(), ts.len());
        assert_jets(&plan, &ts, &got, &format!("{name} (C header)"));
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// The numbers of `pub const NAME: [f64; L] = [...]` in `text`.
fn const_array(text: &str, name: &str) -> Vec<f64> {
    let start = text
        .find(&format!("pub const {name}:"))
        .unwrap_or_else(|| panic!("no {name}"));
    let body = &text[start..];
    let open = body.find("= [").unwrap() + 3;
    let close = open + body[open..].find("];").unwrap();
    body[open..close]
        .split(',')
        .map(|v| v.trim().parse().unwrap())
        .collect()
}

/// The numbers of array field `field` of struct constant `name` (`pub const NAME: T = T { ...,
/// field: [a, b, ...], ... }`) in an exported Rust module.
fn const_field(text: &str, name: &str, field: &str) -> Vec<f64> {
    let start = text
        .find(&format!("pub const {name}:"))
        .unwrap_or_else(|| panic!("no {name}"));
    let body = &text[start..];
    let open = body.find(&format!("    {field}: [")).unwrap() + field.len() + 7;
    let close = open + body[open..].find(']').unwrap();
    body[open..close]
        .split(',')
        .map(|v| v.trim().parse().unwrap())
        .collect()
}

#[test]
fn the_exported_rust_module_holds_the_planner_bits() {
    for name in ["paper-tracking-gravity", "via-points", "arm-rr-gravity"] {
        let sc = scenario(name);
        let resolved = runtime::app::resolve(&sc).unwrap();
        let plan = resolved.plan;
        let n = sc.robot.n();
        let gains = gains_from_poles(&resolved.tracking.poles, 2 * n + 2).unwrap();
        let text = Export {
            name: &sc.name,
            robot: &sc.robot,
            plan: &plan,
            gains: &gains,
            zeta0: &sc.start[2 * n + 4..],
            arm: sc.arm.map(|a| a.on_board(sc.base.two("test").unwrap())),
            serial: None,
            serial_masses: None,
        }
        .rust_module();
        let pj = plan.plan_jet();
        let rows = [const_array(&text, "ROWS_X"), const_array(&text, "ROWS_Y")];
        for (axis, r) in rows.iter().enumerate() {
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(
                bits(r),
                bits(pj.rows[axis]),
                "{name}: axis {axis}'s rows do not read back"
            );
        }
        assert_eq!(const_array(&text, "GAINS"), gains);
        assert_eq!(const_array(&text, "SIGMA"), plan.sigma());
        // the arm's data, for the torque output, exactly when the scenario gives its masses
        match sc.arm.map(|a| a.on_board(sc.base.two("test").unwrap())) {
            Some(arm) => {
                let field = |f: &str| const_field(&text, "ARM", f);
                assert!(text.contains("kind: generated::ArmKind::RR"), "{text}");
                assert_eq!(field("mass"), arm.mass);
                assert_eq!(field("com"), arm.com);
                assert_eq!(field("inertia"), arm.inertia);
                assert_eq!(field("length"), arm.length);
            }
            None => assert!(!text.contains("pub const ARM"), "{name}"),
        }
        let read = generated::PlanJet {
            rows: [&rows[0], &rows[1]],
            ..pj
        };
        let ts = times(plan.duration());
        let k = 2 * n + 3;
        let got: Vec<Vec<f64>> = ts
            .iter()
            .map(|&t| {
                let (mut cx, mut cy) = (vec![0.0; k], vec![0.0; k]);
                read.jet(t, &mut cx, &mut cy);
                [cx, cy].concat()
            })
            .collect();
        assert_jets(&plan, &ts, &got, &format!("{name} (Rust module)"));
    }
}

/// A serial base in the export: the C header's `xynr_plan_NAME_base` and `_end`, compiled with
/// `xynr_serial.c`, drive `xynr_serial_joint_acceleration` to the same bits as the Rust
/// `generated::Serial` the export was made from, and the Rust module's `BASE` reads back to that
/// base's numbers. (The plan is a two-joint scenario's: the writer does not depend on which.)
#[test]
fn the_exported_serial_base_drives_the_on_board_resolution() {
    use runtime::model::{Redundancy, SerialBase, SerialJoint};
    let sc = scenario("paper-tracking-gravity");
    let resolved = runtime::app::resolve(&sc).unwrap();
    let n = sc.robot.n();
    let gains = gains_from_poles(&resolved.tracking.poles, 2 * n + 2).unwrap();
    let joints = vec![
        SerialJoint::revolute(2.0),
        SerialJoint::prismatic(0.25, 0.4),
        SerialJoint::revolute(0.5),
    ];
    let limits = Some(vec![[-1.0, 2.5], [-0.5, 0.5], [-3.0, 0.5]]);
    let rule = Redundancy::Orientation { gain: 1.5 };
    let base = SerialBase::new(joints, [0.1, -0.2], limits, rule)
        .unwrap()
        .on_board()
        .unwrap();
    let phi = 0.125;
    let e = Export {
        name: "serial-export",
        robot: &sc.robot,
        plan: &resolved.plan,
        gains: &gains,
        zeta0: &sc.start[2 * n + 4..],
        arm: None,
        serial: Some((base, phi)),
        serial_masses: None,
    };
    let (q, qd, pdd) = ([0.3, 0.2, -2.1], [0.4, -0.3, 0.2], [0.7, -1.1]);
    let pad = |v: &[f64]| {
        let mut out = [0.0; generated::SERIAL_MAX];
        out[..v.len()].copy_from_slice(v);
        out
    };
    let want = base
        .joint_acceleration(&pad(&q), &pad(&qd), pdd, [phi, 0.0, 0.0])
        .unwrap();
    // the Rust module
    let text = e.rust_module();
    assert!(text.contains("pub const BASE: generated::Serial = generated::Serial {\n    m: 3,\n    kind: [1, 2, 1, 0, 0, 0, 0, 0],\n    redundancy: 2,"), "{text}");
    assert_eq!(const_array(&text, "END"), [phi, 0.0, 0.0]);
    let field = |f: &str| const_field(&text, "BASE", f);
    assert_eq!(field("origin"), base.origin);
    assert_eq!(field("link"), base.link);
    assert_eq!(field("axis"), base.axis);
    assert_eq!(field("q_min"), base.q_min);
    assert_eq!(field("q_max"), base.q_max);
    assert!(text.contains("    gain: 1.5,\n"));
    // the C header
    let Some(cc) = compiler() else {
        println!("no C compiler (set CC): the C half did not run");
        return;
    };
    let dir = std::env::temp_dir().join(format!("xynr-export-serial-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(e.file_name("c")), e.c_header()).unwrap();
    let list = |v: &[f64]| v.iter().map(|x| format!("{x:?}")).collect::<Vec<_>>().join(", ");
    let main = dir.join("main.c");
    std::fs::write(
        &main,
        format!(
            "#include <stdio.h>\n#include <string.h>\n#include \"xynr_plan_serial_export.h\"\n\
             int main(void) {{\n    const double q[8] = {{{}}}, qd[8] = {{{}}}, pdd[2] = {{{}}};\n    double qdd[8];\n    int k;\n\
             (void)xynr_plan_serial_export; (void)xynr_plan_serial_export_params; (void)xynr_plan_serial_export_gains;\n\
             (void)xynr_plan_serial_export_zeta0; (void)xynr_plan_serial_export_sigma; (void)xynr_plan_serial_export_masses;\n\
             printf(\"%d\\n\", xynr_serial_joint_acceleration(&xynr_plan_serial_export_base, q, qd, pdd, xynr_plan_serial_export_end, qdd));\n\
             for (k = 0; k < 8; k++) {{\n        unsigned long long u;\n        memcpy(&u, &qdd[k], sizeof u);\n        printf(\"%llu\\n\", u);\n    }}\n    return 0;\n}}\n",
            list(&pad(&q)),
            list(&pad(&qd)),
            list(&pdd)
        ),
    )
    .unwrap();
    let cdir = c_dir();
    let exe = dir.join("serial-export");
    let serial_c = cdir.join("xynr_serial.c");
    let args = [Path::new("-I"), &cdir, Path::new("-I"), &dir, &main, &serial_c];
    link(&cc, args, &exe, "the exported serial base does not compile");
    let out = Command::new(&exe).output().unwrap();
    assert!(out.status.success());
    let lines: Vec<u64> = String::from_utf8(out.stdout)
        .unwrap()
        .lines()
        .map(|l| l.parse().unwrap())
        .collect();
    assert_eq!(lines[0], 0, "the C resolution failed");
    let bits: Vec<u64> = want.iter().map(|x| x.to_bits()).collect();
    assert_eq!(lines[1..], bits[..]);
    std::fs::remove_dir_all(&dir).unwrap();
}
