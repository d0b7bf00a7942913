//! f64 interpreter of the DAG, for tests: evaluates every node in id order (children first).

use crate::expr::{val, ExprId, Graph, Node};

/// Values of all nodes given the values of the symbols (indexed by `SymId`).
pub fn eval_all(g: &Graph, syms: &[f64]) -> Vec<f64> {
    let mut v: Vec<f64> = Vec::with_capacity(g.len());
    for i in 0..g.len() {
        let x = match g.node(ExprId(i as u32)) {
            Node::Sym(s) => syms[s.0 as usize],
            Node::Const(b) => val(*b),
            Node::Add { constant, terms } => terms
                .iter()
                .fold(val(*constant), |a, &(t, k)| a + val(k) * v[t.0 as usize]),
            Node::Mul(fs) => fs.iter().fold(1.0, |a, &(f, e)| a * v[f.0 as usize].powi(e as i32)),
            Node::Div(a, b) => v[a.0 as usize] / v[b.0 as usize],
            Node::Sqrt(a) => v[a.0 as usize].sqrt(),
            Node::Sin(a) => v[a.0 as usize].sin(),
            Node::Cos(a) => v[a.0 as usize].cos(),
            Node::Atan2(a, b) => v[a.0 as usize].atan2(v[b.0 as usize]),
        };
        v.push(x);
    }
    v
}

/// Values of the outputs of function `kind` of `model`, with inputs from `input`.
pub fn eval_function(
    model: &crate::model::Model,
    kind: crate::model::FnKind,
    input: &dyn Fn(crate::model::Input) -> f64,
) -> Vec<f64> {
    eval_parts(model, kind, input).0
}

/// Values of the in-line guards of function `kind` (in `Function::guards` order).
pub fn eval_guards(
    model: &crate::model::Model,
    kind: crate::model::FnKind,
    input: &dyn Fn(crate::model::Input) -> f64,
) -> Vec<f64> {
    eval_parts(model, kind, input).1
}

fn eval_parts(
    model: &crate::model::Model,
    kind: crate::model::FnKind,
    input: &dyn Fn(crate::model::Input) -> f64,
) -> (Vec<f64>, Vec<f64>) {
    let g = &model.g;
    let syms: Vec<f64> = (0..g.num_syms())
        .map(|s| {
            model
                .inputs
                .get(&crate::expr::SymId(s as u32))
                .map_or(f64::NAN, |&i| input(i))
        })
        .collect();
    let v = eval_all(g, &syms);
    let f = model.functions.iter().find(|f| f.kind == kind).expect("function kind");
    (
        f.outputs.iter().map(|o| v[o.expr.0 as usize]).collect(),
        f.guards.iter().map(|o| v[o.expr.0 as usize]).collect(),
    )
}
