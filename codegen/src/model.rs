//! The XYnR model for a given n: the expressions of the four functions of docs/ALGORITHM.md
//! (`flat_map`, `state_to_flat`, `f`/`g`/`controller`, the fused `track_step`) and the in-line
//! guards of each (the denominators it tests before dividing by them), with the robot
//! parameters l_i, λ_ij (i < j), g0 and the branch signs σ_i as symbolic inputs.
//!
//! Route chosen: the Taylor-coefficient recurrences, run symbolically (`jet::Jet`, a vector of
//! `ExprId`), exactly as ALGORITHM.md and the generic runtime do, for all four functions.
//!
//! The first route considered, d/dt of the LRAP recursion (e_i = A_i/ζ_i,
//! A_{i−1} = A_n + Σ (λ−l) D²e_j with D the memoised d/dt), is kept in [`flat_map_by_dt`] and
//! measured by `codegen --n N --stats --dt-route`. With the linear-size rules of `deriv.rs`
//! (the `Div` node reused in (u/v)', the `Sqrt` node in sqrt'), memoisation and hash-consing it
//! does not swell: for q, q̇ and the base acceleration it costs 70, 240, 561, 1083, 1856, 2930
//! operations for n = 1..6, polynomial like the recurrences (whose full flat map, with ζ, ξ, θ̈
//! and the LRAP accelerations as well, costs 92, 283, 632, 1191, 2014, 3155). The swell of
//! mature tools (docs/math.md, reference figures: 311, 1380, 5439, 20780, 79951) comes from expanding the quotients.
//! The recurrences were still chosen because (1) they also give the reverse map and the
//! controller directly: each new top Taylor coefficient is linear in its unknown, which d/dt
//! alone does not provide; (2) they are the same computation as the generic runtime, so the two
//! agree to rounding. d/dt remains in use as a partial derivative (∂ξ_n^(2n)/∂θ_{1,2}, the
//! coefficient that yields ¹ÿ0) and in tests, where the two routes are checked against each other.

use std::collections::BTreeMap;

use crate::deriv::{subst, Deriv};
use crate::expr::{ExprId, Graph, SymId};
use crate::jet::{self, Jet};

/// An input of a generated function, by where it lives in the Rust signature.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash, Debug)]
pub enum Input {
    /// `p.l[i]`.
    L(usize),
    /// `p.lambda[i][j]`, i < j.
    Lambda(usize, usize),
    /// `p.g0`.
    G0,
    /// `sigma[i]`.
    Sigma(usize),
    /// `cx[k]`.
    Cx(usize),
    /// `cy[k]`.
    Cy(usize),
    /// `state[k]`.
    State(usize),
    /// `u[k]`.
    U(usize),
    /// `reference[axis][k]`: the planned CP_n derivative k (0..=2n+2) along x (0) or y (1).
    Ref(usize, usize),
    /// `gains[j]`: the tracking-law gain of derivative j (0..=2n+1).
    Gain(usize),
}

/// One output slot: `out.field[index]`, or the return value when `field` is empty.
#[derive(Clone, Debug)]
pub struct Output {
    /// Field of the output struct or slice name (empty: return value).
    pub field: &'static str,
    /// Index within the field, if it is an array.
    pub index: Option<usize>,
    /// The expression.
    pub expr: ExprId,
}

/// Which denominator a guard tests (see `generated::Guard`).
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum GuardKind {
    /// An LRAP acceleration: |A_i| in the flat map, ζ_i^(0) in the state-based functions.
    Lrap,
    /// cos(θ_i − θ_{i+1}), the factor of the pivot (λ_{i,i+1} − l_{i+1})·cos(θ_i − θ_{i+1}).
    Orthogonal,
}

/// One in-line guard: the emitted function returns `Err` when |`expr`| is not above the
/// threshold. Guards are tested in list order, each as soon as its value is computed.
#[derive(Clone, Copy, Debug)]
pub struct GuardSpec {
    /// Which denominator.
    pub kind: GuardKind,
    /// 1-based link number (for `Orthogonal`, the inner link of the pair).
    pub link: usize,
    /// The tested value.
    pub expr: ExprId,
}

/// The functions emitted for one n.
#[derive(Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Debug)]
pub enum FnKind {
    /// CP jet → q, q̇, base acceleration, ζ, ξ, LRAP ζ_i^(0).
    FlatMap,
    /// Extended state → CP jet to order 2n+1.
    StateToFlat,
    /// ¹ẍ0.
    F,
    /// ¹ÿ0.
    G,
    /// The fused controller step.
    Controller,
    /// One closed-loop right-hand side: reverse map, tracking law and controller fused.
    TrackStep,
}

impl FnKind {
    /// All kinds, in emission order.
    pub const ALL: [FnKind; 6] = [
        FnKind::FlatMap,
        FnKind::StateToFlat,
        FnKind::F,
        FnKind::G,
        FnKind::Controller,
        FnKind::TrackStep,
    ];

    /// Whether the emitted function tests its own outputs for overflow (`Guard::Overflow`, the
    /// crate's `overflow` module). The flat map does: it is the call a planner makes per sample, and
    /// the test on the values in registers is what lets the checked call run at the raw one's
    /// speed. The state-based functions leave it to their callers (the on-board tracker and
    /// `runtime`'s wrapper test what they read back).
    pub fn tests_outputs(self) -> bool {
        self == FnKind::FlatMap
    }

    /// The Rust name.
    pub fn name(self) -> &'static str {
        match self {
            FnKind::FlatMap => "flat_map",
            FnKind::StateToFlat => "state_to_flat",
            FnKind::F => "f",
            FnKind::G => "g",
            FnKind::Controller => "controller",
            FnKind::TrackStep => "track_step",
        }
    }
}

/// One function's outputs.
#[derive(Clone, Debug)]
pub struct Function {
    /// Which function.
    pub kind: FnKind,
    /// Its outputs in slot order.
    pub outputs: Vec<Output>,
    /// The denominators it tests in line, in test order.
    pub guards: Vec<GuardSpec>,
}

/// The graph, the inputs by symbol, and the functions for one n.
pub struct Model {
    /// Number of passive links.
    pub n: usize,
    /// The expression graph.
    pub g: Graph,
    /// Where each symbol comes from.
    pub inputs: BTreeMap<SymId, Input>,
    /// The functions, in `FnKind::ALL` order.
    pub functions: Vec<Function>,
}

fn fact(k: usize) -> f64 {
    (1..=k).fold(1.0, |a, i| a * i as f64)
}

/// Builder state shared by the functions.
struct B {
    n: usize,
    g: Graph,
    inputs: BTreeMap<SymId, Input>,
}

impl B {
    fn input(&mut self, i: Input) -> ExprId {
        let name = match i {
            Input::L(a) => format!("l{a}"),
            Input::Lambda(a, b) => format!("lambda{a}_{b}"),
            Input::G0 => "g0".into(),
            Input::Sigma(a) => format!("sigma{a}"),
            Input::Cx(k) => format!("cx{k}"),
            Input::Cy(k) => format!("cy{k}"),
            Input::State(k) => format!("state{k}"),
            Input::U(k) => format!("u{k}"),
            Input::Ref(a, k) => format!("ref{a}_{k}"),
            Input::Gain(k) => format!("gain{k}"),
        };
        let e = self.g.sym(&name);
        self.inputs.insert(self.g.as_sym(e).unwrap(), i);
        e
    }

    /// λ_ij − l_j (0-based, i < j).
    fn lam_l(&mut self, i: usize, j: usize) -> ExprId {
        let lam = self.input(Input::Lambda(i, j));
        let l = self.input(Input::L(j));
        self.g.sub(lam, l)
    }
}

fn out(field: &'static str, index: Option<usize>, expr: ExprId) -> Output {
    Output { field, index, expr }
}

/// `a·b` for 2-vectors of expressions.
fn dot(g: &mut Graph, a: (ExprId, ExprId), b: (ExprId, ExprId)) -> ExprId {
    let x = g.mul(a.0, b.0);
    let y = g.mul(a.1, b.1);
    g.add(x, y)
}

fn flat_map(b: &mut B) -> Function {
    let n = b.n;
    let kk = 2 * n + 2;
    let g0 = b.input(Input::G0);
    let cx: Vec<ExprId> = (0..=kk).map(|k| b.input(Input::Cx(k))).collect();
    let cy: Vec<ExprId> = (0..=kk).map(|k| b.input(Input::Cy(k))).collect();
    // A_n = CP'' + g as a jet of order 2n.
    let mut anx: Jet = Vec::new();
    let mut any: Jet = Vec::new();
    for k in 0..=2 * n {
        let w = 1.0 / fact(k);
        anx.push(b.g.scale(cx[k + 2], w));
        let y = b.g.scale(cy[k + 2], w);
        any.push(if k == 0 { b.g.add(y, g0) } else { y });
    }
    let mut ex: Vec<Jet> = vec![Vec::new(); n];
    let mut ey: Vec<Jet> = vec![Vec::new(); n];
    let mut lrap = vec![b.g.num(0.0); n];
    let (mut ax, mut ay) = (anx.clone(), any.clone());
    let mut guards = Vec::new();
    for i in (0..n).rev() {
        let ord = 2 * (i + 1);
        let sx = jet::mul(&mut b.g, &ax, &ax, ord);
        let sy = jet::mul(&mut b.g, &ay, &ay, ord);
        let s = jet::add(&mut b.g, &sx, &sy);
        let sigma = b.input(Input::Sigma(i));
        let r0 = b.g.sqrt(s[0]);
        guards.push(GuardSpec {
            kind: GuardKind::Lrap,
            link: i + 1,
            expr: r0,
        });
        let z0 = b.g.mul(sigma, r0);
        let z = jet::sqrt_with(&mut b.g, &s, z0, ord);
        ex[i] = jet::div(&mut b.g, &ax, &z, ord);
        ey[i] = jet::div(&mut b.g, &ay, &z, ord);
        lrap[i] = z0;
        if i > 0 {
            let o = 2 * i;
            let mut nx = anx[..=o].to_vec();
            let mut ny = any[..=o].to_vec();
            for j in i..n {
                let w = b.lam_l(i - 1, j);
                let dx = jet::d2(&mut b.g, &ex[j], o);
                let dy = jet::d2(&mut b.g, &ey[j], o);
                for k in 0..=o {
                    let tx = b.g.mul(w, dx[k]);
                    nx[k] = b.g.add(nx[k], tx);
                    let ty = b.g.mul(w, dy[k]);
                    ny[k] = b.g.add(ny[k], ty);
                }
            }
            ax = nx;
            ay = ny;
        }
    }
    let mut outs = Vec::new();
    // Base point jet to order 2: x0 = X − Σ l_j c_j.
    let mut base = [[b.g.num(0.0); 3]; 2];
    for k in 0..=2 {
        let w = 1.0 / fact(k);
        let mut itx = vec![(cx[k], w)];
        let mut ity = vec![(cy[k], w)];
        for j in 0..n {
            let l = b.input(Input::L(j));
            let px = b.g.mul(l, ex[j][k]);
            let py = b.g.mul(l, ey[j][k]);
            itx.push((px, -1.0));
            ity.push((py, -1.0));
        }
        base[0][k] = b.g.lin(&itx);
        base[1][k] = b.g.lin(&ity);
    }
    let mut th = vec![];
    let mut thd = vec![];
    let mut thdd = vec![];
    for i in 0..n {
        let (c, s) = (ex[i].clone(), ey[i].clone());
        th.push(b.g.atan2(s[0], c[0]));
        let a = b.g.mul(c[0], s[1]);
        let bb = b.g.mul(s[0], c[1]);
        thd.push(b.g.sub(a, bb));
        let a = b.g.mul(c[0], s[2]);
        let bb = b.g.mul(s[0], c[2]);
        thdd.push(b.g.lin(&[(a, 2.0), (bb, -2.0)]));
    }
    outs.push(out("q", Some(0), base[0][0]));
    outs.push(out("q", Some(1), base[1][0]));
    for (i, &t) in th.iter().enumerate() {
        outs.push(out("q", Some(2 + i), t));
    }
    outs.push(out("qd", Some(0), base[0][1]));
    outs.push(out("qd", Some(1), base[1][1]));
    for (i, &t) in thd.iter().enumerate() {
        outs.push(out("qd", Some(2 + i), t));
    }
    let accx = b.g.scale(base[0][2], 2.0);
    let accy = b.g.scale(base[1][2], 2.0);
    outs.push(out("base_acc", Some(0), accx));
    outs.push(out("base_acc", Some(1), accy));
    let ay0 = b.g.add(accy, g0);
    outs.push(out("a", Some(0), accx));
    outs.push(out("a", Some(1), ay0));
    let (c1, s1) = (ex[0][0], ey[0][0]);
    let fx = dot(&mut b.g, (c1, s1), (accx, ay0));
    let ms1 = b.g.neg(s1);
    let fy = dot(&mut b.g, (ms1, c1), (accx, ay0));
    outs.push(out("frame_acc", Some(0), fx));
    outs.push(out("frame_acc", Some(1), fy));
    for (i, &t) in thdd.iter().enumerate() {
        outs.push(out("thdd", Some(i), t));
    }
    let (cn, sn) = (ex[n - 1][0], ey[n - 1][0]);
    let msn = b.g.neg(sn);
    for k in 0..=2 * n {
        let z = if k == 0 {
            lrap[n - 1]
        } else {
            dot(&mut b.g, (cn, sn), (cx[k + 2], cy[k + 2]))
        };
        outs.push(out("zeta", Some(k), z));
    }
    for k in 0..=2 * n {
        let x = if k == 0 {
            b.g.num(0.0)
        } else {
            dot(&mut b.g, (msn, cn), (cx[k + 2], cy[k + 2]))
        };
        outs.push(out("xi", Some(k), x));
    }
    for (i, &z) in lrap.iter().enumerate() {
        outs.push(out("lrap", Some(i), z));
    }
    Function {
        kind: FnKind::FlatMap,
        outputs: outs,
        guards,
    }
}

/// The reverse-map schedule of ALGORITHM.md on symbolic Taylor coefficients.
struct Rev {
    th: Vec<Jet>,
    c: Vec<Jet>,
    s: Vec<Jet>,
    z: Jet,
    pivot: Vec<ExprId>,
}

impl Rev {
    fn push_theta(&mut self, g: &mut Graph, i: usize, t: ExprId) {
        self.th[i].push(t);
        let k = self.th[i].len() - 1;
        let (c, s) = jet::sin_cos_coef(g, &self.th[i], &self.c[i], &self.s[i], k);
        self.c[i].push(c);
        self.s[i].push(s);
    }
    fn pop_theta(&mut self, i: usize) {
        self.th[i].pop();
        self.c[i].pop();
        self.s[i].pop();
    }
    /// [A_i]_m = [z e_n]_m + Σ_{j>i} (λ_ij − l_j)(m+1)(m+2)[e_j]_{m+2}.
    fn a_coef(&self, b: &mut B, i: usize, m: usize) -> (ExprId, ExprId) {
        let n = b.n;
        let mut x = jet::mul_coef(&mut b.g, &self.z, &self.c[n - 1], m);
        let mut y = jet::mul_coef(&mut b.g, &self.z, &self.s[n - 1], m);
        for j in i + 1..n {
            let w = b.lam_l(i, j);
            let w = b.g.scale(w, ((m + 1) * (m + 2)) as f64);
            let tx = b.g.mul(w, self.c[j][m + 2]);
            let ty = b.g.mul(w, self.s[j][m + 2]);
            x = b.g.add(x, tx);
            y = b.g.add(y, ty);
        }
        (x, y)
    }
    /// Coefficient m of C_i = e_i^⊥ · A_i.
    fn constraint(&self, b: &mut B, i: usize, m: usize) -> ExprId {
        let mut items = Vec::new();
        for a in 0..=m {
            let (ax, ay) = self.a_coef(b, i, m - a);
            let p = b.g.mul(self.s[i][a], ax);
            let q = b.g.mul(self.c[i][a], ay);
            items.push((p, -1.0));
            items.push((q, 1.0));
        }
        b.g.lin(&items)
    }
    /// θ_{i+1, m+2} from constraint i at order m.
    fn solve(&mut self, b: &mut B, i: usize, m: usize) {
        let zero = b.g.num(0.0);
        self.push_theta(&mut b.g, i + 1, zero);
        let r = self.constraint(b, i, m);
        self.pop_theta(i + 1);
        let q = b.g.div(r, self.pivot[i]);
        let t = b.g.scale(q, -1.0 / ((m + 1) * (m + 2)) as f64);
        self.push_theta(&mut b.g, i + 1, t);
    }
    /// z_m = ζ^(m)/m! − Σ_{a<m} z_a (e_{n,0} · e_{n,m−a}).
    fn z_next(&mut self, b: &mut B, zeta_m: ExprId, m: usize) {
        let n = b.n;
        let mut items = vec![(zeta_m, 1.0 / fact(m))];
        for a in 0..m {
            let d = dot(
                &mut b.g,
                (self.c[n - 1][0], self.s[n - 1][0]),
                (self.c[n - 1][m - a], self.s[n - 1][m - a]),
            );
            let p = b.g.mul(self.z[a], d);
            items.push((p, -1.0));
        }
        let z = b.g.lin(&items);
        self.z.push(z);
    }
    /// ξ^(k) = k! Σ_a z_a (e^⊥_{n,0} · e_{n,k−a}).
    fn xi(&self, b: &mut B, k: usize) -> ExprId {
        let n = b.n;
        let mut items = vec![];
        for a in 0..=k {
            let ms = b.g.neg(self.s[n - 1][0]);
            let d = dot(
                &mut b.g,
                (ms, self.c[n - 1][0]),
                (self.c[n - 1][k - a], self.s[n - 1][k - a]),
            );
            let p = b.g.mul(self.z[a], d);
            items.push((p, fact(k)));
        }
        b.g.lin(&items)
    }
}

fn state_functions(b: &mut B) -> Vec<Function> {
    let n = b.n;
    let st: Vec<ExprId> = (0..4 * n + 4).map(|k| b.input(Input::State(k))).collect();
    let zeta = |k: usize| st[2 * n + 4 + k];
    let mut r = Rev {
        th: vec![],
        c: vec![],
        s: vec![],
        z: vec![zeta(0)],
        pivot: vec![],
    };
    for i in 0..n {
        let (t0, t1) = (st[2 + i], st[n + 4 + i]);
        let c0 = b.g.cos(t0);
        let s0 = b.g.sin(t0);
        let c1 = b.g.mul(t1, s0);
        let c1 = b.g.neg(c1);
        let s1 = b.g.mul(t1, c0);
        r.th.push(vec![t0, t1]);
        r.c.push(vec![c0, c1]);
        r.s.push(vec![s0, s1]);
    }
    // Guards, in the generic implementation's order: the cosines of adjacent links (before the
    // pivots that contain them), the state's ζ_n^(0), then ζ_i^(0) = e_{i,0}·[A_i]_0 for i < n
    // (after the order-2 round below, before anything of higher order divides by them).
    let mut guards = Vec::new();
    for i in 0..n.saturating_sub(1) {
        let w = b.lam_l(i, i + 1);
        let cd = dot(&mut b.g, (r.c[i][0], r.s[i][0]), (r.c[i + 1][0], r.s[i + 1][0]));
        guards.push(GuardSpec {
            kind: GuardKind::Orthogonal,
            link: i + 1,
            expr: cd,
        });
        r.pivot.push(b.g.mul(w, cd));
    }
    guards.push(GuardSpec {
        kind: GuardKind::Lrap,
        link: n,
        expr: zeta(0),
    });
    r.z_next(b, zeta(1), 1);
    // θ̈_1 / 2 is the free parameter T of the controller's last order.
    let tsym = b.g.sym("T");
    let ux = b.input(Input::U(0));
    let uy = b.input(Input::U(1));
    let (cn, sn) = (r.c[n - 1][0], r.s[n - 1][0]);
    let zeta_top = dot(&mut b.g, (cn, sn), (ux, uy));
    let msn = b.g.neg(sn);
    let xi_target = dot(&mut b.g, (msn, cn), (ux, uy));
    for p in 2..=2 * n {
        if p == 2 {
            r.push_theta(&mut b.g, 0, tsym);
        }
        for j in (1..n).rev() {
            if p <= 2 * (j + 1) {
                r.solve(b, j - 1, p - 2);
            }
        }
        if p == 2 {
            for i in 0..n - 1 {
                let (ax, ay) = r.a_coef(b, i, 0);
                let z = dot(&mut b.g, (r.c[i][0], r.s[i][0]), (ax, ay));
                guards.push(GuardSpec {
                    kind: GuardKind::Lrap,
                    link: i + 1,
                    expr: z,
                });
            }
        }
        let zp = if p == 2 * n { zeta_top } else { zeta(p) };
        r.z_next(b, zp, p);
    }
    // state_to_flat: CP = x0 + Σ l_j e_j, CP' = ẋ0 + Σ l_j e_j', CP^[k] = (k−2)! [z e_n − g]_{k−2}.
    let g0 = b.input(Input::G0);
    let mut cxs = Vec::new();
    let mut cys = Vec::new();
    for k in 0..=1 {
        let mut ix = vec![(st[k * (n + 2)], 1.0)];
        let mut iy = vec![(st[k * (n + 2) + 1], 1.0)];
        for j in 0..n {
            let l = b.input(Input::L(j));
            let px = b.g.mul(l, r.c[j][k]);
            let py = b.g.mul(l, r.s[j][k]);
            ix.push((px, 1.0));
            iy.push((py, 1.0));
        }
        cxs.push(out("cx", Some(k), b.g.lin(&ix)));
        cys.push(out("cy", Some(k), b.g.lin(&iy)));
    }
    for k in 2..=2 * n + 1 {
        let m = k - 2;
        let x = jet::mul_coef(&mut b.g, &r.z, &r.c[n - 1], m);
        let y = jet::mul_coef(&mut b.g, &r.z, &r.s[n - 1], m);
        let x = b.g.scale(x, fact(m));
        let y = b.g.scale(y, fact(m));
        let y = if k == 2 { b.g.sub(y, g0) } else { y };
        cxs.push(out("cx", Some(k), x));
        cys.push(out("cy", Some(k), y));
    }
    cxs.extend(cys);
    let s2f = Function {
        kind: FnKind::StateToFlat,
        outputs: cxs,
        guards: guards.clone(),
    };

    // a = z e_n − Σ_j l_j e_j'' at t = 0; f = e_1·a, g = e_1^⊥·a.
    let mut itx = vec![];
    let mut ity = vec![];
    let pz = b.g.mul(r.z[0], cn);
    itx.push((pz, 1.0));
    let pz = b.g.mul(r.z[0], sn);
    ity.push((pz, 1.0));
    for j in 0..n {
        let l = b.input(Input::L(j));
        let px = b.g.mul(l, r.c[j][2]);
        let py = b.g.mul(l, r.s[j][2]);
        itx.push((px, -2.0));
        ity.push((py, -2.0));
    }
    let ax = b.g.lin(&itx);
    let ay = b.g.lin(&ity);
    let (c1, s1) = (r.c[0][0], r.s[0][0]);
    let f_t = dot(&mut b.g, (c1, s1), (ax, ay));
    let ms1 = b.g.neg(s1);
    let g_t = dot(&mut b.g, (ms1, c1), (ax, ay));
    // ξ^(2n) is affine in T: T* = (ξ_target − ξ|_{T=0}) / (∂ξ/∂T).
    let xi_top = r.xi(b, 2 * n);
    let ts = b.g.as_sym(tsym).unwrap();
    let mut d_t = Deriv::partial(&mut b.g, ts);
    let slope = d_t.d(&mut b.g, xi_top);
    let zero = b.g.num(0.0);
    let at0 = subst(&mut b.g, &[xi_top, slope], &BTreeMap::from([(ts, zero)]));
    let num = b.g.sub(xi_target, at0[0]);
    let tstar = b.g.div(num, at0[1]);
    // f does not depend on T (its T terms are T·(s_1 c_1 − c_1 s_1), which the simplifier does
    // not see because it never distributes products over sums), so T = 0 there is exact.
    let fv = subst(&mut b.g, &[f_t], &BTreeMap::from([(ts, zero)]))[0];
    let gv = subst(&mut b.g, &[g_t], &BTreeMap::from([(ts, tstar)]))[0];
    let f_fn = Function {
        kind: FnKind::F,
        outputs: vec![out("", None, fv)],
        guards: guards.clone(),
    };
    let g_fn = Function {
        kind: FnKind::G,
        outputs: vec![out("", None, gv)],
        guards: guards.clone(),
    };
    let mut outs = Vec::new();
    let p1 = b.g.mul(c1, fv);
    let p2 = b.g.mul(s1, gv);
    let axo = b.g.sub(p1, p2);
    let p1 = b.g.mul(s1, fv);
    let p2 = b.g.mul(c1, gv);
    let ayo = b.g.add(p1, p2);
    outs.push(out("a", Some(0), axo));
    outs.push(out("a", Some(1), ayo));
    outs.push(out("frame_acc", Some(0), fv));
    outs.push(out("frame_acc", Some(1), gv));
    let thd_n = st[n + 4 + n - 1];
    outs.push(out("zeta_dot", Some(0), zeta(1)));
    for k in 1..2 * n {
        let next = if k + 1 == 2 * n { zeta_top } else { zeta(k + 1) };
        let xk = r.xi(b, k);
        let t = b.g.mul(thd_n, xk);
        outs.push(out("zeta_dot", Some(k), b.g.add(next, t)));
    }
    let ctl = Function {
        kind: FnKind::Controller,
        outputs: outs,
        guards: guards.clone(),
    };

    let track = track_step(b, &s2f, &ctl, ux, uy);
    vec![s2f, f_fn, g_fn, ctl, track]
}

/// The fused closed-loop step: cp = state_to_flat(state), the tracking law
/// u = CP_d^[2n+2] + Σ_j K_j (CP_d^[j] − cp^[j]) per axis as expressions, substituted for the
/// u symbols of the controller's outputs. Everything lives in one graph, so the reverse map's
/// Taylor chain, sin/cos of the angles and the pivots are shared by all outputs.
fn track_step(b: &mut B, s2f: &Function, ctl: &Function, ux: ExprId, uy: ExprId) -> Function {
    let k0 = 2 * b.n + 2;
    let gains: Vec<ExprId> = (0..k0).map(|j| b.input(Input::Gain(j))).collect();
    let mut u = [ux, uy];
    for (axis, ua) in u.iter_mut().enumerate() {
        let top = b.input(Input::Ref(axis, k0));
        let mut items = vec![(top, 1.0)];
        for (j, &gain) in gains.iter().enumerate() {
            let r = b.input(Input::Ref(axis, j));
            let e = b.g.sub(r, s2f.outputs[axis * k0 + j].expr);
            items.push((b.g.mul(gain, e), 1.0));
        }
        *ua = b.g.lin(&items);
    }
    let map = BTreeMap::from([(b.g.as_sym(ux).unwrap(), u[0]), (b.g.as_sym(uy).unwrap(), u[1])]);
    let roots: Vec<ExprId> = ctl.outputs.iter().map(|o| o.expr).collect();
    let subbed = subst(&mut b.g, &roots, &map);
    let mut outs: Vec<Output> = s2f
        .outputs
        .iter()
        .enumerate()
        .map(|(i, o)| out("cp", Some(i), o.expr))
        .collect();
    outs.push(out("u", Some(0), u[0]));
    outs.push(out("u", Some(1), u[1]));
    for (o, &e) in ctl.outputs.iter().zip(&subbed) {
        outs.push(out(o.field, o.index, e));
    }
    Function {
        kind: FnKind::TrackStep,
        outputs: outs,
        guards: ctl.guards.clone(),
    }
}

/// Builds the model for `n` passive links.
pub fn build(n: usize) -> Model {
    assert!(n >= 1);
    let mut b = B {
        n,
        g: Graph::new(),
        inputs: BTreeMap::new(),
    };
    let fm = flat_map(&mut b);
    let mut functions = vec![fm];
    functions.extend(state_functions(&mut b));
    Model {
        n,
        g: b.g,
        inputs: b.inputs,
        functions,
    }
}

/// The flat map's outputs q, q̇ and base acceleration by the d/dt route (for `--stats --dt-route`
/// and tests): A_n = (X'', Y'' + g0), ζ_i = σ_i sqrt(A_i·A_i), e_i = A_i/ζ_i,
/// A_{i−1} = A_n + Σ_{j≥i} (λ_{i−1,j} − l_j) D²e_j with D the memoised d/dt along X_k → X_{k+1}.
pub fn flat_map_by_dt(n: usize) -> Model {
    let mut b = B {
        n,
        g: Graph::new(),
        inputs: BTreeMap::new(),
    };
    let kk = 2 * n + 2;
    let g0 = b.input(Input::G0);
    let cx: Vec<ExprId> = (0..=kk).map(|k| b.input(Input::Cx(k))).collect();
    let cy: Vec<ExprId> = (0..=kk).map(|k| b.input(Input::Cy(k))).collect();
    let mut rules = BTreeMap::new();
    for k in 0..kk {
        rules.insert(b.g.as_sym(cx[k]).unwrap(), cx[k + 1]);
        rules.insert(b.g.as_sym(cy[k]).unwrap(), cy[k + 1]);
    }
    let mut d = Deriv::new(rules);
    let anx = cx[2];
    let any = b.g.add(cy[2], g0);
    let (mut ax, mut ay) = (anx, any);
    let mut e = vec![(anx, any); n];
    for i in (0..n).rev() {
        let sigma = b.input(Input::Sigma(i));
        let s = dot(&mut b.g, (ax, ay), (ax, ay));
        let r = b.g.sqrt(s);
        let z = b.g.mul(sigma, r);
        e[i] = (b.g.div(ax, z), b.g.div(ay, z));
        if i > 0 {
            let (mut nx, mut ny) = (anx, any);
            for (j, &ej) in e.iter().enumerate().skip(i) {
                let w = b.lam_l(i - 1, j);
                let dx = d.dk(&mut b.g, ej.0, 2);
                let dy = d.dk(&mut b.g, ej.1, 2);
                let tx = b.g.mul(w, dx);
                let ty = b.g.mul(w, dy);
                nx = b.g.add(nx, tx);
                ny = b.g.add(ny, ty);
            }
            ax = nx;
            ay = ny;
        }
    }
    let mut outs = Vec::new();
    let mut x0 = vec![(cx[0], 1.0)];
    let mut y0 = vec![(cy[0], 1.0)];
    for (j, &(c, s)) in e.iter().enumerate() {
        let l = b.input(Input::L(j));
        x0.push((b.g.mul(l, c), -1.0));
        y0.push((b.g.mul(l, s), -1.0));
    }
    let x0 = b.g.lin(&x0);
    let y0 = b.g.lin(&y0);
    outs.push(out("q", Some(0), x0));
    outs.push(out("q", Some(1), y0));
    for (i, &(c, s)) in e.iter().enumerate() {
        let th = b.g.atan2(s, c);
        outs.push(out("q", Some(2 + i), th));
    }
    let x0d = d.d(&mut b.g, x0);
    let y0d = d.d(&mut b.g, y0);
    outs.push(out("qd", Some(0), x0d));
    outs.push(out("qd", Some(1), y0d));
    for (i, &(c, s)) in e.iter().enumerate() {
        let sd = d.d(&mut b.g, s);
        let cd = d.d(&mut b.g, c);
        let p = b.g.mul(c, sd);
        let q = b.g.mul(s, cd);
        outs.push(out("qd", Some(2 + i), b.g.sub(p, q)));
    }
    let x0dd = d.d(&mut b.g, x0d);
    let y0dd = d.d(&mut b.g, y0d);
    outs.push(out("base_acc", Some(0), x0dd));
    outs.push(out("base_acc", Some(1), y0dd));
    let functions = vec![Function {
        kind: FnKind::FlatMap,
        outputs: outs,
        guards: Vec::new(),
    }];
    Model {
        n,
        g: b.g,
        inputs: b.inputs,
        functions,
    }
}
