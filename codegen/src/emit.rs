//! Emission of one module `nN.rs`: `quote` builds the tokens of the types and of each lowered
//! function (one `let` per operation, sin/cos of one angle fused into `sin_cos`), `syn` parses
//! them (a parse failure is a generator bug) and `prettyplease` formats them.

use std::collections::HashSet;

use proc_macro2::{Ident, Literal, Span, TokenStream};
use quote::{format_ident, quote};

use crate::expr::val;
use crate::lower::{lower, Lowered, Op, Step, ValueId};
use crate::model::{FnKind, GuardKind, GuardSpec, Input, Model};

/// Errors of the emitter. Every one of them is a bug in the generator, not in its input.
#[derive(Debug, thiserror::Error)]
pub enum EmitError {
    /// The tokens did not parse as Rust.
    #[error("generator bug: emitted code for n = {n} does not parse: {source}")]
    Parse {
        /// Number of links.
        n: usize,
        /// The parser's error.
        source: syn::Error,
    },
}

fn lit_usize(n: usize) -> Literal {
    Literal::usize_unsuffixed(n)
}

fn lit_f64(x: f64) -> TokenStream {
    let l = Literal::f64_unsuffixed(x.abs());
    if x < 0.0 {
        quote!((-#l))
    } else {
        quote!(#l)
    }
}

/// The local an input is bound to: the paper's names, 1-based links (`th2`, `dth2`, `zeta0`,
/// `l1`, `lam12`, `cx3`, `ux`, `rx4`, `gain4`).
pub(crate) fn input_ident(i: Input, n: usize) -> Ident {
    match i {
        Input::L(a) => format_ident!("l{}", a + 1),
        Input::Lambda(a, b) => format_ident!("lam{}{}", a + 1, b + 1),
        Input::G0 => format_ident!("g0"),
        Input::Sigma(a) => format_ident!("sigma{}", a + 1),
        Input::Cx(k) => format_ident!("cx{}", k),
        Input::Cy(k) => format_ident!("cy{}", k),
        Input::State(k) => match k {
            0 => format_ident!("x0"),
            1 => format_ident!("y0"),
            _ if k < n + 2 => format_ident!("th{}", k - 1),
            _ if k == n + 2 => format_ident!("dx0"),
            _ if k == n + 3 => format_ident!("dy0"),
            _ if k < 2 * n + 4 => format_ident!("dth{}", k - n - 3),
            _ => format_ident!("zeta{}", k - 2 * n - 4),
        },
        Input::U(0) => format_ident!("ux"),
        Input::U(_) => format_ident!("uy"),
        Input::Ref(0, k) => format_ident!("rx{}", k),
        Input::Ref(_, k) => format_ident!("ry{}", k),
        Input::Gain(k) => format_ident!("gain{}", k),
    }
}

fn input_source(i: Input) -> TokenStream {
    match i {
        Input::L(a) => {
            let a = lit_usize(a);
            quote!(p.l[#a])
        }
        Input::Lambda(a, b) => {
            let (a, b) = (lit_usize(a), lit_usize(b));
            quote!(p.lambda[#a][#b])
        }
        Input::G0 => quote!(p.g0),
        Input::Sigma(a) => {
            let a = lit_usize(a);
            quote!(sigma[#a])
        }
        Input::Cx(k) => {
            let k = lit_usize(k);
            quote!(cx[#k])
        }
        Input::Cy(k) => {
            let k = lit_usize(k);
            quote!(cy[#k])
        }
        Input::State(k) => {
            let k = lit_usize(k);
            quote!(state[#k])
        }
        Input::U(k) => {
            let k = lit_usize(k);
            quote!(u[#k])
        }
        Input::Ref(a, k) => {
            let (a, k) = (lit_usize(a), lit_usize(k));
            quote!(reference[#a][#k])
        }
        Input::Gain(k) => {
            let k = lit_usize(k);
            quote!(gains[#k])
        }
    }
}

/// The parameter a given input comes from.
pub(crate) fn input_param(i: Input) -> &'static str {
    match i {
        Input::L(_) | Input::Lambda(..) | Input::G0 => "p",
        Input::Sigma(_) => "sigma",
        Input::Cx(_) => "cx",
        Input::Cy(_) => "cy",
        Input::State(_) => "state",
        Input::U(_) => "u",
        Input::Ref(..) => "reference",
        Input::Gain(_) => "gains",
    }
}

/// The statement that returns the guard's error when |`v`| is not above its threshold.
fn guard_check(g: &GuardSpec, v: TokenStream) -> TokenStream {
    let link = lit_usize(g.link);
    match g.kind {
        GuardKind::Lrap => {
            quote!(if !(math::abs(#v) > ZETA_EPS) { return Err(Guard::Lrap { link: #link, value: #v }); })
        }
        GuardKind::Orthogonal => {
            quote!(if !(math::abs(#v) > COS_EPS) { return Err(Guard::Orthogonal { link: #link, cos: #v }); })
        }
    }
}

/// The statements of a lowered function body with its guards in line, and the parameters it
/// reads, in the order of [`Lowered::schedule`].
fn body(lw: &Lowered, guards: &[GuardSpec], n: usize) -> (Vec<TokenStream>, HashSet<&'static str>) {
    let mut used = HashSet::new();
    let ids = let_names(lw, n);
    let name = |i: ValueId| -> TokenStream {
        match lw.ops[i as usize] {
            Op::Const(b) => lit_f64(val(b)),
            Op::Input(inp) => {
                let id = input_ident(inp, n);
                quote!(#id)
            }
            _ => {
                let id = &ids[i as usize];
                quote!(#id)
            }
        }
    };
    // sin and cos of one angle: declared together at the first of the two.
    let pairs = lw.sin_cos_pairs();
    let mut stmts = Vec::new();
    for step in lw.schedule() {
        let i = match step {
            Step::Op(i) => i,
            Step::Guard(k) => {
                stmts.push(guard_check(&guards[k], name(lw.guards[k])));
                continue;
            }
        };
        let op = &lw.ops[i as usize];
        let t = ids[i as usize].clone();
        let s = match *op {
            Op::Const(_) => None,
            Op::Input(inp) => {
                used.insert(input_param(inp));
                let id = input_ident(inp, n);
                let src = input_source(inp);
                Some(quote!(let #id = #src;))
            }
            Op::Add(a, b) => {
                let (a, b) = (name(a), name(b));
                Some(quote!(let #t = #a + #b;))
            }
            Op::Sub(a, b) => {
                let (a, b) = (name(a), name(b));
                Some(quote!(let #t = #a - #b;))
            }
            Op::Neg(a) => {
                let a = name(a);
                Some(quote!(let #t = -#a;))
            }
            Op::Mul(a, b) => {
                let (a, b) = (name(a), name(b));
                Some(quote!(let #t = #a * #b;))
            }
            Op::Div(a, b) => {
                let (a, b) = (name(a), name(b));
                Some(quote!(let #t = #a / #b;))
            }
            Op::Recip(a) => {
                let a = name(a);
                Some(quote!(let #t = 1.0 / #a;))
            }
            Op::Sqrt(a) => {
                let a = name(a);
                Some(quote!(let #t = math::sqrt(#a);))
            }
            Op::Sin(a) | Op::Cos(a) => match pairs.get(&a).copied() {
                Some((ts, tc)) => {
                    if i != ts.min(tc) {
                        None
                    } else {
                        let (ts, tc) = (&ids[ts as usize], &ids[tc as usize]);
                        let a = name(a);
                        Some(quote!(let (#ts, #tc) = math::sin_cos(#a);))
                    }
                }
                _ => {
                    let a = name(a);
                    if matches!(op, Op::Sin(_)) {
                        Some(quote!(let #t = math::sin(#a);))
                    } else {
                        Some(quote!(let #t = math::cos(#a);))
                    }
                }
            },
            Op::Atan2(y, x) => {
                let (y, x) = (name(y), name(x));
                Some(quote!(let #t = math::atan2(#y, #x);))
            }
        };
        stmts.extend(s);
    }
    (stmts, used)
}

/// Names of the `let`s: t0, t1, ... in emission order (inputs keep their own names).
fn let_names(lw: &Lowered, n: usize) -> Vec<Ident> {
    let mut k: usize = 0;
    lw.ops
        .iter()
        .map(|op| match op {
            Op::Input(i) => input_ident(*i, n),
            Op::Const(_) => format_ident!("unused_const"),
            _ => {
                k += 1;
                format_ident!("t{}", k - 1)
            }
        })
        .collect()
}

/// Doc text and signature of each function.
fn signature(kind: FnKind, n: usize) -> (String, TokenStream) {
    let nn = lit_usize(n);
    let k1 = lit_usize(2 * n + 3);
    let k0 = lit_usize(2 * n + 2);
    let ns = lit_usize(4 * n + 4);
    let m = module_type(n);
    let state_guards = "# Errors\n\
         The first guard that fails, tested where its value is computed: links i, i+1 orthogonal\n\
         ([`Guard::Orthogonal`], |cos(θ_i − θ_{i+1})| ≤ [`crate::COS_EPS`], the pivot of the reverse map),\n\
         then ζ_n^(0) and ζ_1^(0)..ζ_{n−1}^(0) ([`Guard::Lrap`], |ζ_i^(0)| ≤ [`ZETA_EPS`], Eqs. 36–39).\n\
         Nothing is written on error.";
    match kind {
        FnKind::FlatMap => (
            format!(
                "Flat map (docs/ALGORITHM.md; Eq. 20 for the LRAP recursion: docs/math.md): the CP_{n} jet to q, q̇,\n\
                 the base acceleration (Eq. 3's input), θ̈, ζ_n^(k) and ξ_n^(k) (Eq. 28) and the LRAP\n\
                 accelerations ζ_i^(0) = σ_i |A_i|.\n\n\
                 # Inputs\n\
                 - `p`: robot parameters.\n\
                 - `sigma[i]`: branch sign σ_(i+1) = ±1 of link i+1 (ζ_i = σ_i |A_i|).\n\
                 - `cx[k]`, `cy[k]`: k-th time derivatives x_n^\\[k\\], y_n^\\[k\\] of CP_{n}, k = 0..={}.\n\n\
                 # Outputs\n\
                 - `out`: see [`FlatMapOut`], written only on success.\n\n\
                 # Errors\n\
                 [`Guard::Lrap`] with `value` = |A_i| for the first link, from the outermost in, whose\n\
                 |A_i| ≤ [`ZETA_EPS`] (tested before e_i = A_i / ζ_i is formed); then [`Guard::Overflow`]\n\
                 when an output is not finite (only the outputs whose overflow no other tested output\n\
                 implies are tested, on the values before they are stored).",
                2 * n + 2
            ),
            quote!(pub fn flat_map(p: &Params, sigma: &[f64; #nn], cx: &[f64; #k1], cy: &[f64; #k1], out: FlatMapOut<'_, #m>) -> Result<(), Guard>),
        ),
        FnKind::StateToFlat => (
            format!(
                "Reverse map (Eqs. 22, 26, 28): the extended state to the CP_{n} jet up to order {}.\n\n\
                 # Inputs\n\
                 - `p`: robot parameters.\n\
                 - `state`: {STATE_DOC}\n\n\
                 # Outputs\n\
                 - `cx[k]`, `cy[k]`: x_n^\\[k\\], y_n^\\[k\\], k = 0..={}.\n\n{state_guards}",
                2 * n + 1,
                2 * n + 1
            ),
            quote!(pub fn state_to_flat(p: &Params, state: &[f64; #ns], cx: &mut [f64; #k0], cy: &mut [f64; #k0]) -> Result<(), Guard>),
        ),
        FnKind::F => (
            format!(
                "The inverse function f of Eq. (33): ¹ẍ0, the base acceleration along link 1.\n\n\
                 # Inputs\n- `p`: robot parameters.\n- `state`: {STATE_DOC}\n\n\
                 # Output\n- ¹ẍ0 (m/s²).\n\n{state_guards}"
            ),
            quote!(pub fn f(p: &Params, state: &[f64; #ns]) -> Result<f64, Guard>),
        ),
        FnKind::G => (
            format!(
                "The inverse function g of Eq. (33): ¹ÿ0, the base acceleration across link 1.\n\n\
                 # Inputs\n- `p`: robot parameters.\n- `state`: {STATE_DOC}\n\
                 - `u`: the new input (u_x, u_y) = CP_{n}^\\[{}\\].\n\n\
                 # Output\n- ¹ÿ0 (m/s²).\n\n{state_guards}",
                2 * n + 2
            ),
            quote!(pub fn g(p: &Params, state: &[f64; #ns], u: &[f64; 2]) -> Result<f64, Guard>),
        ),
        FnKind::Controller => (
            format!(
                "One fused step of the linearizing controller (Eq. 33): a = R(θ_1)·(f, g) and ζ̇.\n\n\
                 # Inputs\n- `p`: robot parameters.\n- `state`: {STATE_DOC}\n\
                 - `u`: the new input (u_x, u_y) = CP_{n}^\\[{}\\].\n\n\
                 # Outputs\n- `out`: see [`ControllerOut`].\n\n{state_guards}",
                2 * n + 2
            ),
            quote!(pub fn controller(p: &Params, state: &[f64; #ns], u: &[f64; 2], out: ControllerOut<'_, #m>) -> Result<(), Guard>),
        ),
        FnKind::TrackStep => (
            format!(
                "One closed-loop right-hand side: [`state_to_flat`], the tracking law (Eqs. 41–42) and\n\
                 [`controller`] fused, so the angles' sin/cos and the reverse map's Taylor chain are\n\
                 computed once.\n\n\
                 # Inputs\n- `p`: robot parameters.\n- `state`: {STATE_DOC}\n\
                 - `reference[axis][k]`: the planned CP_{n} derivatives, k = 0..={}, x then y.\n\
                 - `gains[j]`: the tracking-law gains, j = 0..={}.\n\n\
                 # Outputs\n- `out`: see [`TrackOut`]: `cp` = `state_to_flat(state)`,\n  \
                 `u[axis]` = `reference[axis][{}]` + Σ_j `gains[j]`·(`reference[axis][j]` − `cp[axis][j]`),\n  \
                 then what `controller(p, state, u)` returns.\n\n{state_guards}",
                2 * n + 2,
                2 * n + 1,
                2 * n + 2
            ),
            quote!(pub fn track_step(p: &Params, state: &[f64; #ns], reference: [&[f64; #k1]; 2], gains: &[f64; #k0], out: TrackOut<'_, #m>) -> Result<(), Guard>),
        ),
    }
}

/// The unit type of module `nN` that implements `generated::Module`: `N1`, `N2`, ...
fn module_type(n: usize) -> Ident {
    format_ident!("N{}", n)
}

const STATE_DOC: &str = "the extended state [x0, y0, θ_1..θ_n, ẋ0, ẏ0, θ̇_1..θ̇_n, ζ_n^(0)..ζ_n^(2n−1)].";

fn params_names(kind: FnKind) -> &'static [&'static str] {
    match kind {
        FnKind::FlatMap => &["p", "sigma", "cx", "cy"],
        FnKind::StateToFlat | FnKind::F => &["p", "state"],
        FnKind::G | FnKind::Controller => &["p", "state", "u"],
        FnKind::TrackStep => &["p", "state", "reference", "gains"],
    }
}

/// The tokens of one function and its lowering.
fn function_tokens(model: &Model, kind: FnKind) -> (TokenStream, Lowered) {
    let f = model.functions.iter().find(|f| f.kind == kind).expect("function");
    let lw = lower(model, f);
    let (stmts, used) = body(&lw, &f.guards, model.n);
    let mut unused = Vec::new();
    for &p in params_names(kind) {
        if !used.contains(p) {
            let id = Ident::new(p, Span::call_site());
            unused.push(quote!(let _ = #id;));
        }
    }
    let ids = let_names(&lw, model.n);
    let mut assigns = Vec::new();
    let mut ret = None;
    for (o, &l) in f.outputs.iter().zip(&lw.outputs) {
        let v = match lw.ops[l as usize] {
            Op::Const(b) => lit_f64(val(b)),
            Op::Input(i) => {
                let id = input_ident(i, model.n);
                quote!(#id)
            }
            _ => {
                let id = &ids[l as usize];
                quote!(#id)
            }
        };
        if o.field.is_empty() {
            ret = Some(v);
            continue;
        }
        let idx = lit_usize(o.index.unwrap_or(0));
        let place = match kind {
            FnKind::TrackStep if o.field == "cp" => {
                let i = o.index.unwrap_or(0);
                let k0 = 2 * model.n + 2;
                let (a, k) = (lit_usize(i / k0), lit_usize(i % k0));
                quote!(out.cp[#a][#k])
            }
            FnKind::StateToFlat => {
                let fld = Ident::new(o.field, Span::call_site());
                quote!(#fld[#idx])
            }
            _ => {
                let fld = Ident::new(o.field, Span::call_site());
                quote!(out.#fld[#idx])
            }
        };
        assigns.push(quote!(#place = #v;));
    }
    let overflow = if kind.tests_outputs() {
        overflow_test(&crate::overflow::checks(&lw), |l| {
            let id = &ids[l as usize];
            quote!(#id)
        })
    } else {
        quote!()
    };
    let (doc, sig) = signature(kind, model.n);
    let docs = doc.lines().map(|l| {
        let l = format!(" {l}");
        quote!(#[doc = #l])
    });
    let tail = match ret {
        Some(v) => quote!(Ok(#v)),
        None => quote!(Ok(())),
    };
    let ts = quote! {
        #(#docs)*
        #[inline(never)]
        #sig {
            #(#unused)*
            #(#stmts)*
            #overflow
            #(#assigns)*
            #tail
        }
    };
    (ts, lw)
}

/// `if !(Σ (v − v) == 0.0) { return Err(Guard::Overflow); }` over the values `crate::overflow`
/// chose: v − v is +0 for finite v and NaN otherwise, and a NaN term makes the sum NaN. The sum
/// is a balanced tree, so its additions do not wait on each other.
fn overflow_test(values: &[ValueId], name: impl Fn(ValueId) -> TokenStream + Copy) -> TokenStream {
    fn tree(v: &[ValueId], name: impl Fn(ValueId) -> TokenStream + Copy) -> TokenStream {
        match v {
            [x] => {
                let x = name(*x);
                quote!(math::zero_if_finite(#x))
            }
            _ => {
                let (a, b) = v.split_at(v.len() / 2);
                let (a, b) = (tree(a, name), tree(b, name));
                quote!((#a + #b))
            }
        }
    }
    if values.is_empty() {
        return quote!();
    }
    let sum = tree(values, name);
    quote!(if !(#sum == 0.0) { return Err(Guard::Overflow); })
}

fn doc_attrs(text: &str, inner: bool) -> TokenStream {
    let lines = text.lines().map(|l| {
        let l = format!(" {l}");
        if inner {
            quote!(#![doc = #l])
        } else {
            quote!(#[doc = #l])
        }
    });
    quote!(#(#lines)*)
}

/// The type definitions of module `nN` and its `Module` implementation.
fn types(n: usize) -> TokenStream {
    let nn = lit_usize(n);
    let d = |s: &str| doc_attrs(s, false);
    let (d_params, d_l, d_lam, d_g0) = (
        d("Robot parameters (from `runtime::Robot`: `l()`, `lambda(i, j)`, gravity)."),
        d("Joint spacings l_1..l_n; l_n is the centre-of-percussion distance of the last link (m)."),
        d("λ_ij (m); only `lambda[i][j]` with i < j is read."),
        d("Gravity in the plane of motion, g0 = 9.81 cos ψ (m/s²)."),
    );
    let dn = d("Number of passive links of this module.");
    let m = module_type(n);
    let dm = d(&format!(
        "This module as a [`Module`]: `generated::for_each_module!` lists it, and\n\
         `runtime::Generated<{m}>` wraps it."
    ));
    let arr = |k: usize| {
        let k = lit_usize(k);
        quote!([f64; #k])
    };
    let (q, z, zd, k1, k0, st) = (
        arr(n + 2),
        arr(2 * n + 1),
        arr(2 * n),
        arr(2 * n + 3),
        arr(2 * n + 2),
        arr(4 * n + 4),
    );
    // COS_EPS only guards pairs of links.
    let cos_eps = if n >= 2 { quote!(COS_EPS,) } else { quote!() };
    quote! {
        use crate::{math, ControllerOut, FlatMapOut, Guard, Module, TrackOut, #cos_eps ZETA_EPS};
        #dn
        pub const N: usize = #nn;
        #d_params
        #[derive(Clone, Copy, Debug, PartialEq, Default)]
        pub struct Params {
            #d_l
            pub l: [f64; #nn],
            #d_lam
            pub lambda: [[f64; #nn]; #nn],
            #d_g0
            pub g0: f64,
        }
        #dm
        #[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
        pub struct #m;
        impl Module for #m {
            const N: usize = #nn;
            type Params = Params;
            type Links = [f64; #nn];
            type Q = #q;
            type Zeta = #z;
            type ZetaDot = #zd;
            type FlatJet = #k1;
            type StateJet = #k0;
            type State = #st;
            fn params(l: &[f64; #nn], lambda: &dyn Fn(usize, usize) -> f64, g0: f64) -> Params {
                Params { l: *l, lambda: core::array::from_fn(|i| core::array::from_fn(|j| lambda(i, j))), g0 }
            }
            fn g0(p: &Params) -> f64 {
                p.g0
            }
            #[inline]
            fn flat_map(p: &Params, sigma: &[f64; #nn], cx: &#k1, cy: &#k1, out: FlatMapOut<'_, Self>) -> Result<(), Guard> {
                flat_map(p, sigma, cx, cy, out)
            }
            #[inline]
            fn state_to_flat(p: &Params, state: &#st, cx: &mut #k0, cy: &mut #k0) -> Result<(), Guard> {
                state_to_flat(p, state, cx, cy)
            }
            #[inline]
            fn f(p: &Params, state: &#st) -> Result<f64, Guard> {
                f(p, state)
            }
            #[inline]
            fn g(p: &Params, state: &#st, u: &[f64; 2]) -> Result<f64, Guard> {
                g(p, state, u)
            }
            #[inline]
            fn controller(p: &Params, state: &#st, u: &[f64; 2], out: ControllerOut<'_, Self>) -> Result<(), Guard> {
                controller(p, state, u, out)
            }
            #[inline]
            fn track_step(p: &Params, state: &#st, reference: [&#k1; 2], gains: &#k0, out: TrackOut<'_, Self>) -> Result<(), Guard> {
                track_step(p, state, reference, gains, out)
            }
        }
    }
}

/// Statistics of one emitted function.
#[derive(Clone, Debug)]
pub struct FnStats {
    /// Which function.
    pub kind: FnKind,
    /// Expression-tree size of the outputs with no sharing at all.
    pub tree_nodes: f64,
    /// Hash-consed, simplified DAG nodes reachable from the outputs.
    pub dag_nodes: usize,
    /// Emitted `let`s after lowering, CSE and dead-code removal.
    pub lets: usize,
    /// Operation counts.
    pub counts: crate::lower::Counts,
}

/// The command that makes module `n`.
pub fn command(n: usize) -> String {
    format!("cargo run -p codegen -- --n {n}")
}

/// The formatted source of `generated/src/nN.rs` and per-function statistics.
pub fn module_source(model: &Model) -> Result<(String, Vec<FnStats>), EmitError> {
    let n = model.n;
    let note =
        "Robot parameters are inputs, so this module serves every robot with n = {n}.".replace("{n}", &n.to_string());
    module_source_with(model, &command(n), &note)
}

/// Like [`module_source`], with the command named in the header and a note on the parameters.
pub fn module_source_with(model: &Model, cmd: &str, note: &str) -> Result<(String, Vec<FnStats>), EmitError> {
    let n = model.n;
    let mut fns = Vec::new();
    let mut stats = Vec::new();
    for kind in FnKind::ALL {
        let (ts, lw) = function_tokens(model, kind);
        let f = model.functions.iter().find(|f| f.kind == kind).expect("function");
        let roots: Vec<_> = f.outputs.iter().map(|o| o.expr).collect();
        stats.push(FnStats {
            kind,
            tree_nodes: crate::lower::tree_size(&model.g, &roots),
            dag_nodes: model.g.reachable(&roots).len(),
            lets: lw.lets(),
            counts: lw.counts(),
        });
        fns.push(ts);
    }
    let header = doc_attrs(
        &format!(
            "Straight-line XYnR functions for n = {n} passive links.\n\n\
             Generated by `{cmd}`; do not edit by hand (the freshness test fails\n\
             when this file differs from what the generator emits).\n\n\
             {note}\n\
             Inputs and outputs are plain time derivatives, not Taylor coefficients."
        ),
        true,
    );
    let ty = types(n);
    let file = quote! {
        #header
        #![allow(clippy::all, clippy::pedantic, clippy::nursery)]
        #![allow(unused_parens)]
        #ty
        #(#fns)*
    };
    let parsed: syn::File = syn::parse2(file).map_err(|source| EmitError::Parse { n, source })?;
    let text = prettyplease::unparse(&parsed);
    Ok((format!("// @generated by `{cmd}`. Do not edit by hand.\n{text}"), stats))
}

/// The formatted source of `generated/src/lib.rs`: the contract, the shipped modules, `SHIPPED`
/// and the registry macro `for_each_module!`.
pub fn lib_source(shipped: &[usize]) -> Result<String, EmitError> {
    let header = doc_attrs(
        "Straight-line controllers emitted by `cargo run -p codegen -- --n N`, one module per\n\
         number of passive links, each implementing [`Module`] (the hand-written `contract.rs`).\n\
         Do not edit by hand: `codegen` rewrites this file too, listing every emitted module in\n\
         [`SHIPPED`] and [`for_each_module!`], so a new n plugs in everywhere with no hand edit.\n\n\
         `#![no_std]`: the emitted code allocates nothing and calls sqrt, sin, cos and atan2\n\
         through [`math`], std's with the default `std` feature and the `libm` crate's without it\n\
         (`cargo build -p generated --no-default-features`).",
        true,
    );
    let mods = shipped.iter().map(|&n| {
        let m = format_ident!("n{}", n);
        quote!(#[rustfmt::skip] pub mod #m;)
    });
    let list = shipped.iter().map(|&n| lit_usize(n));
    let d = doc_attrs("The numbers of passive links n with a shipped module `nN`.", false);
    let dm = doc_attrs(
        "Invokes `$callback!(n, module, Type)` once per shipped module, in increasing n: for\n\
         example `(3, n3, generated::n3::N3)`. `n` is a literal, `module` an ident and `Type` a\n\
         type implementing [`Module`]. Dispatch, tests and benchmarks that loop over modules\n\
         expand from this macro, so they follow the emitted modules without a hand edit.\n\n\
         ```\n\
         macro_rules! count { ($n:literal, $m:ident, $t:ty) => { assert_eq!(<$t as generated::Module>::N, $n); }; }\n\
         generated::for_each_module!(count);\n\
         ```",
        false,
    );
    let calls = shipped.iter().map(|&n| {
        let m = format_ident!("n{}", n);
        let t = module_type(n);
        let nl = lit_usize(n);
        quote!($callback!(#nl, #m, $crate::#m::#t);)
    });
    let file = quote! {
        #header
        #![no_std]
        // The emitted items carry `#[rustfmt::skip]`: they are formatted by prettyplease, and the
        // freshness test compares them byte for byte, so `cargo fmt` must leave them alone.
        // std only for the `std` feature's transcendentals and `impl std::error::Error for Guard`.
        #[cfg(feature = "std")]
        extern crate std;
        mod contract;
        pub use contract::*;
        mod plan_jet;
        pub use plan_jet::*;
        mod arm;
        pub use arm::*;
        mod tracker;
        pub use tracker::*;
        mod serial;
        pub use serial::*;
        mod serial_torque;
        pub use serial_torque::*;
        #(#mods)*
        #d
        #[rustfmt::skip]
        pub const SHIPPED: &[usize] = &[#(#list),*];
        #dm
        #[macro_export]
        #[rustfmt::skip]
        macro_rules! for_each_module {
            ($callback:ident) => {
                #(#calls)*
            };
        }
    };
    let parsed: syn::File = syn::parse2(file).map_err(|source| EmitError::Parse { n: 0, source })?;
    Ok(format!(
        "// @generated by `cargo run -p codegen -- --n N`. Do not edit by hand.\n{}",
        prettyplease::unparse(&parsed)
    ))
}
