//! A plan that travels: the nominal plan, robot parameters, gains and the plan's initial ζ as a C
//! header (`xynr_plan_NAME.h`, for `xynr_nN_tracker`) or a Rust `const` module
//! (`xynr_plan_NAME.rs`, for `generated::Tracker`), so that firmware needs no planner. The plan
//! is written as the coefficient rows [`Plan::plan_jet`] holds (computed by the planner in
//! double-double), each number in Rust's shortest round-trip form, which C and Rust both read
//! back to the same bits; the firmware's jet is then the planner's up to the rounding of its
//! own evaluation. Pure: strings out; `xynr export` writes them.

use std::fmt::Write as _;

use crate::model::robot::{PassiveLink, Robot};
use crate::plan::planner::Plan;

/// Everything one export writes.
#[derive(Debug, Clone, Copy)]
pub struct Export<'a> {
    /// The scenario's name (made an identifier by [`ident`]).
    pub name: &'a str,
    /// The robot whose parameters the tracker gets.
    pub robot: &'a Robot,
    /// The nominal plan.
    pub plan: &'a Plan,
    /// w_0..w_{2n+1} (Eqs. 41–42).
    pub gains: &'a [f64],
    /// ζ_n^(0..2n−1) at the plan's start (the compensator's initial state on the plan).
    pub zeta0: &'a [f64],
    /// The actuated arm for the tracker's torque output, when the scenario gives its masses.
    pub arm: Option<generated::Arm>,
    /// A serial base of three or more joints for the on-board joint-rate resolution
    /// (`generated::Serial`, `xynr_serial`), with the end-link angle φ_d its orientation rule
    /// holds (0 when the rule holds none).
    pub serial: Option<(generated::Serial, f64)>,
    /// The serial base's link inertia for the on-board joint torques (`generated::SerialMasses`,
    /// `xynr_serial_masses`), when the scenario gives the masses; written only with `serial`.
    pub serial_masses: Option<generated::SerialMasses>,
}

/// `name` as a C and Rust identifier: lower case, every other character `_`, a leading digit
/// prefixed with `p`.
pub fn ident(name: &str) -> String {
    let mut s: String = name
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_lowercase()
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, 'p');
    }
    s
}

/// The scenario an export was made from, read from its banner (`... from scenario `NAME`: n =
/// ...`), or `None` when `text` does not open with one.
pub fn exported_from(text: &str) -> Option<&str> {
    const FROM: &str = "from scenario `";
    let start = text.find("Exported by `xynr export`")?;
    let rest = &text[start..];
    let at = rest.find(FROM)? + FROM.len();
    let len = rest[at..].find("`: n = ")?;
    Some(&rest[at..at + len])
}

/// Shortest round-trip decimal of a finite f64 (valid in C and Rust: `9.81`, `1e-9`, `-0.5`).
fn num(x: f64) -> String {
    format!("{x:?}")
}

fn list(v: &[f64]) -> String {
    let mut s = String::new();
    for (i, x) in v.iter().enumerate() {
        if i > 0 {
            s.push_str(if i % 4 == 0 { ",\n    " } else { ", " });
        }
        s.push_str(&num(*x));
    }
    s
}

/// The plan's and the robot's numbers as source literals (lists comma-separated, no brackets).
struct Literals {
    /// T.
    duration: String,
    /// The plan's origin, x and y.
    ox: String,
    oy: String,
    /// The branch signs σ_i.
    sigma: String,
    /// The link lengths (also the spacings of the mass record).
    l: String,
    /// The rows of the lambda matrix, each in the language's brackets.
    lambda: String,
    g0: String,
    /// The links' masses, centre-of-mass distances and inertias.
    m: String,
    d: String,
    inertia: String,
}

impl Export<'_> {
    /// The file name for `lang` ("c" or "rust").
    pub fn file_name(&self, lang: &str) -> String {
        let ext = if lang == "c" { "h" } else { "rs" };
        format!("xynr_plan_{}.{ext}", ident(self.name))
    }

    fn lambda(&self) -> Vec<Vec<f64>> {
        let n = self.robot.n();
        (0..n)
            .map(|i| {
                (0..n)
                    .map(|j| if i < j { self.robot.lambda(i, j) } else { 0.0 })
                    .collect()
            })
            .collect()
    }

    /// The numbers both files carry, in source form, formatted here once so that the C header and
    /// the Rust module cannot drift apart; `row` is the language's pair of brackets around each
    /// row of the lambda matrix.
    fn literals(&self, row: (&str, &str)) -> Literals {
        let pj = self.plan.plan_jet();
        let links = self.robot.links();
        let of = |f: fn(&PassiveLink) -> f64| list(&links.iter().map(f).collect::<Vec<_>>());
        let lambda: Vec<String> = self
            .lambda()
            .iter()
            .map(|r| format!("{}{}{}", row.0, list(r), row.1))
            .collect();
        Literals {
            duration: num(pj.duration),
            ox: num(pj.origin[0]),
            oy: num(pj.origin[1]),
            sigma: list(self.plan.sigma()),
            l: list(self.robot.l()),
            lambda: lambda.join(", "),
            g0: num(self.robot.g0()),
            m: of(|k| k.mass),
            d: of(|k| k.com),
            inertia: of(|k| k.inertia),
        }
    }

    /// The arm's numbers in source form: origin, length, mass, com, inertia (each a pair,
    /// comma-separated), and the kind's name (RR, RP, PR, PP).
    fn arm_literals(arm: &generated::Arm) -> (&'static str, [String; 5]) {
        let kind = match arm.kind {
            generated::ArmKind::RR => "RR",
            generated::ArmKind::RP => "RP",
            generated::ArmKind::PR => "PR",
            generated::ArmKind::PP => "PP",
        };
        (
            kind,
            [arm.origin, arm.length, arm.mass, arm.com, arm.inertia].map(|v| list(&v)),
        )
    }

    /// The serial base's fields in source form (the arrays' entries comma-separated):
    /// m, kind, redundancy, origin, link, axis, q_min, q_max, gain.
    fn serial_literals(b: &generated::Serial) -> [String; 9] {
        let ints = |v: &[i32]| v.iter().map(|k| k.to_string()).collect::<Vec<_>>().join(", ");
        [
            b.m.to_string(),
            ints(&b.kind),
            b.redundancy.to_string(),
            list(&b.origin),
            list(&b.link),
            list(&b.axis),
            list(&b.q_min),
            list(&b.q_max),
            num(b.gain),
        ]
    }

    fn banner(&self, lang: &str) -> String {
        // `exported_from` reads the scenario's name back from the text up to "`: n = "
        let pj = self.plan.plan_jet();
        format!(
            "Exported by `xynr export` (--lang {lang}) from scenario `{}`: n = {}, duration {} s, degree {} \
             ({} derivative orders per axis), its branch signs sigma, the robot's parameters and link \
             masses{}, the gains w_0..w_{} and the plan's initial zeta_n^(0..{}). Regenerate rather than edit.",
            self.name,
            self.robot.n(),
            num(pj.duration),
            pj.degree,
            pj.orders,
            match (self.arm.is_some(), self.serial.is_some()) {
                (true, _) => ", the actuated arm",
                (false, true) if self.serial_masses.is_some() => ", the serial base and its link masses",
                (false, true) => ", the serial base",
                (false, false) => "",
            },
            2 * self.robot.n() + 1,
            2 * self.robot.n() - 1
        )
    }

    /// The C header: `static const` data for `xynr_nN_tracker_init`.
    pub fn c_header(&self) -> String {
        let id = ident(self.name);
        let up = id.to_ascii_uppercase();
        let n = self.robot.n();
        let pj = self.plan.plan_jet();
        let len = pj.orders * (pj.degree + 1);
        let mut s = String::new();
        let _ = writeln!(s, "/* {} */", self.banner("c"));
        let _ = writeln!(s, "#ifndef XYNR_PLAN_{up}_H\n#define XYNR_PLAN_{up}_H\n");
        let _ = writeln!(s, "#include \"xynr_n{n}_tracker.h\"");
        if self.serial.is_some() {
            let _ = writeln!(s, "#include \"xynr_serial.h\"");
        }
        let _ = writeln!(s);
        let _ = writeln!(s, "#define XYNR_PLAN_{up}_N {n}\n");
        for (axis, r) in ["x", "y"].iter().zip(pj.rows) {
            let _ = writeln!(
                s,
                "static const double xynr_plan_{id}_rows_{axis}[{len}] = {{\n    {}\n}};\n",
                list(&r[..len])
            );
        }
        let _ = writeln!(
            s,
            "/* Pass &xynr_plan_{id} to xynr_n{n}_tracker_init (it copies the struct; the rows stay here). */"
        );
        let v = self.literals(("{", "}"));
        let _ = writeln!(
            s,
            "static const xynr_plan xynr_plan_{id} = {{\n    {}, {{{}, {}}}, {}, {},\n    {{xynr_plan_{id}_rows_x, xynr_plan_{id}_rows_y}}\n}};\n",
            v.duration, v.ox, v.oy, pj.degree, pj.orders
        );
        let _ = writeln!(
            s,
            "/* The plan's branch signs sigma_i (the sign of each LRAP acceleration along it). */\nstatic const double xynr_plan_{id}_sigma[{n}] = {{{}}};\n",
            v.sigma
        );
        let _ = writeln!(
            s,
            "static const xynr_n{n}_params xynr_plan_{id}_params = {{\n    {{{}}},\n    {{{}}},\n    {}\n}};\n",
            v.l, v.lambda, v.g0
        );
        let _ = writeln!(
            s,
            "/* The links for xynr_n{n}_tracker_set_masses (the force output, Eq. 3): m, d, I, spacings; \
             D_T0 is zero (a scenario gives no mass of the actuated links). */\n\
             static const xynr_n{n}_masses xynr_plan_{id}_masses = {{\n    {{{}}},\n    {{{}}},\n    {{{}}},\n    {{{}}},\n    {{{{0.0, 0.0}}, {{0.0, 0.0}}}}\n}};\n",
            v.m, v.d, v.inertia, v.l
        );
        if let Some(arm) = &self.arm {
            let (kind, [o, l, m, c, i]) = Self::arm_literals(arm);
            let _ = writeln!(
                s,
                "/* The actuated arm for xynr_n{n}_tracker_set_arm (the torque output of \
                 xynr_n{n}_tracker_step_joints; after set_masses): kind, origin, lengths, masses, \
                 centres of mass, inertias. */\n\
                 static const xynr_n{n}_arm xynr_plan_{id}_arm = {{\n    XYNR_N{n}_ARM_{kind},\n    \
                 {{{o}}},\n    {{{l}}},\n    {{{m}}},\n    {{{c}}},\n    {{{i}}}\n}};\n"
            );
        }
        if let Some((base, phi)) = &self.serial {
            let [m, kind, rule, o, link, axis, lo, hi, gain] = Self::serial_literals(base);
            let _ = writeln!(
                s,
                "/* The serial base for xynr_serial_joint_acceleration (xynr_serial.h), which turns the \
                 tracker's command into joint accelerations, and the end-link target (phi_d, its rate, \
                 its acceleration) its rule reads. */\n\
                 static const xynr_serial xynr_plan_{id}_base = {{\n    {m}, {{{kind}}}, {rule},\n    {{{o}}},\n    \
                 {{{link}}},\n    {{{axis}}},\n    {{{lo}}},\n    {{{hi}}},\n    {gain}\n}};\n\
                 static const double xynr_plan_{id}_end[3] = {{{}, 0.0, 0.0}};\n",
                num(*phi)
            );
            if let Some(w) = &self.serial_masses {
                let [mass, com, inertia] = [&w.mass, &w.com, &w.inertia].map(|v| list(v));
                let _ = writeln!(
                    s,
                    "/* The serial base's link masses for xynr_serial_torques (xynr_serial.h): masses, \
                     centres of mass, inertias about them. */\n\
                     static const xynr_serial_masses xynr_plan_{id}_base_masses = {{\n    {{{mass}}},\n    \
                     {{{com}}},\n    {{{inertia}}}\n}};\n"
                );
            }
        }
        let _ = writeln!(
            s,
            "static const double xynr_plan_{id}_gains[{}] = {{{}}};\n",
            self.gains.len(),
            list(self.gains)
        );
        let _ = writeln!(
            s,
            "static const double xynr_plan_{id}_zeta0[{}] = {{{}}};\n",
            self.zeta0.len(),
            list(self.zeta0)
        );
        let _ = writeln!(s, "#endif /* XYNR_PLAN_{up}_H */");
        s
    }

    /// The Rust module: `const` data for `generated::Tracker::<generated::nN::NN>::new`.
    pub fn rust_module(&self) -> String {
        let n = self.robot.n();
        let pj = self.plan.plan_jet();
        let len = pj.orders * (pj.degree + 1);
        let mut s = String::new();
        let _ = writeln!(s, "//! {}", self.banner("rust"));
        let _ = writeln!(s, "#![allow(clippy::all)]\n");
        let _ = writeln!(s, "/// Number of passive links.\npub const N: usize = {n};");
        for (axis, r) in ["X", "Y"].iter().zip(pj.rows) {
            let _ = writeln!(
                s,
                "/// Coefficient rows of axis {axis} (see `generated::PlanJet`).\npub const ROWS_{axis}: [f64; {len}] = [\n    {}\n];",
                list(&r[..len])
            );
        }
        let v = self.literals(("[", "]"));
        let _ = writeln!(
            s,
            "/// The plan, for `generated::Tracker::new`.\npub const PLAN: generated::PlanJet<'static> = generated::PlanJet {{\n    duration: {},\n    origin: [{}, {}],\n    degree: {},\n    orders: {},\n    rows: [&ROWS_X, &ROWS_Y],\n}};",
            v.duration, v.ox, v.oy, pj.degree, pj.orders
        );
        let _ = writeln!(
            s,
            "/// The plan's branch signs σ_i (the sign of each LRAP acceleration along it).\npub const SIGMA: [f64; {n}] = [{}];",
            v.sigma
        );
        let _ = writeln!(
            s,
            "/// The robot's parameters.\npub const PARAMS: generated::n{n}::Params = generated::n{n}::Params {{\n    l: [{}],\n    lambda: [{}],\n    g0: {},\n}};",
            v.l, v.lambda, v.g0
        );
        let _ = writeln!(
            s,
            "/// The links for `generated::Tracker::with_masses` (the force output, Eq. 3); D_T0 is zero\n\
             /// (a scenario gives no mass of the actuated links).\n\
             pub const MASSES: generated::Masses<generated::n{n}::N{n}> = generated::Masses {{\n    m: [{}],\n    d: [{}],\n    \
             inertia: [{}],\n    spacing: [{}],\n    base_mass: [[0.0, 0.0], [0.0, 0.0]],\n}};",
            v.m, v.d, v.inertia, v.l
        );
        if let Some(arm) = &self.arm {
            let (kind, [o, l, m, c, i]) = Self::arm_literals(arm);
            let _ = writeln!(
                s,
                "/// The actuated arm for `generated::Tracker::with_arm` (the torque output of `step_joints`;\n\
                 /// after `with_masses`).\n\
                 pub const ARM: generated::Arm = generated::Arm {{\n    kind: generated::ArmKind::{kind},\n    \
                 origin: [{o}],\n    length: [{l}],\n    mass: [{m}],\n    com: [{c}],\n    inertia: [{i}],\n}};"
            );
        }
        if let Some((base, phi)) = &self.serial {
            let [m, kind, rule, o, link, axis, lo, hi, gain] = Self::serial_literals(base);
            let _ = writeln!(
                s,
                "/// The serial base for `generated::Serial::joint_acceleration`, which turns the tracker's\n\
                 /// command into joint accelerations.\n\
                 pub const BASE: generated::Serial = generated::Serial {{\n    m: {m},\n    kind: [{kind}],\n    \
                 redundancy: {rule},\n    origin: [{o}],\n    link: [{link}],\n    axis: [{axis}],\n    \
                 q_min: [{lo}],\n    q_max: [{hi}],\n    gain: {gain},\n}};\n\
                 /// The end-link target (φ_d, its rate, its acceleration) the base's rule reads.\n\
                 pub const END: [f64; 3] = [{}, 0.0, 0.0];",
                num(*phi)
            );
            if let Some(w) = &self.serial_masses {
                let [mass, com, inertia] = [&w.mass, &w.com, &w.inertia].map(|v| list(v));
                let _ = writeln!(
                    s,
                    "/// The serial base's link masses for `generated::Serial::torques`.\n\
                     pub const BASE_MASSES: generated::SerialMasses = generated::SerialMasses {{\n    \
                     mass: [{mass}],\n    com: [{com}],\n    inertia: [{inertia}],\n}};"
                );
            }
        }
        let _ = writeln!(
            s,
            "/// The gains w_0..w_{}.\npub const GAINS: [f64; {}] = [{}];",
            2 * n + 1,
            self.gains.len(),
            list(self.gains)
        );
        let _ = writeln!(
            s,
            "/// zeta_n^(0..{}) at the plan's start.\npub const ZETA0: [f64; {}] = [{}];",
            2 * n - 1,
            self.zeta0.len(),
            list(self.zeta0)
        );
        s
    }
}
