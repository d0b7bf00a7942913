//! Pairing of a lowered program's two axes into two-lane values, for the C backend: the flat map
//! computes almost everything twice, once along x and once along y, in the same shape. This pass
//! finds those isomorphic pairs of operations (an SLP pass over straight-line code, seeded from
//! the input pairs `cx[k]`, `cy[k]`) so that `emit_c` can write each pair as one operation on a
//! two-lane value. Each lane keeps its own operation on its own operands, so the results are the
//! scalar program's, bit for bit; only the order in which independent operations run changes
//! ([`Paired::schedule`]).

use std::cmp::Reverse;
use std::collections::{BinaryHeap, HashMap};

use crate::lower::{Lowered, Op, ValueId};
use crate::model::Input;

/// Id of a two-lane value in [`Paired::vectors`].
pub type VectorId = u32;

/// How a two-lane value is made.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum Make {
    /// From two scalars (an input pair, or values computed apart).
    Pack,
    /// Lane-wise operation `op` of the two lanes (both lanes are computed here, nowhere else).
    Lanes,
}

/// A two-lane value: lane 0 holds the scalar `x`, lane 1 the scalar `y`.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub struct Vector {
    /// The scalar in lane 0.
    pub x: ValueId,
    /// The scalar in lane 1.
    pub y: ValueId,
    /// How it is made.
    pub make: Make,
    /// For [`Make::Lanes`]: the operand vectors, in the order of `x`'s operation (the lane-1
    /// operation's operands are the same vectors' lane 1: commutative operations may have been
    /// swapped to match, which changes no bit).
    pub args: [VectorId; 2],
}

/// One step of the paired body.
#[derive(Clone, Copy, PartialEq, Eq, Debug)]
pub enum PairedStep {
    /// A scalar operation, as in [`crate::lower::Step::Op`].
    Scalar(ValueId),
    /// A two-lane operation ([`Make::Lanes`]); its [`Make::Pack`] operands are made on first use.
    Lanes(VectorId),
    /// Guard `k`, as in [`crate::lower::Step::Guard`].
    Guard(usize),
}

/// The pairing of one lowered function.
#[derive(Clone, Debug, Default)]
pub struct Paired {
    /// Every two-lane value.
    pub vectors: Vec<Vector>,
    /// For each operation, the [`Make::Lanes`] vector that computes it (with its lane), if any.
    pub home: Vec<Option<(VectorId, usize)>>,
}

fn arity(op: &Op) -> usize {
    match op {
        Op::Add(..) | Op::Sub(..) | Op::Mul(..) | Op::Div(..) => 2,
        Op::Neg(_) | Op::Recip(_) => 1,
        _ => 0,
    }
}

fn args(op: &Op) -> [ValueId; 2] {
    match *op {
        Op::Add(a, b) | Op::Sub(a, b) | Op::Mul(a, b) | Op::Div(a, b) | Op::Atan2(a, b) => [a, b],
        Op::Neg(a) | Op::Recip(a) | Op::Sqrt(a) | Op::Sin(a) | Op::Cos(a) => [a, a],
        Op::Input(_) | Op::Const(_) => [0, 0],
    }
}

fn operands(op: &Op) -> &'static [usize] {
    match op {
        Op::Add(..) | Op::Sub(..) | Op::Mul(..) | Op::Div(..) | Op::Atan2(..) => &[0, 1],
        Op::Neg(_) | Op::Recip(_) | Op::Sqrt(_) | Op::Sin(_) | Op::Cos(_) => &[0],
        Op::Input(_) | Op::Const(_) => &[],
    }
}

/// The operand pairs (lane 0, lane 1) of a candidate pairing, one per operand.
type OperandPairs = [(ValueId, ValueId); 2];

fn same_kind(a: &Op, b: &Op) -> bool {
    std::mem::discriminant(a) == std::mem::discriminant(b)
}

struct Builder<'a> {
    ops: &'a [Op],
    users: Vec<Vec<ValueId>>,
    p: Paired,
    of: HashMap<(ValueId, ValueId), VectorId>,
    by_x: HashMap<ValueId, Vec<VectorId>>,
    /// DFS scratch: the stamp of the last search that visited each node.
    seen: Vec<u32>,
    stamp: u32,
}

impl Builder<'_> {
    fn is_const(&self, v: ValueId) -> bool {
        matches!(self.ops[v as usize], Op::Const(_))
    }

    fn add(&mut self, x: ValueId, y: ValueId, make: Make, args: [VectorId; 2]) -> VectorId {
        let id = self.p.vectors.len() as VectorId;
        self.p.vectors.push(Vector { x, y, make, args });
        self.of.insert((x, y), id);
        self.by_x.entry(x).or_default().push(id);
        id
    }

    /// The cost of taking `(x, y)` as an operand pair: 0 for a vector that exists, a splat of one
    /// value or two constants; 1 for an existing vector's lanes swapped (one shuffle: the cross
    /// products a_x b_y and a_y b_x) or a value offset from an existing pair by a term only one
    /// lane has (the y axis's `cy[2] + g0`); 2 for any other two scalars.
    fn cost(&self, x: ValueId, y: ValueId) -> u32 {
        if x == y || self.of.contains_key(&(x, y)) || (self.is_const(x) && self.is_const(y)) {
            return 0;
        }
        if self.of.contains_key(&(y, x)) {
            return 1;
        }
        let shifted = |a: ValueId, b: ValueId| match self.ops[b as usize] {
            Op::Add(s, t) | Op::Sub(s, t) => self.of.contains_key(&(a, s)) || self.of.contains_key(&(a, t)),
            _ => false,
        };
        if shifted(x, y) || shifted(y, x) {
            1
        } else {
            2
        }
    }

    /// The operand pairs of pairing `u` (lane 0) with `v` (lane 1) and their cost, or `None` when
    /// no operand pair is an existing vector of two different values.
    fn fit(&self, u: ValueId, v: ValueId) -> Option<(u32, OperandPairs)> {
        let (ou, ov) = (&self.ops[u as usize], &self.ops[v as usize]);
        let (a, b) = (args(ou), args(ov));
        let mut orders = vec![[(a[0], b[0]), (a[1], b[1])]];
        if arity(ou) == 2 && matches!(ou, Op::Add(..) | Op::Mul(..)) {
            orders.push([(a[0], b[1]), (a[1], b[0])]);
        }
        let k = arity(ou);
        orders
            .into_iter()
            .filter(|pairs| pairs[..k].iter().any(|&(x, y)| x != y && self.of.contains_key(&(x, y))))
            .map(|pairs| (pairs[..k].iter().map(|&(x, y)| self.cost(x, y)).sum(), pairs))
            .min_by_key(|c| c.0)
    }

    /// The node that schedules value `i`: the lower lane of its vector, or itself.
    fn node(&self, i: ValueId) -> ValueId {
        match self.p.home[i as usize] {
            Some((w, _)) => {
                let v = self.p.vectors[w as usize];
                v.x.min(v.y)
            }
            None => i,
        }
    }

    fn members(&self, node: ValueId) -> [ValueId; 2] {
        match self.p.home[node as usize] {
            Some((w, _)) => {
                let v = self.p.vectors[w as usize];
                [v.x, v.y]
            }
            None => [node, node],
        }
    }

    /// Whether node `to` is reachable from node `from` through operands.
    fn reaches(&mut self, from: ValueId, to: ValueId) -> bool {
        self.stamp += 1;
        let mut stack = vec![from];
        while let Some(nd) = stack.pop() {
            if nd == to {
                return true;
            }
            if self.seen[nd as usize] == self.stamp {
                continue;
            }
            self.seen[nd as usize] = self.stamp;
            for m in self.members(nd) {
                let op = self.ops[m as usize];
                for &j in operands(&op) {
                    let a = args(&op)[j];
                    if !self.is_const(a) {
                        stack.push(self.node(a));
                    }
                }
            }
        }
        false
    }

    /// Whether pairing `u` with `v` keeps the node graph acyclic (neither depends on the other).
    fn acyclic(&mut self, u: ValueId, v: ValueId) -> bool {
        let (nu, nv) = (self.node(u), self.node(v));
        let deps = |b: &mut Self, n: ValueId| -> Vec<ValueId> {
            let mut d = Vec::new();
            for m in b.members(n) {
                let op = b.ops[m as usize];
                for &j in operands(&op) {
                    let a = args(&op)[j];
                    if !b.is_const(a) {
                        d.push(b.node(a));
                    }
                }
            }
            d
        };
        for (from, to) in [(nu, nv), (nv, nu)] {
            for d in deps(self, from) {
                if self.reaches(d, to) {
                    return false;
                }
            }
        }
        true
    }

    /// Pairs `u` (lane 0) with the cheapest fitting operation, if any; whether it did.
    fn pair(&mut self, u: ValueId) -> bool {
        let ou = self.ops[u as usize];
        let k = arity(&ou);
        let mut cands: Vec<ValueId> = Vec::new();
        for &j in operands(&ou) {
            let p = args(&ou)[j];
            for &w in self.by_x.get(&p).map(|v| &v[..]).unwrap_or(&[]) {
                let q = self.p.vectors[w as usize].y;
                for &v in &self.users[q as usize] {
                    if v != u && self.p.home[v as usize].is_none() && same_kind(&ou, &self.ops[v as usize]) {
                        cands.push(v);
                    }
                }
            }
        }
        cands.sort_unstable();
        cands.dedup();
        let mut scored: Vec<(u32, ValueId, OperandPairs)> = cands
            .into_iter()
            .filter_map(|v| self.fit(u, v).map(|(c, pairs)| (c, v, pairs)))
            .filter(|c| c.0 < 2)
            .collect();
        scored.sort_by_key(|c| (c.0, c.1));
        for (_, v, pairs) in scored {
            if !self.acyclic(u, v) {
                continue;
            }
            let mut a = [0; 2];
            for (slot, &(x, y)) in a.iter_mut().zip(&pairs[..k]) {
                *slot = match self.of.get(&(x, y)) {
                    Some(&w) => w,
                    None => self.add(x, y, Make::Pack, [0, 0]),
                };
            }
            if k == 1 {
                a[1] = a[0];
            }
            let w = match self.of.get(&(u, v)) {
                // Made as a pack operand earlier: it becomes the operation that computes it.
                Some(&w) => {
                    self.p.vectors[w as usize].make = Make::Lanes;
                    self.p.vectors[w as usize].args = a;
                    w
                }
                None => self.add(u, v, Make::Lanes, a),
            };
            self.p.home[u as usize] = Some((w, 0));
            self.p.home[v as usize] = Some((w, 1));
            return true;
        }
        false
    }
}

impl Paired {
    /// Pairs the operations of `lw`, seeded from the input pairs `seeds` (lane 0, lane 1).
    pub fn new(lw: &Lowered, seeds: &[(Input, Input)]) -> Paired {
        let ops = &lw.ops[..];
        let mut users = vec![Vec::new(); ops.len()];
        for (i, op) in ops.iter().enumerate() {
            for &j in operands(op) {
                users[args(op)[j] as usize].push(i as ValueId);
            }
        }
        let mut b = Builder {
            ops,
            users,
            p: Paired {
                vectors: Vec::new(),
                home: vec![None; ops.len()],
            },
            of: HashMap::new(),
            by_x: HashMap::new(),
            seen: vec![0; ops.len()],
            stamp: 0,
        };
        let input_of: HashMap<Input, ValueId> = ops
            .iter()
            .enumerate()
            .filter_map(|(i, op)| match op {
                Op::Input(inp) => Some((*inp, i as ValueId)),
                _ => None,
            })
            .collect();
        for (x, y) in seeds {
            if let (Some(&x), Some(&y)) = (input_of.get(x), input_of.get(y)) {
                b.add(x, y, Make::Pack, [0, 0]);
            }
        }
        // Until nothing changes: a pair found late (the y axis's `cy[2] + g0` is met after the x
        // axis's first products) is an operand pair for operations passed over before it.
        loop {
            let mut found = false;
            for u in 0..ops.len() as ValueId {
                if arity(&ops[u as usize]) > 0 && b.p.home[u as usize].is_none() {
                    found |= b.pair(u);
                }
            }
            if !found {
                break b.p;
            }
        }
    }

    /// The emission order: every scalar operation and every two-lane operation once, each after
    /// its operands (the lower id first among the ready ones, so the order stays close to
    /// [`Lowered::schedule`]'s), and guard k as soon as its value and guard k − 1 are computed,
    /// so that guards are tested in list order and the first failing one is reported, as in the
    /// scalar program.
    pub fn schedule(&self, lw: &Lowered) -> Vec<PairedStep> {
        let ops = &lw.ops;
        let node = |i: ValueId| -> ValueId {
            match self.home[i as usize] {
                Some((w, _)) => {
                    let v = self.vectors[w as usize];
                    v.x.min(v.y)
                }
                None => i,
            }
        };
        let members = |nd: ValueId| -> Vec<ValueId> {
            match self.home[nd as usize] {
                Some((w, _)) => vec![self.vectors[w as usize].x, self.vectors[w as usize].y],
                None => vec![nd],
            }
        };
        let is_node = |i: usize| !matches!(ops[i], Op::Const(_)) && node(i as ValueId) == i as ValueId;
        let mut pending = vec![0usize; ops.len()];
        let mut dependents: Vec<Vec<ValueId>> = vec![Vec::new(); ops.len()];
        for nd in (0..ops.len()).filter(|&i| is_node(i)) {
            let mut deps: Vec<ValueId> = members(nd as ValueId)
                .iter()
                .flat_map(|&m| {
                    let op = ops[m as usize];
                    operands(&op).iter().map(move |&j| args(&op)[j]).collect::<Vec<_>>()
                })
                .filter(|&a| !matches!(ops[a as usize], Op::Const(_)))
                .map(node)
                .filter(|&d| d != nd as ValueId)
                .collect();
            deps.sort_unstable();
            deps.dedup();
            pending[nd] = deps.len();
            for d in deps {
                dependents[d as usize].push(nd as ValueId);
            }
        }
        let mut ready: BinaryHeap<Reverse<ValueId>> = (0..ops.len())
            .filter(|&i| is_node(i) && pending[i] == 0)
            .map(|i| Reverse(i as ValueId))
            .collect();
        // Constants are no node: they are always there.
        let mut done: Vec<bool> = ops.iter().map(|op| matches!(op, Op::Const(_))).collect();
        let mut steps = Vec::with_capacity(ops.len() + lw.guards.len());
        let mut next = 0;
        while let Some(Reverse(nd)) = ready.pop() {
            steps.push(match self.home[nd as usize] {
                Some((w, _)) => PairedStep::Lanes(w),
                None => PairedStep::Scalar(nd),
            });
            for m in members(nd) {
                done[m as usize] = true;
            }
            while next < lw.guards.len() && done[lw.guards[next] as usize] {
                steps.push(PairedStep::Guard(next));
                next += 1;
            }
            for &d in &dependents[nd as usize] {
                pending[d as usize] -= 1;
                if pending[d as usize] == 0 {
                    ready.push(Reverse(d));
                }
            }
        }
        steps.extend((next..lw.guards.len()).map(PairedStep::Guard));
        steps
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{build, FnKind};

    fn flat_map(n: usize) -> (Lowered, Paired) {
        let m = build(n);
        let f = m
            .functions
            .iter()
            .find(|f| f.kind == FnKind::FlatMap)
            .expect("flat map");
        let lw = crate::lower::lower(&m, f);
        let seeds: Vec<(Input, Input)> = (0..2 * n + 3).map(|k| (Input::Cx(k), Input::Cy(k))).collect();
        let p = Paired::new(&lw, &seeds);
        (lw, p)
    }

    /// Each two-lane operation is one operation kind in both lanes, on its argument vectors'
    /// lanes (commutative ones possibly swapped), and its lanes are homed in it.
    #[test]
    fn lanes_compute_their_scalars() {
        for n in 1..=4 {
            let (lw, p) = flat_map(n);
            for (w, v) in p.vectors.iter().enumerate() {
                if v.make == Make::Pack {
                    continue;
                }
                assert_eq!(p.home[v.x as usize], Some((w as VectorId, 0)));
                assert_eq!(p.home[v.y as usize], Some((w as VectorId, 1)));
                let (ox, oy) = (lw.ops[v.x as usize], lw.ops[v.y as usize]);
                assert!(same_kind(&ox, &oy) && arity(&ox) > 0, "{ox:?} / {oy:?}");
                let k = arity(&ox);
                let lane = |j: usize, l: usize| {
                    let a = p.vectors[v.args[j] as usize];
                    if l == 0 {
                        a.x
                    } else {
                        a.y
                    }
                };
                let (ax, ay) = (args(&ox), args(&oy));
                let xs: Vec<ValueId> = (0..k).map(|j| lane(j, 0)).collect();
                let ys: Vec<ValueId> = (0..k).map(|j| lane(j, 1)).collect();
                let swapped = |a: [ValueId; 2]| vec![a[1], a[0]];
                let commutes = matches!(ox, Op::Add(..) | Op::Mul(..));
                assert!(xs == ax[..k] || (commutes && xs == swapped(ax)), "lane 0 of v{w}");
                assert!(ys == ay[..k] || (commutes && ys == swapped(ay)), "lane 1 of v{w}");
            }
        }
    }

    /// The schedule computes every non-constant operation exactly once, after its operands, and
    /// tests the guards in list order after their values.
    #[test]
    fn schedule_is_a_topological_order() {
        for n in 1..=4 {
            let (lw, p) = flat_map(n);
            let mut done: Vec<bool> = lw.ops.iter().map(|o| matches!(o, Op::Const(_))).collect();
            let mut guards = Vec::new();
            for step in p.schedule(&lw) {
                let members = match step {
                    PairedStep::Guard(g) => {
                        assert!(done[lw.guards[g] as usize], "guard {g} before its value");
                        guards.push(g);
                        continue;
                    }
                    PairedStep::Scalar(i) => vec![i],
                    PairedStep::Lanes(w) => vec![p.vectors[w as usize].x, p.vectors[w as usize].y],
                };
                for &m in &members {
                    let op = lw.ops[m as usize];
                    for &j in operands(&op) {
                        let a = args(&op)[j];
                        assert!(
                            done[a as usize] || members.contains(&a) && a != m,
                            "n = {n}: {m} before {a}"
                        );
                    }
                }
                for m in members {
                    assert!(!done[m as usize], "n = {n}: {m} computed twice");
                    done[m as usize] = true;
                }
            }
            assert!(done.iter().all(|&d| d), "n = {n}: an operation is never computed");
            assert_eq!(guards, (0..lw.guards.len()).collect::<Vec<_>>());
        }
    }

    /// The pass finds the axes: most of the flat map's arithmetic runs in two-lane operations
    /// (what remains is mostly the sums that join x and y, such as a_x^2 + a_y^2).
    #[test]
    fn most_of_the_flat_map_is_paired() {
        for n in 1..=4 {
            let (lw, p) = flat_map(n);
            let arith = lw.ops.iter().filter(|o| arity(o) > 0).count();
            let paired = p.home.iter().filter(|h| h.is_some()).count();
            assert!(paired * 10 >= arith * 6, "n = {n}: {paired} of {arith} paired");
        }
    }
}
