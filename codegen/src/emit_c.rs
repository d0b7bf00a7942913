//! The C backend: `xynr_nN.h` and `xynr_nN.c` (C99, `double` only, no allocation, no global
//! state) from the same lowered program as `nN.rs` ([`crate::lower::lower`]), so the C performs
//! the Rust's operations on the same operands and tests the same guards in the same order. The
//! flat map's x and y axes run side by side in two-lane values (`pair.rs`), which reorders
//! independent operations and changes no result; the other functions follow the Rust's order
//! ([`crate::lower::Lowered::schedule`]). Also the test/benchmark harness that drives them
//! (emitted on demand, never committed). Pure: strings in, strings out; only `files.rs` writes
//! them.

use std::fmt::Write as _;

use crate::expr::val;
use crate::lower::{lower, Lowered, Op, ValueId};
use crate::model::{FnKind, GuardKind, GuardSpec, Input, Model};
use crate::pair::{Make, Paired, PairedStep};

/// |ζ_i^(0)| (or |A_i|) at or below this is singular: `generated::ZETA_EPS`, which a codegen test
/// holds equal to this.
pub const ZETA_EPS: f64 = 1e-9;
/// |cos(θ_i − θ_{i+1})| at or below this is singular: `generated::COS_EPS` (tested equal).
pub const COS_EPS: f64 = 1e-9;

/// Return code of an Orthogonal guard of link i: this plus i (Lrap guards return i itself).
const ORTHOGONAL_BASE: i32 = 100;

/// Return code of a flat map whose outputs overflowed (`generated::Guard::Overflow`); the
/// on-board tracker's non-finite code has the same value and meaning.
pub const OVERFLOW: i32 = 200;

/// The command that makes the C files of module `n` (written into `generated/c/`).
pub fn command(n: usize) -> String {
    format!("cargo run -p codegen -- --n {n} --lang c")
}

/// The return code that names a guard: link i's LRAP acceleration → i, links i, i+1
/// orthogonal → 100 + i; 0 is success.
pub fn status_code(kind: GuardKind, link: usize) -> i32 {
    match kind {
        GuardKind::Lrap => link as i32,
        GuardKind::Orthogonal => ORTHOGONAL_BASE + link as i32,
    }
}

/// An emitted header and source pair: one module's functions (`xynr_nN`) or its on-board
/// tracker (`xynr_nN_tracker`, [`crate::emit_tracker::c_tracker`]).
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct CModule {
    /// Number of passive links.
    pub n: usize,
    /// The file names without extension: `xynr_nN` or `xynr_nN_tracker`.
    pub stem: String,
    /// `STEM.h`.
    pub header: String,
    /// `STEM.c`.
    pub source: String,
}

impl CModule {
    /// The header's file name.
    pub fn header_name(&self) -> String {
        format!("{}.h", self.stem)
    }
    /// The source's file name.
    pub fn source_name(&self) -> String {
        format!("{}.c", self.stem)
    }
}

/// A C double literal that reads back as exactly `x` (Rust's shortest round-trip form is also
/// valid C: `2.0`, `0.25`, `1e-9`); negative ones in parentheses.
fn lit(x: f64) -> String {
    assert!(x.is_finite(), "generator bug: non-finite constant {x}");
    let s = format!("{:?}", x.abs());
    if x < 0.0 {
        format!("(-{s})")
    } else {
        s
    }
}

/// The C local of an input: the Rust name, except `y0`, which `<math.h>` declares (a Bessel
/// function) on POSIX systems; `y0_` keeps `-Wshadow` quiet.
fn input_name(i: Input, n: usize) -> String {
    let s = crate::emit::input_ident(i, n).to_string();
    if s == "y0" {
        "y0_".into()
    } else {
        s
    }
}

fn input_source(i: Input) -> String {
    match i {
        Input::L(a) => format!("p->l[{a}]"),
        Input::Lambda(a, b) => format!("p->lambda[{a}][{b}]"),
        Input::G0 => "p->g0".into(),
        Input::Sigma(a) => format!("sigma[{a}]"),
        Input::Cx(k) => format!("cx[{k}]"),
        Input::Cy(k) => format!("cy[{k}]"),
        Input::State(k) => format!("state[{k}]"),
        Input::U(k) => format!("u[{k}]"),
        Input::Ref(0, k) => format!("ref_x[{k}]"),
        Input::Ref(_, k) => format!("ref_y[{k}]"),
        Input::Gain(k) => format!("gains[{k}]"),
    }
}

/// The parameter an input comes from: the Rust's, but for the reference, which C passes as two
/// arrays.
fn input_param(i: Input) -> &'static str {
    match i {
        Input::Ref(0, _) => "ref_x",
        Input::Ref(..) => "ref_y",
        _ => crate::emit::input_param(i),
    }
}

fn params_names(kind: FnKind) -> &'static [&'static str] {
    match kind {
        FnKind::FlatMap => &["p", "sigma", "cx", "cy"],
        FnKind::StateToFlat | FnKind::F => &["p", "state"],
        FnKind::G | FnKind::Controller => &["p", "state", "u"],
        FnKind::TrackStep => &["p", "state", "ref_x", "ref_y", "gains"],
    }
}

/// Upper-case prefix of module n's macros: `XYNR_N3`.
fn upper(n: usize) -> String {
    format!("XYNR_N{n}")
}

/// The macro naming a guard's return code: `XYNR_N3_LRAP_2`, `XYNR_N3_ORTHOGONAL_1`.
fn guard_macro(n: usize, kind: GuardKind, link: usize) -> String {
    match kind {
        GuardKind::Lrap => format!("{}_LRAP_{link}", upper(n)),
        GuardKind::Orthogonal => format!("{}_ORTHOGONAL_{link}", upper(n)),
    }
}

/// The prototype of one function (no trailing `;` or body).
fn prototype(kind: FnKind, n: usize) -> String {
    let (k1, k0, ns) = (2 * n + 3, 2 * n + 2, 4 * n + 4);
    let m = format!("xynr_n{n}");
    let p = format!("const {m}_params *p");
    match kind {
        FnKind::FlatMap => format!(
            "int {m}_flat_map({p}, const double sigma[{n}], const double cx[{k1}], const double cy[{k1}], {m}_flat_map_out *out)"
        ),
        FnKind::StateToFlat => format!("int {m}_state_to_flat({p}, const double state[{ns}], double cx[{k0}], double cy[{k0}])"),
        FnKind::F => format!("int {m}_f({p}, const double state[{ns}], double *out)"),
        FnKind::G => format!("int {m}_g({p}, const double state[{ns}], const double u[2], double *out)"),
        FnKind::Controller => format!("int {m}_controller({p}, const double state[{ns}], const double u[2], {m}_controller_out *out)"),
        FnKind::TrackStep => format!(
            "int {m}_track_step({p}, const double state[{ns}], const double ref_x[{k1}], const double ref_y[{k1}], const double gains[{k0}], {m}_track_out *out)"
        ),
    }
}

/// The doc comment of one function in the header (ASCII: `-pedantic` users may compile with
/// any source charset).
fn doc(kind: FnKind, n: usize) -> String {
    let (k1, k0) = (2 * n + 2, 2 * n + 1);
    let state_guards = r#"Returns the first guard that fails, tested where its value is computed: links i, i+1
        orthogonal (ORTHOGONAL_i, |cos(th_i - th_{i+1})| <= COS_EPS), then zeta_n^(0) and
        zeta_1^(0)..zeta_{n-1}^(0) (LRAP_i, |zeta_i^(0)| <= ZETA_EPS). Nothing is written on error."#;
    let text = match kind {
        FnKind::FlatMap => format!(
            r#"Flat map: the CP_{n} jet cx[k], cy[k] (k-th time derivatives, k = 0..{k1}) and the branch
             signs sigma[i] = +-1 to q, qd, the base acceleration, thdd, zeta_n^(k), xi_n^(k) and the LRAP
             accelerations (see the out struct). Returns LRAP_i for the first link, from the outermost
             in, whose |A_i| <= ZETA_EPS, then OVERFLOW when an output is not finite (tested before
             anything is stored). Nothing is written on error."#
        ),
        FnKind::StateToFlat => format!(
            "Reverse map (Eqs. 22, 26, 28): the extended state to the CP_{n} jet, cx[k], cy[k], k = 0..{k0}.\n{state_guards}"
        ),
        FnKind::F => format!("f of Eq. (33): *out = the base acceleration along link 1.\n{state_guards}"),
        FnKind::G => format!(
            "g of Eq. (33): *out = the base acceleration across link 1 for the input u = CP_{n}^[{}].\n{state_guards}",
            2 * n + 2
        ),
        FnKind::Controller => format!(
            r#"One fused controller step (Eq. 33) for the input u = CP_{n}^[{}]: a = R(th_1)*(f, g) and
             d/dt zeta.
{state_guards}"#,
            2 * n + 2
        ),
        FnKind::TrackStep => format!(
            r#"One closed-loop right-hand side: the reverse map, the tracking law (Eqs. 41-42)
             u = ref[{}] + sum_j gains[j]*(ref[j] - cp[j]) per axis, then the controller step.
             ref_x, ref_y: the planned CP_{n} derivatives 0..{}.
{state_guards}"#,
            2 * n + 2,
            2 * n + 2
        ),
    };
    let mut s = String::from("/*\n");
    for l in text.lines() {
        let _ = writeln!(s, " * {}", l.trim());
    }
    s.push_str(" */\n");
    s
}

/// The input pairs whose lanes seed the axis pairing of `kind` ([`Paired::new`]): the flat
/// map's `cx[k]`, `cy[k]`. The other functions stay scalar: their C already runs at the Rust's
/// speed (BENCHMARKS.md, "The emitted C against the emitted Rust").
fn axis_seeds(kind: FnKind, n: usize) -> Vec<(Input, Input)> {
    match kind {
        FnKind::FlatMap => (0..2 * n + 3).map(|k| (Input::Cx(k), Input::Cy(k))).collect(),
        _ => Vec::new(),
    }
}

/// The two-lane type and its operations, before the functions of `xynr_nN.c`: GCC's vector
/// extension (one SSE2 register, lane-wise IEEE operations) where the compiler has it, and a
/// plain C99 struct otherwise (`-DXYNR_PORTABLE` selects it anywhere). Both compute every lane
/// as the scalar operation would, so the results do not depend on the choice.
const V2_PRELUDE: &str = r#"
/* Two-lane values: the flat map's x and y axes, computed side by side. */
#if defined(__GNUC__) && !defined(XYNR_PORTABLE)
typedef double xynr_v2 __attribute__((vector_size(16)));
#define XYNR_V2(x, y) ((xynr_v2){(x), (y)})
#define XYNR_LANE(v, i) ((v)[i])
#define XYNR_ADD(a, b) ((a) + (b))
#define XYNR_SUB(a, b) ((a) - (b))
#define XYNR_MUL(a, b) ((a) * (b))
#define XYNR_DIV(a, b) ((a) / (b))
#define XYNR_NEG(a) (-(a))
#else
typedef struct { double lane[2]; } xynr_v2;
#define XYNR_V2(x, y) ((xynr_v2){{(x), (y)}})
#define XYNR_LANE(v, i) ((v).lane[i])
#define XYNR_ADD(a, b) XYNR_V2((a).lane[0] + (b).lane[0], (a).lane[1] + (b).lane[1])
#define XYNR_SUB(a, b) XYNR_V2((a).lane[0] - (b).lane[0], (a).lane[1] - (b).lane[1])
#define XYNR_MUL(a, b) XYNR_V2((a).lane[0] * (b).lane[0], (a).lane[1] * (b).lane[1])
#define XYNR_DIV(a, b) XYNR_V2((a).lane[0] / (b).lane[0], (a).lane[1] / (b).lane[1])
#define XYNR_NEG(a) XYNR_V2(-(a).lane[0], -(a).lane[1])
#endif
"#;

/// The body of one function: declarations, two-lane operations and guard tests in
/// [`Paired::schedule`] order, then the stores into the caller's buffers (only reached on
/// success), then `return OK`.
fn body(model: &Model, kind: FnKind, lw: &Lowered, guards: &[GuardSpec]) -> String {
    let n = model.n;
    let f = model.functions.iter().find(|f| f.kind == kind).expect("function");
    let paired = Paired::new(lw, &axis_seeds(kind, n));
    let mut k = 0usize;
    let names: Vec<String> = lw
        .ops
        .iter()
        .enumerate()
        .map(|(i, op)| match op {
            Op::Input(inp) => input_name(*inp, n),
            Op::Const(_) => String::new(),
            _ if paired.home[i].is_some() => String::new(),
            _ => {
                k += 1;
                format!("t{}", k - 1)
            }
        })
        .collect();
    let name = |i: ValueId| -> String {
        match (lw.ops[i as usize], paired.home[i as usize]) {
            (Op::Const(b), _) => lit(val(b)),
            (_, Some((w, lane))) => format!("XYNR_LANE(v{w}, {lane})"),
            _ => names[i as usize].clone(),
        }
    };
    // sin and cos of one angle: declared together at the first of the two.
    let pairs = lw.sin_cos_pairs();
    let mut used = std::collections::HashSet::new();
    let mut made = vec![false; paired.vectors.len()];
    let mut s = String::new();
    for step in paired.schedule(lw) {
        let i = match step {
            PairedStep::Guard(g) => {
                let spec = &guards[g];
                let eps = match spec.kind {
                    GuardKind::Lrap => format!("{}_ZETA_EPS", upper(n)),
                    GuardKind::Orthogonal => format!("{}_COS_EPS", upper(n)),
                };
                let v = name(lw.guards[g]);
                let _ = writeln!(
                    s,
                    "    if (!(fabs({v}) > {eps})) return {};",
                    guard_macro(n, spec.kind, spec.link)
                );
                continue;
            }
            PairedStep::Lanes(w) => {
                let v = paired.vectors[w as usize];
                // Packed operands are made from their scalars on first use.
                for a in v.args {
                    let p = paired.vectors[a as usize];
                    if p.make == Make::Pack && !made[a as usize] {
                        made[a as usize] = true;
                        let _ = writeln!(s, "    const xynr_v2 v{a} = XYNR_V2({}, {});", name(p.x), name(p.y));
                    }
                }
                let [a, b] = v.args;
                let e = match lw.ops[v.x as usize] {
                    Op::Add(..) => format!("XYNR_ADD(v{a}, v{b})"),
                    Op::Sub(..) => format!("XYNR_SUB(v{a}, v{b})"),
                    Op::Mul(..) => format!("XYNR_MUL(v{a}, v{b})"),
                    Op::Div(..) => format!("XYNR_DIV(v{a}, v{b})"),
                    Op::Neg(_) => format!("XYNR_NEG(v{a})"),
                    Op::Recip(_) => format!("XYNR_DIV(XYNR_V2(1.0, 1.0), v{a})"),
                    op => unreachable!("generator bug: {op:?} is not a two-lane operation"),
                };
                made[w as usize] = true;
                let _ = writeln!(s, "    const xynr_v2 v{w} = {e};");
                continue;
            }
            PairedStep::Scalar(i) => i,
        };
        let t = &names[i as usize];
        let line = match lw.ops[i as usize] {
            Op::Const(_) => continue,
            Op::Input(inp) => {
                used.insert(input_param(inp));
                format!("const double {t} = {};", input_source(inp))
            }
            Op::Add(a, b) => format!("const double {t} = {} + {};", name(a), name(b)),
            Op::Sub(a, b) => format!("const double {t} = {} - {};", name(a), name(b)),
            Op::Neg(a) => format!("const double {t} = -{};", name(a)),
            Op::Mul(a, b) => format!("const double {t} = {} * {};", name(a), name(b)),
            Op::Div(a, b) => format!("const double {t} = {} / {};", name(a), name(b)),
            Op::Recip(a) => format!("const double {t} = 1.0 / {};", name(a)),
            Op::Sqrt(a) => format!("const double {t} = sqrt({});", name(a)),
            Op::Sin(a) | Op::Cos(a) => match pairs.get(&a).copied() {
                Some((ts, tc)) if i != ts.min(tc) => continue,
                Some((ts, tc)) => {
                    let x = name(a);
                    format!(
                        "const double {} = sin({x});\n    const double {} = cos({x});",
                        names[ts as usize], names[tc as usize]
                    )
                }
                _ if matches!(lw.ops[i as usize], Op::Sin(_)) => format!("const double {t} = sin({});", name(a)),
                _ => format!("const double {t} = cos({});", name(a)),
            },
            Op::Atan2(y, x) => format!("const double {t} = atan2({}, {});", name(y), name(x)),
        };
        let _ = writeln!(s, "    {line}");
    }
    if kind.tests_outputs() {
        let checks = crate::overflow::checks(lw);
        if !checks.is_empty() {
            let _ = writeln!(
                s,
                "    if (!({} == 0.0)) return {}_OVERFLOW;",
                zero_sum(&checks, &name),
                upper(n)
            );
        }
    }
    for (o, &l) in f.outputs.iter().zip(&lw.outputs) {
        let v = name(l);
        let i = o.index.unwrap_or(0);
        let place = match kind {
            _ if o.field.is_empty() => "*out".to_string(),
            FnKind::TrackStep if o.field == "cp" => format!("out->cp[{}][{}]", i / (2 * n + 2), i % (2 * n + 2)),
            FnKind::StateToFlat => format!("{}[{i}]", o.field),
            _ => format!("out->{}[{i}]", o.field),
        };
        let _ = writeln!(s, "    {place} = {v};");
    }
    // Only inputs can be unused (every output is written); `(void)` keeps -Wunused-parameter quiet.
    let unused: String = params_names(kind)
        .iter()
        .filter(|p| !used.contains(*p))
        .map(|p| format!("    (void){p};\n"))
        .collect();
    let _ = writeln!(s, "    return {}_OK;", upper(n));
    format!("{unused}{s}")
}

/// Σ (v − v) as a balanced tree, the same test as the Rust emitter's (`emit::overflow_test`).
fn zero_sum(values: &[ValueId], name: &dyn Fn(ValueId) -> String) -> String {
    match values {
        [x] => {
            let x = name(*x);
            format!("({x} - {x})")
        }
        _ => {
            let (a, b) = values.split_at(values.len() / 2);
            format!("({} + {})", zero_sum(a, name), zero_sum(b, name))
        }
    }
}

/// Emits `xynr_nN.h` and `xynr_nN.c` for `model` (the pure part of `codegen --lang c`).
pub fn c_module(model: &Model) -> CModule {
    let n = model.n;
    let (m, u) = (format!("xynr_n{n}"), upper(n));
    let cmd = command(n);
    let (q, z, zd, k1, k0, ns) = (n + 2, 2 * n + 1, 2 * n, 2 * n + 3, 2 * n + 2, 4 * n + 4);
    let mut h = String::new();
    let _ = write!(
        h,
        r#"// @generated by `{cmd}`. Do not edit by hand.
/*
 * Straight-line XYnR functions for n = {n} passive links, in C99: double only, no allocation,
 * no global state, no I/O. Emitted from the same lowered program as generated/src/n{n}.rs: the
 * same operations on the same operands, with the same guards tested in the same order (the flat
 * map runs independent operations in another order, see below; no result changes).
 *
 * Regenerate:  {cmd}              (writes generated/c/{m}.h and .c)
 *              {cmd} --out DIR    (anywhere else)
 * Check:       cargo run -p codegen -- --lang c --check  (fails when a committed file is stale)
 * Compile:     cc -std=c99 -O2 -c {m}.c, and link with -lm.
 *
 * Robot parameters are inputs, so these functions serve every robot with n = {n}. Inputs and
 * outputs are plain time derivatives; the extended state is
 * [x0, y0, th_1..th_n, dx0, dy0, dth_1..dth_n, zeta_n^(0)..zeta_n^(2n-1)].
 * Every function returns {u}_OK (0) or the code of the first guard that failed, and writes its
 * outputs only on success. Inputs are not checked: pass finite numbers. The flat map tests its
 * outputs for overflow ({u}_OVERFLOW); check the other functions' outputs yourself (Rust's
 * runtime::Generated does both around the same functions).
 * Bit-equal to the Rust module where the C compiler does not contract a*b+c into an FMA (gcc's
 * default under -std=c99; avoid -ffast-math and -ffp-contract=fast). The flat map computes its x
 * and y axes side by side in two-lane values: GCC's vector extension where the compiler is GCC
 * or Clang (packed SSE2 on x86-64), a plain C99 struct otherwise or with -DXYNR_PORTABLE; each
 * lane performs the scalar operation, so the results are the same either way.
 */
#ifndef {u}_H
#define {u}_H

#ifdef __cplusplus
extern "C" {{
#endif

/* Sizes. */
#define {u}_N {n}
#define {u}_STATE_LEN {ns}      /* the extended state */
#define {u}_FLAT_JET_LEN {k1}   /* a CP_n jet of orders 0..2n+2 (flat-map input, reference) */
#define {u}_STATE_JET_LEN {k0}  /* a CP_n jet of orders 0..2n+1 (reverse-map output, gains) */

/* Guard thresholds (generated::ZETA_EPS, generated::COS_EPS). */
#define {u}_ZETA_EPS {}
#define {u}_COS_EPS {}

/* Return codes: 0, or the guard that failed (LRAP_i = i, ORTHOGONAL_i = {ORTHOGONAL_BASE} + i). */
#define {u}_OK 0
#define {u}_OVERFLOW {OVERFLOW} /* flat map only: an output is not finite (nothing is written) */
"#,
        lit(ZETA_EPS),
        lit(COS_EPS)
    );
    for i in 1..=n {
        let _ = writeln!(
            h,
            "#define {} {} /* |zeta_{i}^(0)| (|A_{i}| in the flat map) <= ZETA_EPS */",
            guard_macro(n, GuardKind::Lrap, i),
            status_code(GuardKind::Lrap, i)
        );
    }
    for i in 1..n {
        let _ = writeln!(
            h,
            "#define {} {} /* links {i} and {} orthogonal: |cos(th_{i} - th_{})| <= COS_EPS */",
            guard_macro(n, GuardKind::Orthogonal, i),
            status_code(GuardKind::Orthogonal, i),
            i + 1,
            i + 1
        );
    }
    let _ = write!(
        h,
        r#"
/* Robot parameters (from runtime::Robot: l(), lambda(i, j), gravity). */
typedef struct {{
    double l[{n}];         /* joint spacings l_1..l_n; l_n is the last link's CP distance (m) */
    double lambda[{n}][{n}]; /* lambda_ij (m); only lambda[i][j] with i < j is read */
    double g0;           /* gravity in the plane of motion, 9.81 cos(psi) (m/s^2) */
}} {m}_params;

/* What {m}_flat_map writes. */
typedef struct {{
    double q[{q}];         /* (x0, y0, th_1..th_n); th_i in (-pi, pi] */
    double qd[{q}];        /* (dx0, dy0, dth_1..dth_n) */
    double base_acc[2];  /* (ddx0, ddy0) */
    double a[2];         /* (ddx0, ddy0 + g0) */
    double frame_acc[2]; /* a in the frame of link 1: (f, g) */
    double thdd[{n}];      /* ddth_1..ddth_n */
    double zeta[{z}];      /* zeta_n^(0..2n) (Eq. 28) */
    double xi[{z}];        /* xi_n^(0..2n) (Eq. 28); xi[0] = 0 */
    double lrap[{n}];      /* LRAP accelerations zeta_i^(0) = sigma_i |A_i| */
}} {m}_flat_map_out;

/* What {m}_controller writes. */
typedef struct {{
    double a[2];         /* base acceleration input (ddx0, ddy0 + g0) = R(th_1)*(f, g) */
    double frame_acc[2]; /* (f, g) */
    double zeta_dot[{zd}];  /* d/dt zeta_n^(0..2n-1) (Eq. 33) */
}} {m}_controller_out;

/* What {m}_track_step writes. */
typedef struct {{
    double cp[2][{k0}];    /* the actual CP_n derivatives 0..2n+1 (reverse map), x then y */
    double u[2];         /* the tracking law's new input */
    double a[2];         /* as in {m}_controller_out */
    double frame_acc[2];
    double zeta_dot[{zd}];
}} {m}_track_out;

/* The name of a return code ("ok", "lrap 2", "orthogonal 1-2"), a string literal. */
const char *{m}_status_name(int status);
"#
    );
    let mut c = String::new();
    let _ = write!(
        c,
        r#"// @generated by `{cmd}`. Do not edit by hand.
/* The functions declared in {m}.h; see there. */
#include "{m}.h"

#include <math.h>
{V2_PRELUDE}
const char *{m}_status_name(int status)
{{
    switch (status) {{
    case {u}_OK: return "ok";
    case {u}_OVERFLOW: return "overflow";
"#
    );
    for i in 1..=n {
        let _ = writeln!(
            c,
            "    case {}: return \"lrap {i}\";",
            guard_macro(n, GuardKind::Lrap, i)
        );
    }
    for i in 1..n {
        let _ = writeln!(
            c,
            "    case {}: return \"orthogonal {i}-{}\";",
            guard_macro(n, GuardKind::Orthogonal, i),
            i + 1
        );
    }
    c.push_str("    default: return \"unknown\";\n    }\n}\n");
    for kind in FnKind::ALL {
        let f = model.functions.iter().find(|f| f.kind == kind).expect("function");
        let lw = lower(model, f);
        let proto = prototype(kind, n);
        let _ = write!(h, "\n{}{proto};\n", doc(kind, n));
        let _ = write!(c, "\n{proto}\n{{\n{}}}\n", body(model, kind, &lw, &f.guards));
    }
    h.push_str(&format!("\n#ifdef __cplusplus\n}}\n#endif\n\n#endif /* {u}_H */\n"));
    CModule {
        n,
        stem: m,
        header: h,
        source: c,
    }
}

/// Named argument lengths, in the harness's record order.
type Lens = Vec<(&'static str, usize)>;

/// Input and output lengths of one function for n links, in the harness's record order.
fn io_lens(kind: FnKind, n: usize) -> (Lens, Lens) {
    let (k1, k0, ns) = (2 * n + 3, 2 * n + 2, 4 * n + 4);
    match kind {
        FnKind::FlatMap => (
            vec![("sigma", n), ("cx", k1), ("cy", k1)],
            vec![
                ("q", n + 2),
                ("qd", n + 2),
                ("base_acc", 2),
                ("a", 2),
                ("frame_acc", 2),
                ("thdd", n),
                ("zeta", 2 * n + 1),
                ("xi", 2 * n + 1),
                ("lrap", n),
            ],
        ),
        FnKind::StateToFlat => (vec![("state", ns)], vec![("cx", k0), ("cy", k0)]),
        FnKind::F | FnKind::G => {
            let mut i = vec![("state", ns)];
            if kind == FnKind::G {
                i.push(("u", 2));
            }
            (i, vec![("out", 1)])
        }
        FnKind::Controller => (
            vec![("state", ns), ("u", 2)],
            vec![("a", 2), ("frame_acc", 2), ("zeta_dot", 2 * n)],
        ),
        FnKind::TrackStep => (
            vec![("state", ns), ("ref_x", k1), ("ref_y", k1), ("gains", k0)],
            vec![
                ("cp", 2 * k0),
                ("u", 2),
                ("a", 2),
                ("frame_acc", 2),
                ("zeta_dot", 2 * n),
            ],
        ),
    }
}

/// Number of doubles a harness record of `kind` reads for n links: the parameters
/// (`l[n]`, `lambda[n][n]` row by row, `g0`), then the inputs in prototype order.
pub fn record_len(kind: FnKind, n: usize) -> usize {
    n + n * n + 1 + io_lens(kind, n).0.iter().map(|x| x.1).sum::<usize>()
}

/// Number of doubles the harness prints after a 0 status for `kind`: the outputs in struct
/// field order (track_step's `cp` as `cp[0]` then `cp[1]`).
pub fn output_len(kind: FnKind, n: usize) -> usize {
    io_lens(kind, n).1.iter().map(|x| x.1).sum()
}

/// The C source of a harness over modules `ns` (for the equality test and the C benchmark;
/// emitted on demand, never committed). It reads from stdin, whitespace-separated:
/// `N FUNCTION REPS COUNT`, then COUNT records of [`record_len`] doubles. With REPS = 0 it prints
/// one line per record: the status, then on success the [`output_len`] outputs with `%.17g`
/// (exact round trip). With REPS > 0 it calls the function REPS times over all records and
/// prints the mean wall-clock ns per call. It repeats until end of input.
pub fn harness_source(ns: &[usize]) -> String {
    let mut s = String::new();
    s.push_str(
        r#"/* Test and benchmark harness for the emitted XYnR C functions (emitted by codegen::emit_c::harness_source). */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
"#,
    );
    for &n in ns {
        let _ = writeln!(s, "#include \"xynr_n{n}.h\"");
    }
    s.push_str(
        r#"
static int read_doubles(double *v, long k)
{
    long i;
    for (i = 0; i < k; i++) {
        if (scanf("%lf", &v[i]) != 1) return 0;
    }
    return 1;
}

static void print_doubles(const double *v, long k)
{
    long i;
    for (i = 0; i < k; i++) printf(" %.17g", v[i]);
}

static double now_ns(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec * 1e9 + (double)t.tv_nsec;
}

static volatile int sink;
"#,
    );
    for &n in ns {
        let m = format!("xynr_n{n}");
        let _ = write!(
            s,
            r#"
static void params_n{n}(const double *r, {m}_params *p)
{{
    int i, j;
    for (i = 0; i < {n}; i++) p->l[i] = r[i];
    for (i = 0; i < {n}; i++)
        for (j = 0; j < {n}; j++) p->lambda[i][j] = r[{n} + {n} * i + j];
    p->g0 = r[{}];
}}
"#,
            n + n * n
        );
        for kind in FnKind::ALL {
            let name = kind.name();
            let (ins, outs) = io_lens(kind, n);
            let rl = record_len(kind, n);
            // Pointers into the record after the parameters.
            let mut decl = String::new();
            let mut off = String::from("off0");
            for (nm, len) in &ins {
                let _ = writeln!(decl, "const double *{nm} = r + {off};");
                off = format!("{off} + {len}");
            }
            let args: Vec<&str> = ins.iter().map(|x| x.0).collect();
            let (out_decl, out_arg, prints) = match kind {
                FnKind::StateToFlat => (
                    format!("double cx_out[{0}], cy_out[{0}];\n", 2 * n + 2),
                    "cx_out, cy_out".to_string(),
                    format!("print_doubles(cx_out, {0}); print_doubles(cy_out, {0});", 2 * n + 2),
                ),
                FnKind::F | FnKind::G => (
                    "double value;\n".into(),
                    "&value".into(),
                    "print_doubles(&value, 1);".into(),
                ),
                _ => {
                    let ty = match kind {
                        FnKind::FlatMap => "flat_map_out",
                        FnKind::Controller => "controller_out",
                        _ => "track_out",
                    };
                    let pr: Vec<String> = outs
                        .iter()
                        .map(|(f, len)| {
                            if *f == "cp" {
                                format!("print_doubles(&o.cp[0][0], {len});")
                            } else {
                                format!("print_doubles(o.{f}, {len});")
                            }
                        })
                        .collect();
                    (format!("{m}_{ty} o;\n"), "&o".into(), pr.join(" "))
                }
            };
            let call = format!("{m}_{name}(&ps[c], {}, {out_arg})", args.join(", "));
            // The record's input pointers and the output buffers, at the two loops' depths.
            let indent = |k: usize| -> String {
                format!("{decl}{out_decl}")
                    .lines()
                    .map(|l| format!("{:k$}{l}\n", ""))
                    .collect()
            };
            let (locals12, locals16) = (indent(12), indent(16));
            let _ = write!(
                s,
                r#"
static int run_n{n}_{name}(long reps, long count)
{{
    double *all = malloc(sizeof(double) * {rl} * (size_t)(count > 0 ? count : 1));
    {m}_params *ps = malloc(sizeof({m}_params) * (size_t)(count > 0 ? count : 1));
    long c, k;
    if (!all || !ps) return 0;
    for (c = 0; c < count; c++) {{
        if (!read_doubles(all + {rl} * c, {rl})) return 0;
        params_n{n}(all + {rl} * c, &ps[c]);
    }}
    if (reps == 0) {{
        for (c = 0; c < count; c++) {{
            const double *r = all + {rl} * c;
            const long off0 = {};
{locals12}            int st = {call};
            printf("%d", st);
            if (st == 0) {{ {prints} }}
            printf("\n");
        }}
    }} else {{
        double t0 = now_ns(), t1;
        for (k = 0; k < reps; k++) {{
            for (c = 0; c < count; c++) {{
                const double *r = all + {rl} * c;
                const long off0 = {};
{locals16}                sink += {call};
            }}
        }}
        t1 = now_ns();
        printf("%.3f\n", (t1 - t0) / ((double)reps * (double)count));
    }}
    fflush(stdout);
    free(all);
    free(ps);
    return 1;
}}
"#,
                n + n * n + 1,
                n + n * n + 1
            );
        }
    }
    s.push_str(
        r#"
int main(void)
{
    int n;
    char fn[32];
    long reps, count;
    while (scanf("%d %31s %ld %ld", &n, fn, &reps, &count) == 4) {
        int ok = 0;
"#,
    );
    for &n in ns {
        for kind in FnKind::ALL {
            let name = kind.name();
            let _ = writeln!(
                s,
                "        if (n == {n} && strcmp(fn, \"{name}\") == 0) ok = run_n{n}_{name}(reps, count);"
            );
        }
    }
    s.push_str(
        r#"        if (!ok) {
            fprintf(stderr, "harness: bad command or input for n = %d, %s\n", n, fn);
            return 1;
        }
    }
    return 0;
}
"#,
    );
    s
}
