//! Hash-consed expression DAG: an arena of [`Node`]s addressed by [`ExprId`], children before
//! parents, one id per distinct canonical node, and the smart constructors that keep it simplified.
//!
//! Canonical forms (what makes two equal subexpressions one node):
//! - `Add { constant, terms }` is `constant + Σ coef·term`: terms sorted by id, coefficients
//!   nonzero, no term is a constant, sums added to sums are flattened and like terms collected.
//!   A single scaled term `c·x` is an `Add` with one term and constant 0; a constant times a
//!   sum is such a scaled term (not distributed, so the sum stays one shared node).
//! - `Mul(factors)` is `Π base^exp` with integer exponents ≥ 1 (so `Pow(x, k)` is a one-factor
//!   `Mul`): factors sorted by id, no constant, sum-with-coefficient or product among them
//!   (products are flattened, repeated factors merged into powers, `sqrt(u)^2 = u`).
//!   Constant factors are pulled out into the coefficient of an enclosing `Add`.
//! - `Div(u, v)` is atomic (not flattened into products), so that the time derivative can reuse
//!   it: `(u/v)' = (u' − (u/v)·v')/v` stays linear in size.
//! - Constants are folded everywhere; `-0.0` is stored as `0.0`.
//!
//! Determinism: the `HashMap` is used only to look nodes up, never iterated; ids are handed out in
//! construction order, and everything that is emitted is ordered by id.

use std::collections::{BTreeMap, HashMap};

/// Index of a node in the arena. Children always have smaller ids than their parents.
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct ExprId(pub u32);

/// Index of a symbol (an input of the generated functions).
#[derive(Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Debug)]
pub struct SymId(pub u32);

/// A node of the DAG. Floating-point values are stored as bits so that nodes can be hashed.
#[derive(Clone, PartialEq, Eq, Hash, Debug)]
pub enum Node {
    /// An input symbol.
    Sym(SymId),
    /// A constant (f64 bits; never NaN, never -0.0).
    Const(u64),
    /// `constant + Σ coef·term`.
    Add { constant: u64, terms: Vec<(ExprId, u64)> },
    /// `Π base^exp`, exponents ≥ 1.
    Mul(Vec<(ExprId, u32)>),
    /// `u / v`.
    Div(ExprId, ExprId),
    /// Square root.
    Sqrt(ExprId),
    /// Sine.
    Sin(ExprId),
    /// Cosine.
    Cos(ExprId),
    /// `atan2(y, x)`.
    Atan2(ExprId, ExprId),
}

/// Bits of an f64, with -0.0 mapped to 0.0.
pub fn bits(x: f64) -> u64 {
    if x == 0.0 {
        0.0f64.to_bits()
    } else {
        x.to_bits()
    }
}

/// The f64 stored in `b`.
pub fn val(b: u64) -> f64 {
    f64::from_bits(b)
}

impl Node {
    /// The children of this node, in order.
    pub fn children(&self) -> Vec<ExprId> {
        match self {
            Node::Sym(_) | Node::Const(_) => vec![],
            Node::Add { terms, .. } => terms.iter().map(|t| t.0).collect(),
            Node::Mul(f) => f.iter().map(|t| t.0).collect(),
            Node::Div(a, b) | Node::Atan2(a, b) => vec![*a, *b],
            Node::Sqrt(a) | Node::Sin(a) | Node::Cos(a) => vec![*a],
        }
    }
}

/// The arena, its hash-consing index and the symbol table.
#[derive(Default, Clone)]
pub struct Graph {
    nodes: Vec<Node>,
    index: HashMap<Node, ExprId>,
    sym_names: Vec<String>,
    sym_index: BTreeMap<String, SymId>,
}

/// Relative size under which a collected coefficient counts as an exact cancellation
/// (coefficients are ratios of small integers, computed in f64).
const CANCEL_REL: f64 = 8.0 * f64::EPSILON;

impl Graph {
    /// An empty graph.
    pub fn new() -> Self {
        Self::default()
    }

    /// Number of nodes in the arena (live or not).
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// True when the arena is empty.
    pub fn is_empty(&self) -> bool {
        self.nodes.is_empty()
    }

    /// The node with id `id`.
    pub fn node(&self, id: ExprId) -> &Node {
        &self.nodes[id.0 as usize]
    }

    /// Name of symbol `s`.
    pub fn sym_name(&self, s: SymId) -> &str {
        &self.sym_names[s.0 as usize]
    }

    /// Number of symbols declared.
    pub fn num_syms(&self) -> usize {
        self.sym_names.len()
    }

    /// The symbol called `name`, if declared.
    pub fn lookup_sym(&self, name: &str) -> Option<SymId> {
        self.sym_index.get(name).copied()
    }

    fn intern(&mut self, node: Node) -> ExprId {
        if let Some(&id) = self.index.get(&node) {
            return id;
        }
        let id = ExprId(u32::try_from(self.nodes.len()).expect("expression arena overflow"));
        self.nodes.push(node.clone());
        self.index.insert(node, id);
        id
    }

    /// The expression for symbol `name` (declared on first use).
    pub fn sym(&mut self, name: &str) -> ExprId {
        let s = match self.sym_index.get(name) {
            Some(&s) => s,
            None => {
                let s = SymId(self.sym_names.len() as u32);
                self.sym_names.push(name.to_string());
                self.sym_index.insert(name.to_string(), s);
                s
            }
        };
        self.intern(Node::Sym(s))
    }

    /// The symbol id of an expression that is a symbol.
    pub fn as_sym(&self, e: ExprId) -> Option<SymId> {
        match self.node(e) {
            Node::Sym(s) => Some(*s),
            _ => None,
        }
    }

    /// A constant. NaN is a generator bug.
    pub fn num(&mut self, x: f64) -> ExprId {
        assert!(!x.is_nan(), "constant folding produced NaN");
        self.intern(Node::Const(bits(x)))
    }

    /// The constant value of `e`, if it is a constant.
    pub fn as_const(&self, e: ExprId) -> Option<f64> {
        match self.node(e) {
            Node::Const(b) => Some(val(*b)),
            _ => None,
        }
    }

    /// `Σ coef·x` over `items`, flattened and collected.
    pub fn lin(&mut self, items: &[(ExprId, f64)]) -> ExprId {
        self.lin_const(0.0, items)
    }

    /// `constant + Σ coef·x` over `items`, flattened and collected.
    fn lin_const(&mut self, constant: f64, items: &[(ExprId, f64)]) -> ExprId {
        // c·(a + b) alone stays a scaled sum (one multiplication, and the sum stays shared)
        // instead of being distributed into c·a + c·b; inside a larger sum it is a term.
        if let [(x, s)] = *items {
            if constant == 0.0 && s != 0.0 && s.abs() != 1.0 {
                if let Node::Add { constant: k, terms } = self.node(x) {
                    if terms.len() + usize::from(val(*k) != 0.0) >= 2 {
                        return self.intern(Node::Add {
                            constant: bits(0.0),
                            terms: vec![(x, bits(s))],
                        });
                    }
                }
            }
        }
        let mut c = constant;
        let mut acc: BTreeMap<ExprId, (f64, f64)> = BTreeMap::new();
        let push = |acc: &mut BTreeMap<ExprId, (f64, f64)>, t: ExprId, k: f64| {
            let e = acc.entry(t).or_insert((0.0, 0.0));
            e.0 += k;
            e.1 = e.1.max(k.abs());
        };
        for &(x, s) in items {
            if s == 0.0 {
                continue;
            }
            match self.node(x) {
                Node::Const(b) => c += s * val(*b),
                Node::Add { constant, terms } => {
                    c += s * val(*constant);
                    for &(t, k) in terms {
                        push(&mut acc, t, s * val(k));
                    }
                }
                _ => push(&mut acc, x, s),
            }
        }
        let terms: Vec<(ExprId, u64)> = acc
            .into_iter()
            .filter(|(_, (k, m))| k.abs() > CANCEL_REL * m)
            .map(|(t, (k, _))| (t, bits(k)))
            .collect();
        if terms.is_empty() {
            return self.num(c);
        }
        if c == 0.0 && terms.len() == 1 && val(terms[0].1) == 1.0 {
            return terms[0].0;
        }
        self.intern(Node::Add {
            constant: bits(c),
            terms,
        })
    }

    /// `a + b`.
    pub fn add(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.lin(&[(a, 1.0), (b, 1.0)])
    }

    /// `a − b`.
    pub fn sub(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.lin(&[(a, 1.0), (b, -1.0)])
    }

    /// `−a`.
    pub fn neg(&mut self, a: ExprId) -> ExprId {
        self.lin(&[(a, -1.0)])
    }

    /// `c·a`.
    pub fn scale(&mut self, a: ExprId, c: f64) -> ExprId {
        self.lin(&[(a, c)])
    }

    /// `Σ items`.
    pub fn sum(&mut self, items: &[ExprId]) -> ExprId {
        let v: Vec<(ExprId, f64)> = items.iter().map(|&x| (x, 1.0)).collect();
        self.lin(&v)
    }

    /// `(coefficient, rest)` with `e = coefficient·rest` and `rest` not a scaled term.
    fn split_coef(&self, e: ExprId) -> (f64, Option<ExprId>) {
        match self.node(e) {
            Node::Const(b) => (val(*b), None),
            Node::Add { constant, terms } if val(*constant) == 0.0 && terms.len() == 1 => {
                (val(terms[0].1), Some(terms[0].0))
            }
            _ => (1.0, Some(e)),
        }
    }

    fn mul_acc(&self, x: ExprId, e: u32, coef: &mut f64, acc: &mut BTreeMap<ExprId, u32>) {
        match self.node(x) {
            Node::Const(b) => *coef *= val(*b).powi(e as i32),
            Node::Add { constant, terms } if val(*constant) == 0.0 && terms.len() == 1 => {
                *coef *= val(terms[0].1).powi(e as i32);
                self.mul_acc(terms[0].0, e, coef, acc);
            }
            Node::Mul(fs) => {
                for &(f, fe) in fs {
                    self.mul_acc(f, fe * e, coef, acc);
                }
            }
            _ => *acc.entry(x).or_insert(0) += e,
        }
    }

    /// `Π base^exp` over `items` (exponents ≥ 1), flattened, with constants folded out.
    pub fn mul_pow(&mut self, items: &[(ExprId, u32)]) -> ExprId {
        let mut coef = 1.0;
        let mut acc = BTreeMap::new();
        for &(x, e) in items {
            if e > 0 {
                self.mul_acc(x, e, &mut coef, &mut acc);
            }
        }
        if coef == 0.0 {
            return self.num(0.0);
        }
        // sqrt(u)^(2q + r) = u^q · sqrt(u)^r.
        loop {
            let hit = acc.iter().find_map(|(&f, &e)| match self.node(f) {
                Node::Sqrt(u) if e >= 2 => Some((f, *u, e)),
                _ => None,
            });
            let Some((f, u, e)) = hit else { break };
            if e & 1 == 0 {
                acc.remove(&f);
            } else {
                acc.insert(f, 1);
            }
            self.mul_acc(u, e / 2, &mut coef, &mut acc);
        }
        let factors: Vec<(ExprId, u32)> = acc.into_iter().collect();
        let mono = match factors.as_slice() {
            [] => return self.num(coef),
            [(f, 1)] => *f,
            _ => self.intern(Node::Mul(factors)),
        };
        self.scale(mono, coef)
    }

    /// `a·b`.
    pub fn mul(&mut self, a: ExprId, b: ExprId) -> ExprId {
        self.mul_pow(&[(a, 1), (b, 1)])
    }

    /// `Π items`.
    pub fn product(&mut self, items: &[ExprId]) -> ExprId {
        let v: Vec<(ExprId, u32)> = items.iter().map(|&x| (x, 1)).collect();
        self.mul_pow(&v)
    }

    /// `a^k`, k ≥ 0.
    pub fn powi(&mut self, a: ExprId, k: u32) -> ExprId {
        if k == 0 {
            return self.num(1.0);
        }
        self.mul_pow(&[(a, k)])
    }

    /// `a / b`. Constant denominators become coefficients; coefficients of `a` are pulled out.
    pub fn div(&mut self, a: ExprId, b: ExprId) -> ExprId {
        let (ka, ra) = self.split_coef(a);
        if ka == 0.0 {
            return self.num(0.0);
        }
        let (kb, rb) = self.split_coef(b);
        let Some(rb) = rb else {
            return self.scale(a, 1.0 / kb);
        };
        let k = ka / kb;
        let Some(ra) = ra else {
            let one = self.num(1.0);
            let q = self.intern(Node::Div(one, rb));
            return self.scale(q, k);
        };
        if ra == rb {
            return self.num(k);
        }
        let q = self.intern(Node::Div(ra, rb));
        self.scale(q, k)
    }

    /// `sqrt(a)`.
    pub fn sqrt(&mut self, a: ExprId) -> ExprId {
        if let Some(c) = self.as_const(a) {
            return self.num(c.sqrt());
        }
        self.intern(Node::Sqrt(a))
    }

    /// `sin(a)`.
    pub fn sin(&mut self, a: ExprId) -> ExprId {
        if let Some(c) = self.as_const(a) {
            return self.num(c.sin());
        }
        self.intern(Node::Sin(a))
    }

    /// `cos(a)`.
    pub fn cos(&mut self, a: ExprId) -> ExprId {
        if let Some(c) = self.as_const(a) {
            return self.num(c.cos());
        }
        self.intern(Node::Cos(a))
    }

    /// `atan2(y, x)`.
    pub fn atan2(&mut self, y: ExprId, x: ExprId) -> ExprId {
        if let (Some(a), Some(b)) = (self.as_const(y), self.as_const(x)) {
            return self.num(a.atan2(b));
        }
        self.intern(Node::Atan2(y, x))
    }

    /// Rebuilds `node` with its children replaced through `map`, using the smart constructors.
    pub fn rebuild(&mut self, node: &Node, map: &dyn Fn(ExprId) -> ExprId) -> ExprId {
        match node {
            Node::Sym(_) | Node::Const(_) => self.intern(node.clone()),
            Node::Add { constant, terms } => {
                let v: Vec<(ExprId, f64)> = terms.iter().map(|&(t, k)| (map(t), val(k))).collect();
                self.lin_const(val(*constant), &v)
            }
            Node::Mul(fs) => {
                let v: Vec<(ExprId, u32)> = fs.iter().map(|&(f, e)| (map(f), e)).collect();
                self.mul_pow(&v)
            }
            Node::Div(a, b) => self.div(map(*a), map(*b)),
            Node::Sqrt(a) => self.sqrt(map(*a)),
            Node::Sin(a) => self.sin(map(*a)),
            Node::Cos(a) => self.cos(map(*a)),
            Node::Atan2(a, b) => self.atan2(map(*a), map(*b)),
        }
    }

    /// All nodes reachable from `roots`, in increasing id order (children first).
    pub fn reachable(&self, roots: &[ExprId]) -> Vec<ExprId> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<ExprId> = roots.to_vec();
        while let Some(x) = stack.pop() {
            if std::mem::replace(&mut seen[x.0 as usize], true) {
                continue;
            }
            stack.extend(self.node(x).children());
        }
        seen.iter()
            .enumerate()
            .filter(|(_, &s)| s)
            .map(|(i, _)| ExprId(i as u32))
            .collect()
    }
}
