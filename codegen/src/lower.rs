//! Lowering of one function's outputs to straight-line binary operations: dead code is never
//! lowered (only nodes reachable from the outputs), sums and products become left folds in
//! canonical (id) order so that common prefixes are shared, integer powers become square-and-
//! multiply chains, a denominator used more than once is inverted once and multiplied, and the
//! result is hash-consed again (commutative operands sorted) as a second CSE pass.

use std::collections::HashMap;

use crate::expr::{bits, val, ExprId, Graph, Node};
use crate::model::{Function, Input, Model};

/// Id of a lowered value: the index, in `Lowered::ops`, of the operation that computes it.
pub type ValueId = u32;

/// A lowered operation.
#[derive(Clone, Copy, PartialEq, Eq, Hash, Debug)]
pub enum Op {
    /// A function input.
    Input(Input),
    /// A constant (f64 bits).
    Const(u64),
    /// `a + b`.
    Add(ValueId, ValueId),
    /// `a − b`.
    Sub(ValueId, ValueId),
    /// `−a`.
    Neg(ValueId),
    /// `a · b`.
    Mul(ValueId, ValueId),
    /// `a / b`.
    Div(ValueId, ValueId),
    /// `1 / a`.
    Recip(ValueId),
    /// `sqrt(a)`.
    Sqrt(ValueId),
    /// `sin(a)`.
    Sin(ValueId),
    /// `cos(a)`.
    Cos(ValueId),
    /// `atan2(y, x)`.
    Atan2(ValueId, ValueId),
}

/// Operation counts of a lowered function.
#[derive(Clone, Copy, Default, Debug, PartialEq, Eq)]
pub struct Counts {
    /// Additions, subtractions and negations.
    pub add: usize,
    /// Multiplications.
    pub mul: usize,
    /// Divisions and reciprocals.
    pub div: usize,
    /// Square roots.
    pub sqrt: usize,
    /// sin, cos (a sin/cos pair of one angle counts once) and atan2.
    pub trig: usize,
}

impl Counts {
    /// The headings of [`Counts::columns`], for the tables that print them.
    pub const COLUMNS: [&'static str; 6] = ["add", "mul", "div", "sqrt", "trig", "ops"];

    /// Total arithmetic operations.
    pub fn total(&self) -> usize {
        self.add + self.mul + self.div + self.sqrt + self.trig
    }

    /// The counts in table order: add, mul, div, sqrt, trig and their total.
    pub fn columns(&self) -> [usize; 6] {
        [self.add, self.mul, self.div, self.sqrt, self.trig, self.total()]
    }
}

/// A lowered function: operations in dependency order and the output slots.
#[derive(Clone, Debug, Default)]
pub struct Lowered {
    /// The operations; operands always precede their users.
    pub ops: Vec<Op>,
    /// One lowered value per output of the function.
    pub outputs: Vec<ValueId>,
    /// One lowered value per in-line guard of the function (`Function::guards` order).
    pub guards: Vec<ValueId>,
}

struct Lower<'a> {
    g: &'a Graph,
    inputs: &'a std::collections::BTreeMap<crate::expr::SymId, Input>,
    ops: Vec<Op>,
    index: HashMap<Op, ValueId>,
    of: HashMap<ExprId, ValueId>,
    divisor_uses: HashMap<ExprId, usize>,
}

impl Lower<'_> {
    fn op(&mut self, op: Op) -> ValueId {
        let op = match op {
            Op::Add(a, b) if a > b => Op::Add(b, a),
            Op::Mul(a, b) if a > b => Op::Mul(b, a),
            o => o,
        };
        if let Some(&l) = self.index.get(&op) {
            return l;
        }
        let l = self.ops.len() as ValueId;
        self.ops.push(op);
        self.index.insert(op, l);
        l
    }

    fn konst(&mut self, x: f64) -> ValueId {
        self.op(Op::Const(bits(x)))
    }

    fn pow(&mut self, x: ValueId, e: u32) -> ValueId {
        match e {
            1 => x,
            _ if e & 1 == 0 => {
                let h = self.pow(x, e / 2);
                self.op(Op::Mul(h, h))
            }
            _ => {
                let h = self.pow(x, e - 1);
                self.op(Op::Mul(h, x))
            }
        }
    }

    fn node(&mut self, x: ExprId) -> ValueId {
        let g = self.g;
        match g.node(x) {
            Node::Sym(s) => {
                let i = *self
                    .inputs
                    .get(s)
                    .unwrap_or_else(|| panic!("generator bug: symbol {} is not an input", g.sym_name(*s)));
                self.op(Op::Input(i))
            }
            Node::Const(b) => self.op(Op::Const(*b)),
            Node::Add { constant, terms } => {
                // Positive terms first so that the fold starts without a negation.
                let mut order: Vec<(ExprId, f64)> = terms.iter().map(|&(t, k)| (t, val(k))).collect();
                order.sort_by_key(|&(t, k)| (k < 0.0, t));
                let mut acc: Option<ValueId> = None;
                for (t, k) in order {
                    let tv = self.of[&t];
                    let mag = if k.abs() == 1.0 {
                        tv
                    } else {
                        let c = self.konst(k.abs());
                        self.op(Op::Mul(c, tv))
                    };
                    acc = Some(match (acc, k < 0.0) {
                        (None, false) => mag,
                        (None, true) => self.op(Op::Neg(mag)),
                        (Some(a), false) => self.op(Op::Add(a, mag)),
                        (Some(a), true) => self.op(Op::Sub(a, mag)),
                    });
                }
                let acc = acc.expect("a sum has terms");
                let c = val(*constant);
                if c > 0.0 {
                    let k = self.konst(c);
                    self.op(Op::Add(acc, k))
                } else if c < 0.0 {
                    let k = self.konst(-c);
                    self.op(Op::Sub(acc, k))
                } else {
                    acc
                }
            }
            Node::Mul(fs) => {
                let mut acc: Option<ValueId> = None;
                for &(f, e) in fs {
                    let fv = self.of[&f];
                    let p = self.pow(fv, e);
                    acc = Some(match acc {
                        None => p,
                        Some(a) => self.op(Op::Mul(a, p)),
                    });
                }
                acc.expect("a product has factors")
            }
            Node::Div(u, v) => {
                let (uv, vv) = (self.of[u], self.of[v]);
                let one = g.as_const(*u) == Some(1.0);
                if one {
                    self.op(Op::Recip(vv))
                } else if self.divisor_uses[v] >= 2 {
                    let r = self.op(Op::Recip(vv));
                    self.op(Op::Mul(uv, r))
                } else {
                    self.op(Op::Div(uv, vv))
                }
            }
            Node::Sqrt(a) => {
                let a = self.of[a];
                self.op(Op::Sqrt(a))
            }
            Node::Sin(a) => {
                let a = self.of[a];
                self.op(Op::Sin(a))
            }
            Node::Cos(a) => {
                let a = self.of[a];
                self.op(Op::Cos(a))
            }
            Node::Atan2(y, x) => {
                let (y, x) = (self.of[y], self.of[x]);
                self.op(Op::Atan2(y, x))
            }
        }
    }
}

/// Lowers function `f` of `model`.
pub fn lower(model: &Model, f: &Function) -> Lowered {
    let roots: Vec<ExprId> = f
        .outputs
        .iter()
        .map(|o| o.expr)
        .chain(f.guards.iter().map(|g| g.expr))
        .collect();
    let live = model.g.reachable(&roots);
    let mut divisor_uses = HashMap::new();
    for &x in &live {
        if let Node::Div(_, v) = model.g.node(x) {
            *divisor_uses.entry(*v).or_insert(0) += 1;
        }
    }
    let mut lw = Lower {
        g: &model.g,
        inputs: &model.inputs,
        ops: vec![],
        index: HashMap::new(),
        of: HashMap::new(),
        divisor_uses,
    };
    for x in live {
        let l = lw.node(x);
        lw.of.insert(x, l);
    }
    let mut outputs: Vec<ValueId> = roots.iter().map(|r| lw.of[r]).collect();
    let guards = outputs.split_off(f.outputs.len());
    prune(Lowered {
        ops: lw.ops,
        outputs,
        guards,
    })
}

fn operands(op: &Op) -> Vec<ValueId> {
    match *op {
        Op::Input(_) | Op::Const(_) => vec![],
        Op::Add(a, b) | Op::Sub(a, b) | Op::Mul(a, b) | Op::Div(a, b) | Op::Atan2(a, b) => vec![a, b],
        Op::Neg(a) | Op::Recip(a) | Op::Sqrt(a) | Op::Sin(a) | Op::Cos(a) => vec![a],
    }
}

/// Removes operations no output depends on, renumbering the rest in order.
fn prune(lw: Lowered) -> Lowered {
    let mut live = vec![false; lw.ops.len()];
    for &o in lw.outputs.iter().chain(&lw.guards) {
        live[o as usize] = true;
    }
    for i in (0..lw.ops.len()).rev() {
        if live[i] {
            for a in operands(&lw.ops[i]) {
                live[a as usize] = true;
            }
        }
    }
    let mut map = vec![u32::MAX; lw.ops.len()];
    let mut ops = Vec::new();
    for (i, op) in lw.ops.iter().enumerate() {
        if !live[i] {
            continue;
        }
        let m = |a: ValueId| map[a as usize];
        let new = match *op {
            Op::Add(a, b) => Op::Add(m(a), m(b)),
            Op::Sub(a, b) => Op::Sub(m(a), m(b)),
            Op::Mul(a, b) => Op::Mul(m(a), m(b)),
            Op::Div(a, b) => Op::Div(m(a), m(b)),
            Op::Atan2(a, b) => Op::Atan2(m(a), m(b)),
            Op::Neg(a) => Op::Neg(m(a)),
            Op::Recip(a) => Op::Recip(m(a)),
            Op::Sqrt(a) => Op::Sqrt(m(a)),
            Op::Sin(a) => Op::Sin(m(a)),
            Op::Cos(a) => Op::Cos(m(a)),
            o => o,
        };
        map[i] = ops.len() as ValueId;
        ops.push(new);
    }
    let outputs = lw.outputs.iter().map(|&o| map[o as usize]).collect();
    let guards = lw.guards.iter().map(|&o| map[o as usize]).collect();
    Lowered { ops, outputs, guards }
}

/// One step of an emitted body: compute an operation, or test a guard.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Step {
    /// Compute the value of this id (its `let` or C declaration).
    Op(ValueId),
    /// Guard `k` of `Lowered::guards` (`Function::guards` order).
    Guard(usize),
}

impl Lowered {
    /// For each angle whose sine and cosine are both computed, the ids of the two operations
    /// (sin, cos). Both emitters declare the pair together at the first of the two ids (Rust's
    /// `sin_cos`, and in C two calls the compiler fuses into one `sincos`).
    pub fn sin_cos_pairs(&self) -> std::collections::HashMap<ValueId, (ValueId, ValueId)> {
        let (mut sin_of, mut cos_of) = (std::collections::HashMap::new(), std::collections::HashMap::new());
        for (i, op) in self.ops.iter().enumerate() {
            match op {
                Op::Sin(a) => {
                    sin_of.insert(*a, i as ValueId);
                }
                Op::Cos(a) => {
                    cos_of.insert(*a, i as ValueId);
                }
                _ => {}
            }
        }
        sin_of
            .into_iter()
            .filter_map(|(a, ts)| cos_of.get(&a).map(|&tc| (a, (ts, tc))))
            .collect()
    }

    /// The emission order both emitters (Rust and C) follow, so that their guards sit in the same
    /// places: the operations in id order, and guard k right after the operation that computes
    /// its value and after guard k − 1 (so the first failing guard in list order is the one
    /// reported), before anything divides by it.
    pub fn schedule(&self) -> Vec<Step> {
        let mut steps = Vec::with_capacity(self.ops.len() + self.guards.len());
        let mut next = 0;
        for i in 0..self.ops.len() as ValueId {
            steps.push(Step::Op(i));
            while next < self.guards.len() && self.guards[next] <= i {
                steps.push(Step::Guard(next));
                next += 1;
            }
        }
        steps.extend((next..self.guards.len()).map(Step::Guard));
        steps
    }

    /// Operation counts (a sin and a cos of the same angle count as one sin_cos).
    pub fn counts(&self) -> Counts {
        let mut c = Counts::default();
        let mut sin_of = std::collections::HashSet::new();
        for op in &self.ops {
            if let Op::Sin(a) = op {
                sin_of.insert(*a);
            }
        }
        for op in &self.ops {
            match op {
                Op::Input(_) | Op::Const(_) => {}
                Op::Add(..) | Op::Sub(..) | Op::Neg(_) => c.add += 1,
                Op::Mul(..) => c.mul += 1,
                Op::Div(..) | Op::Recip(_) => c.div += 1,
                Op::Sqrt(_) => c.sqrt += 1,
                Op::Sin(_) | Op::Atan2(..) => c.trig += 1,
                Op::Cos(a) => {
                    if !sin_of.contains(a) {
                        c.trig += 1
                    }
                }
            }
        }
        c
    }

    /// Number of `let`s the emitter writes (operations other than constants).
    pub fn lets(&self) -> usize {
        self.ops.iter().filter(|o| !matches!(o, Op::Const(_))).count()
    }
}

/// Size of the expression trees of `roots` without any sharing (as f64: it can be huge).
pub fn tree_size(g: &Graph, roots: &[ExprId]) -> f64 {
    let live = g.reachable(roots);
    let mut size: HashMap<ExprId, f64> = HashMap::new();
    for x in live {
        let s = 1.0 + g.node(x).children().iter().map(|c| size[c]).sum::<f64>();
        size.insert(x, s);
    }
    roots.iter().map(|r| size[r]).sum()
}
