//! Running a resolved scenario end to end: track its plan on the plant, stream the CSV, and
//! summarise with the run's self-check. The CSV is written as the simulation goes, so a run
//! that stops early keeps every row computed before the stop and ends with a line saying where
//! and why.

use crate::app::float_text::push_f64;
use crate::app::resolve::Resolved;
use crate::app::run_joints::{JointRow, RowJoints, JOINT_TOLERANCE};
use crate::error::{FileError, InputError, SimError};
use crate::error::{Result, XynrError};
use crate::maps::Impl;
use crate::model::force::CartesianForce;
use crate::model::plant::ChainPlant;
use crate::model::state::Layout;
use crate::sim::simulate::{track, Method, Sample};
use std::io::Write;

/// What a run reports.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    pub name: String,
    pub n: usize,
    /// Number of actuated joints (the CSV's q1..qm).
    pub m: usize,
    /// Max and final |CP_n error| (m).
    pub max_error: f64,
    pub final_error: f64,
    pub initial_error: f64,
    /// min over the plan of ζ_i^(0) (signed, per link).
    pub min_lrap: Vec<f64>,
    /// Peak |a| over the run (m/s²).
    pub peak_a: f64,
    pub rows: usize,
    /// Set when the simulation stopped early (time, reason).
    pub stopped: Option<(f64, String)>,
    /// Error-dynamics residual: max over the rows of |e_actual − e_model| (m), where e_model
    /// solves the designed linear error ODE from the actual initial error jet.
    pub residual: f64,
    /// For runs that start on the path: the largest deviation of the state from the nominal.
    pub deviation: Option<Deviation>,
    /// The integrator ("adaptive" or "rk4") and its settings, for hints.
    pub method: Method,
    /// For a serial base: the largest distance between the base point its CSV joints place and
    /// the plant's (m), which must be below [`JOINT_TOLERANCE`] for "ok".
    pub joint_residual: Option<f64>,
}

/// Largest deviation of an on-path run from the nominal motion.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Deviation {
    /// max |(x0, y0) − (x0_ref, y0_ref)| (m).
    pub base: f64,
    /// max over links of |θ_i − θ_i,ref| (rad).
    pub angle: f64,
    /// max |(a_x, a_y) − (a_x, a_y)_ref| (m/s²).
    pub accel: f64,
}

/// A run is "ok" only when its error-dynamics residual is below this (m): one micrometre of CP
/// position, three orders below any mechanical tolerance of such arms, and two orders above
/// what RK4 at dt = 1 ms reaches on the paper's runs (README, `xynr paper`), so an honest
/// integration passes and an unresolved one (the near-singular n = 3 plan under RK4, degenerate
/// links) does not.
pub const RESIDUAL_TOLERANCE: f64 = 1e-6;

impl Summary {
    /// "ok", "inaccurate" (residual above [`RESIDUAL_TOLERANCE`], or a serial base's joints off
    /// the base point by more than [`JOINT_TOLERANCE`]) or "stopped".
    pub fn status(&self) -> &'static str {
        let joints_ok = self.joint_residual.map_or(true, |r| r <= JOINT_TOLERANCE);
        match (&self.stopped, self.residual <= RESIDUAL_TOLERANCE && joints_ok) {
            (Some(_), _) => "stopped",
            (None, true) => "ok",
            (None, false) => "inaccurate",
        }
    }

    /// For an inaccurate run: the figure and what to change.
    pub fn hint(&self) -> Option<String> {
        if let Some(r) = self.joint_residual.filter(|r| !(*r <= JOINT_TOLERANCE)) {
            return Some(format!("the CSV's joints place the base point {r:.3e} m from the plant's, above {JOINT_TOLERANCE:e} m: the joints were not found along the run (a singular pose, or a q_start far from the start)"));
        }
        if self.residual <= RESIDUAL_TOLERANCE || !self.residual.is_finite() && self.stopped.is_some() {
            return None;
        }
        let fix = match self.method {
            Method::Adaptive { rtol, .. } => format!(
                "tighten sim.rtol (now {rtol:e}, try {:.0e}) and sim.atol; if the residual does not shrink with them, the model itself is ill-conditioned (degenerate links, or a zeta_i^(0) near zero along the plan)",
                (rtol * 1e-2).max(1e-15)
            ),
            Method::Rk4 => "use sim.method = \"adaptive\" (the default), or a smaller sim.dt with csv_every to keep the CSV size".to_string(),
        };
        // from n = 7 on, rounding amplified by slow poles is the likelier cause (BENCHMARKS.md, "Large n")
        let floor = if self.n >= 7 {
            "; with 7 or more links first see `xynr check`'s rounding floor, and use faster track.poles if it is above 1e-8 m"
        } else {
            ""
        };
        Some(format!("error-dynamics residual {:.3e} m exceeds {RESIDUAL_TOLERANCE:e} m: the simulated CP error does not follow the designed error dynamics; {fix}{floor}", self.residual))
    }

    /// The `#` footer line of the CSV with the self-check figures.
    pub fn footer(&self) -> String {
        let dev = match &self.deviation {
            Some(d) => format!(
                "; max deviation from nominal: base {:.3e} m, angles {:.3e} rad, base acceleration {:.3e} m/s^2",
                d.base, d.angle, d.accel
            ),
            None => String::new(),
        };
        let joints = match self.joint_residual {
            Some(r) => format!("; the joints place the base point within {r:.3e} m (tolerance {JOINT_TOLERANCE:e} m)"),
            None => String::new(),
        };
        format!(
            "# self-check: error-dynamics residual {:.3e} m (tolerance {RESIDUAL_TOLERANCE:e} m){dev}{joints}; status {}",
            self.residual,
            self.status()
        )
    }
}

/// What a stopped run's outputs are named after: `NAME.stopped` (CSV `NAME.stopped.csv`, figures
/// in `NAME.stopped/`), so that a run that stops never replaces the files of an earlier run of
/// the same scenario. A finished run ("ok" or "inaccurate") is named `NAME`.
pub fn output_name(name: &str, stopped: bool) -> String {
    if stopped {
        format!("{name}.stopped")
    } else {
        name.to_string()
    }
}

/// One row's values beside the sample they come from: the CP error, the base joints, the
/// force the base applies and the joint torques, actual and nominal.
struct Row<'a> {
    s: &'a Sample,
    n: usize,
    e: [f64; 2],
    f: [f64; 2],
    /// q1..qm, tau1..taum, tau1_ref..taum_ref.
    joints: &'a JointRow,
}

/// One group of CSV columns: its names for n links and m actuated joints, and its values in a row.
struct Columns {
    names: fn(usize, usize) -> Vec<String>,
    values: for<'r> fn(&'r Row<'r>) -> &'r [f64],
}

fn fixed<const K: usize>(names: [&str; K]) -> Vec<String> {
    names.map(String::from).to_vec()
}

/// `x0, y0, th1..thn` with a prefix and a suffix (`dx0`, `x0_ref`, `th1_ref`).
fn state_names(prefix: &str, suffix: &str, n: usize) -> Vec<String> {
    let mut v = vec![format!("{prefix}x0{suffix}"), format!("{prefix}y0{suffix}")];
    v.extend((1..=n).map(|i| format!("{prefix}th{i}{suffix}")));
    v
}

/// `q1..qm`, `tau1..taum`, `tau1_ref..taum_ref`: one column per actuated joint.
fn joint_names(prefix: &str, suffix: &str, m: usize) -> Vec<String> {
    (1..=m).map(|k| format!("{prefix}{k}{suffix}")).collect()
}

fn zeta_names(suffix: &str, n: usize) -> Vec<String> {
    (0..2 * n).map(|k| format!("zeta{k}{suffix}")).collect()
}

/// The CSV's columns in order: the header and every row are made from this table alone (the
/// interface other tools read; see docs/csv.md).
const COLUMNS: [Columns; 17] = [
    Columns {
        names: |_, _| fixed(["t"]),
        values: |r| std::slice::from_ref(&r.s.t),
    },
    Columns {
        names: |n, _| state_names("", "", n),
        values: |r| &r.s.plant[Layout::new(r.n).q()],
    },
    Columns {
        names: |n, _| state_names("d", "", n),
        values: |r| &r.s.plant[Layout::new(r.n).qd()],
    },
    Columns {
        names: |_, _| fixed(["ax", "ay"]),
        values: |r| &r.s.a,
    },
    Columns {
        names: |_, _| fixed(["ux", "uy"]),
        values: |r| &r.s.u,
    },
    Columns {
        names: |n, _| zeta_names("", n),
        values: |r| &r.s.zeta,
    },
    Columns {
        names: |_, _| fixed(["cpx", "cpy"]),
        values: |r| &r.s.cp,
    },
    Columns {
        names: |_, _| fixed(["cpx_ref", "cpy_ref"]),
        values: |r| &r.s.cp_ref,
    },
    Columns {
        names: |_, _| fixed(["ex", "ey"]),
        values: |r| &r.e,
    },
    Columns {
        names: |n, _| state_names("", "_ref", n),
        values: |r| &r.s.q_ref,
    },
    Columns {
        names: |n, _| zeta_names("_ref", n),
        values: |r| &r.s.zeta_ref,
    },
    Columns {
        names: |n, _| (1..=n).map(|i| format!("lrap{i}")).collect(),
        values: |r| &r.s.lrap_ref,
    },
    Columns {
        names: |_, _| fixed(["ax_ref", "ay_ref"]),
        values: |r| &r.s.a_ref,
    },
    Columns {
        names: |_, m| joint_names("q", "", m),
        values: |r| &r.joints.q,
    },
    Columns {
        names: |_, _| fixed(["fx", "fy"]),
        values: |r| &r.f,
    },
    Columns {
        names: |_, m| joint_names("tau", "", m),
        values: |r| &r.joints.tau,
    },
    Columns {
        names: |_, m| joint_names("tau", "_ref", m),
        values: |r| &r.joints.tau_ref,
    },
];

/// The CSV header for n links on a two-joint base.
pub fn csv_header(n: usize) -> String {
    csv_header_for(n, 2)
}

/// The CSV's column names for n links on a two-joint base, in order.
pub fn column_names(n: usize) -> Vec<String> {
    column_names_for(n, 2)
}

/// The CSV header for n links on a base of m actuated joints.
pub fn csv_header_for(n: usize, m: usize) -> String {
    column_names_for(n, m).join(",")
}

/// The CSV's column names for n links on a base of m actuated joints, in order.
pub fn column_names_for(n: usize, m: usize) -> Vec<String> {
    COLUMNS.iter().flat_map(|c| (c.names)(n, m)).collect()
}

/// The bound on a run's projected CSV size unless raised (the CLI's `--max-csv-gb`), in bytes:
/// 1 GB, a thousand times the paper's runs, so only a dt far finer than the output needs hits it.
pub(crate) const CSV_LIMIT_BYTES: f64 = 1e9;

/// Bytes per CSV field as written (`{:?}` of an f64 and its comma): 19.2 on the paper's runs.
const BYTES_PER_FIELD: f64 = 20.0;

/// Where the CSV's rows fall: at t = k·h for the step h = T/N, N = round(T/dt) (the closed
/// loop's output grid, which ends exactly at T), every `csv_every`-th of them and T. This is a
/// multiple of dt only when T is one; `xynr check` says which. Returns (h, N).
pub(crate) fn row_grid(resolved: &Resolved) -> (f64, u64) {
    let steps = (resolved.duration() / resolved.scenario.dt).round().max(1.0);
    (resolved.duration() / steps, steps as u64)
}

/// Where the rows fall, for `xynr check`: "rows at t = k * h s" and, when h is not sim.dt (T is
/// no multiple of it, as a shortest duration T* rarely is), why.
pub(crate) fn rows_text(resolved: &Resolved) -> String {
    let sc = &resolved.scenario;
    let (h, steps) = row_grid(resolved);
    let k = if sc.csv_every > 1 {
        format!("{} * k", sc.csv_every)
    } else {
        "k".to_string()
    };
    // T/N and dt alike to rounding: T is a multiple of dt
    if (h - sc.dt).abs() <= 1e-12 * sc.dt {
        format!("rows at t = {k} * sim.dt = {k} * {h} s and t = T")
    } else {
        format!(
            "rows at t = {k} * {h:e} s and t = T: T = {} s is not a multiple of sim.dt = {}, so the {steps} steps are T/{steps} long",
            resolved.duration(),
            sc.dt
        )
    }
}

/// The rows a run of `resolved` writes when it finishes: every `sim.csv_every`-th step and the last.
pub(crate) fn csv_rows(resolved: &Resolved) -> u64 {
    let sc = &resolved.scenario;
    let steps = (resolved.duration() / sc.dt).round().max(1.0) as u64;
    let every = sc.csv_every as u64;
    steps / every + 1 + u64::from(steps % every != 0)
}

/// The projected size of a finished run's CSV (bytes): rows × columns × bytes per field.
pub(crate) fn projected_csv_bytes(resolved: &Resolved) -> f64 {
    let columns = csv_header_for(resolved.n(), resolved.scenario.base.m())
        .split(',')
        .count() as f64;
    csv_rows(resolved) as f64 * columns * BYTES_PER_FIELD
}

/// Refuses, before the run, a CSV projected above `limit` bytes, naming the fields that set it
/// (the caller names its own way to raise `limit`).
pub(crate) fn check_csv_size(resolved: &Resolved, limit: f64) -> Result<()> {
    let sc = &resolved.scenario;
    let bytes = projected_csv_bytes(resolved);
    if bytes > limit {
        return Err(InputError::InvalidParameter {
            field: "sim.dt".into(),
            message: format!(
                "the CSV would hold {} rows, about {:.1} GB, above the {:.1} GB bound: raise sim.csv_every (now {}) to write every k-th step, or a larger sim.dt (now {:e} s); or raise the bound",
                csv_rows(resolved),
                bytes / 1e9,
                limit / 1e9,
                sc.csv_every,
                sc.dt
            ),
        }.into());
    }
    Ok(())
}

/// The predicted rounding floor (m) above which `xynr run` refuses to integrate: a run collects
/// 10–100 times the floor ([`crate::sim::amplification`]), so above 1 m it cannot come within
/// anything like its [`RESIDUAL_TOLERANCE`] of the plan, and the minutes it would take are lost.
const HOPELESS_FLOOR: f64 = 1.0;

/// Refuses, before the run, a closed loop whose predicted rounding floor (one ulp of one state
/// component carried through the designed error dynamics) is above [`HOPELESS_FLOOR`], with
/// the floor and the fix (the caller names its own way to skip the check). A floor that cannot
/// be computed refuses nothing: the run's own self-check still judges it.
pub(crate) fn check_floor(resolved: &Resolved) -> Result<()> {
    let (robot, plan, poles) = (&resolved.scenario.robot, &resolved.plan, &resolved.tracking.poles);
    let sens = resolved.tracking.sensitivity.get(robot, plan, poles);
    let Ok(amp) = sens
        .map_err(|_| ())
        .and_then(|s| s.ulp_amplification(robot, plan, poles).map_err(|_| ()))
    else {
        return Ok(());
    };
    if amp.deviation > HOPELESS_FLOOR {
        return Err(InputError::InvalidParameter {
            field: "track.poles".into(),
            message: format!(
                "with poles {poles:?} the predicted rounding floor is {:.1e} m (one ulp of {} at t = {:.4} s moves CP_n that far in the exact closed loop), so the run cannot meet its {:.0e} m self-check: use faster poles with a sim.dt that resolves them (`xynr check` prints the floor for poles scaled x2.5, x5 and x10; track.poles = \"auto\" picks them), or run without this check",
                amp.deviation, amp.component, amp.time, RESIDUAL_TOLERANCE
            ),
        }.into());
    }
    Ok(())
}

/// Writes one row's values into `line` (cleared first), comma-separated, shortest round-trip
/// form, ending in a newline: each value exactly as `{v:?}` writes it, without `core::fmt`
/// ([`push_f64`]).
fn csv_row(row: &Row, line: &mut String) {
    line.clear();
    for v in COLUMNS.iter().flat_map(|c| (c.values)(row)) {
        push_f64(line, *v);
        line.push(',');
    }
    line.pop();
    line.push('\n');
}

/// Runs the resolved scenario, writing CSV rows to `csv`. Returns the summary; a simulation that
/// stops early is reported in `Summary::stopped` (and in the CSV), not as an `Err`, because its
/// rows are valid results. Errors before the first row (bad data) are `Err`.
pub fn run(resolved: &Resolved, implementation: Impl, csv: &mut dyn Write) -> Result<Summary> {
    run_rows(resolved, implementation, csv, None)
}

/// [`run`], also appending each row's values to `columns`, one vector per CSV column in the
/// order of [`column_names`] (created empty where missing): the numbers the rows hold, with no
/// text to read back.
pub fn run_with_columns(
    resolved: &Resolved,
    implementation: Impl,
    csv: &mut dyn Write,
    columns: &mut Vec<Vec<f64>>,
) -> Result<Summary> {
    columns.resize(
        column_names_for(resolved.n(), resolved.scenario.base.m()).len(),
        Vec::new(),
    );
    run_rows(resolved, implementation, csv, Some(columns))
}

/// [`run`] and [`run_with_columns`]: the closed loop, each row written to `csv` and, with
/// `columns`, kept as numbers.
fn run_rows(
    resolved: &Resolved,
    implementation: Impl,
    csv: &mut dyn Write,
    mut columns: Option<&mut Vec<Vec<f64>>>,
) -> Result<Summary> {
    let sc = &resolved.scenario;
    let (plan, feas) = (&resolved.plan, &resolved.feasibility);
    let n = sc.n();
    let min_lrap: Vec<f64> = (0..n)
        .map(|i| {
            // signed minimum: the sign is the plan's branch
            plan.sigma()[i] * feas.min_lrap[i].0
        })
        .collect();
    let io = |source: std::io::Error| FileError::Stream {
        what: "the run's CSV",
        action: "write",
        source,
    };
    writeln!(csv, "{}", csv_header_for(n, sc.base.m())).map_err(io)?;
    let mut force = CartesianForce::new(ChainPlant::from_robot(&sc.robot), None)?;
    // the joints and their torques: actual at the plant's state, nominal along the plan
    let mut joints = RowJoints::new(resolved)?;
    let mut joint_row = JointRow::default();
    let cfg = resolved.track_config(implementation);
    let mut summary = Summary {
        name: sc.name.clone(),
        n,
        m: sc.base.m(),
        max_error: 0.0,
        final_error: 0.0,
        initial_error: f64::NAN,
        min_lrap,
        peak_a: 0.0,
        rows: 0,
        stopped: None,
        residual: 0.0,
        deviation: if sc.on_path { Some(Deviation::default()) } else { None },
        method: cfg.method,
        joint_residual: None,
    };
    let mut index = 0usize;
    let steps = (plan.duration() / sc.dt).round().max(1.0) as usize;
    let mut line = String::with_capacity(2048);
    let result = track(&sc.robot, plan, &sc.track_start, &cfg, |s: &Sample| {
        let e = [s.cp_ref[0] - s.cp[0], s.cp_ref[1] - s.cp[1]];
        let err = e[0].hypot(e[1]);
        if summary.initial_error.is_nan() {
            summary.initial_error = err;
        }
        summary.max_error = summary.max_error.max(err);
        summary.final_error = err;
        summary.peak_a = summary.peak_a.max(s.a[0].hypot(s.a[1]));
        let gap = (e[0] - s.model_error[0]).hypot(e[1] - s.model_error[1]);
        summary.residual = summary.residual.max(gap);
        if let Some(d) = &mut summary.deviation {
            d.base = d.base.max((s.plant[0] - s.q_ref[0]).hypot(s.plant[1] - s.q_ref[1]));
            for i in 0..n {
                let k = Layout::new(n).theta_at(i + 1);
                d.angle = d.angle.max((s.plant[k] - s.q_ref[k]).abs());
            }
            d.accel = d.accel.max((s.a[0] - s.a_ref[0]).hypot(s.a[1] - s.a_ref[1]));
        }
        let write_row = index % sc.csv_every == 0 || index == steps;
        index += 1;
        if !write_row {
            return Ok(());
        }
        let f = force.force(
            &s.plant[Layout::new(n).theta()],
            &s.plant[Layout::new(n).theta_dot()],
            s.a,
        )?;
        joints.fill(s, index - 1, n, f, &mut joint_row)?;
        let row = Row {
            s,
            n,
            e,
            f,
            joints: &joint_row,
        };
        csv_row(&row, &mut line);
        if let Some(columns) = columns.as_deref_mut() {
            let values = COLUMNS.iter().flat_map(|c| (c.values)(&row));
            columns.iter_mut().zip(values).for_each(|(c, v)| c.push(*v));
        }
        csv.write_all(line.as_bytes()).map_err(io)?;
        summary.rows += 1;
        Ok(())
    });
    summary.joint_residual = joints.residual();
    if summary.initial_error.is_nan() {
        // the loop stopped before its first sample: no error was ever measured
        summary.initial_error = 0.0;
    }
    match result {
        Ok(_) => writeln!(csv, "{}", summary.footer()).map_err(io)?,
        Err(XynrError::Sim(SimError::SimulationStopped { time, source })) => {
            summary.stopped = Some((time, source.to_string()));
            writeln!(csv, "{}", summary.footer()).map_err(io)?;
            writeln!(csv, "# stopped at t = {time}: {source}").map_err(io)?;
        }
        Err(e) => return Err(e),
    }
    csv.flush().map_err(io)?;
    Ok(summary)
}

/// "base, angle, accel" deviation figures, or "– (off path)".
pub(crate) fn deviation_text(d: &Option<Deviation>) -> String {
    match d {
        Some(d) => format!("{:.2e}, {:.2e}, {:.2e}", d.base, d.angle, d.accel),
        None => "– (starts off path)".to_string(),
    }
}

/// The summary table printed after each run; an inaccurate run's hint follows it.
pub fn summary_table(rows: &[Summary]) -> String {
    let mut s = String::new();
    s.push_str("| scenario | n | max CP error (m) | final CP error (m) | min ζ_i^(0) along plan | peak |a| (m/s²) | error-dynamics residual (m) | max deviation from nominal (base m, angle rad, accel m/s²) | status |\n");
    s.push_str("|---|---|---|---|---|---|---|---|---|\n");
    for r in rows {
        let lrap = r
            .min_lrap
            .iter()
            .enumerate()
            .map(|(i, v)| format!("ζ{}={:.4}", i + 1, v))
            .collect::<Vec<_>>()
            .join(" ");
        let status = match &r.stopped {
            None => r.status().to_string(),
            Some((t, _)) => format!("stopped at t={t:.4}"),
        };
        s.push_str(&format!(
            "| {} | {} | {:.3e} | {:.3e} | {} | {:.3} | {:.3e} | {} | {} |\n",
            r.name,
            r.n,
            r.max_error,
            r.final_error,
            lrap,
            r.peak_a,
            r.residual,
            deviation_text(&r.deviation),
            status
        ));
    }
    for r in rows {
        if let (None, Some(h)) = (&r.stopped, r.hint()) {
            s.push_str(&format!("{}: inaccurate: {h}\n", r.name));
        }
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::app::resolve::resolve;
    use crate::app::run_joints::left_workspace;
    use crate::app::scenario::Scenario;

    /// The RR arm's scenario on a shoulder (1.24 m and 1 m links) whose reach, 2.24 m, barely
    /// covers the plan, started with the links swung away from it: the tracker pulls the base
    /// out of its annulus within 0.05 s.
    fn leaving_the_workspace() -> Scenario {
        let text: String = include_str!("../../../scenarios/arm-rr-gravity.toml")
            .lines()
            .filter(|l| !l.starts_with("joint"))
            .map(|l| match l {
                "links = [3.5, 2.5]" => "links = [1.24, 1.0]".to_string(),
                l if l.starts_with("start = { x0 = 0.9") => {
                    "start = { x0 = 1.5, y0 = 1.6, theta = [1.0, 2.0] }".to_string()
                }
                l => l.to_string(),
            })
            .collect::<Vec<_>>()
            .join("\n");
        assert!(text.contains("links = [1.24, 1.0]") && text.contains("theta = [1.0, 2.0]"));
        Scenario::parse("leaving.toml", &text).unwrap()
    }

    #[test]
    fn a_base_that_leaves_its_workspace_stops_the_run_with_a_sim_error_naming_the_base() {
        let sc = leaving_the_workspace();
        let mut csv = Vec::new();
        let s = run(&resolve(&sc).unwrap(), Impl::Auto, &mut csv).unwrap();
        let (t, why) = s.stopped.expect("the run stops");
        assert!(t > 0.0 && t < 0.1, "{t}");
        assert!(
            why.starts_with(&format!(
                "robot.base: the base point leaves the workspace at t = {t}: base point ("
            )),
            "{why}"
        );
        assert!(why.contains("outside the reachable annulus"), "{why}");
        // the rows before the stop are kept, and the error is the simulation layer's
        let rows = String::from_utf8(csv)
            .unwrap()
            .lines()
            .filter(|l| !l.starts_with('#'))
            .count();
        assert!(rows > 10, "{rows}");
        let cause = || sc.base.two("test").unwrap().inverse([2.0, 1.5]).unwrap_err();
        let e = left_workspace("the base point leaves the workspace", 0.25)(cause());
        assert!(
            matches!(&e, XynrError::Sim(SimError::BaseLeftWorkspace { time, source, .. }) if *time == 0.25 && **source == cause())
        );
        assert_eq!(
            e.to_string(),
            format!(
                "robot.base: the base point leaves the workspace at t = 0.25: {}",
                cause()
            )
        );
    }

    #[test]
    fn the_columns_are_the_rows_numbers() {
        let sc = leaving_the_workspace();
        let (mut csv, mut columns) = (Vec::new(), Vec::new());
        let s = run_with_columns(&resolve(&sc).unwrap(), Impl::Auto, &mut csv, &mut columns).unwrap();
        let text = String::from_utf8(csv).unwrap();
        let mut lines = text.lines();
        assert_eq!(lines.next().unwrap(), csv_header(sc.n()));
        assert_eq!(columns.len(), column_names(sc.n()).len());
        let rows: Vec<&str> = lines.filter(|l| !l.starts_with('#')).collect();
        assert_eq!(rows.len(), s.rows);
        for (i, row) in rows.iter().enumerate() {
            for (j, cell) in row.split(',').enumerate() {
                assert_eq!(
                    cell.parse::<f64>().unwrap().to_bits(),
                    columns[j][i].to_bits(),
                    "row {i}, column {j}"
                );
            }
        }
    }
}
