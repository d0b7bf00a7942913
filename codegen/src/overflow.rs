//! Which outputs of a lowered function need a finiteness test: finite inputs can still overflow
//! (a huge jet, a near-singular denominator just above its guard), and a function that tests its
//! own outputs tests them on the values in registers, before storing them, so that the caller
//! never reads its freshly stored outputs back. Only the outputs whose overflow is not already
//! implied by another tested output are tested.
//!
//! The argument, for finite inputs and constants:
//! - sin, cos and atan2 of finite arguments are finite (atan2 of infinite ones too), so such an
//!   output needs no test when its arguments cannot overflow either;
//! - a non-finite operand makes the result non-finite for `+`, `−`, negation, `·`, the numerator
//!   of `/`, `sqrt`, sin and cos (∞ − ∞, ∞ · 0 and sin ∞ are NaN); it does not for a
//!   denominator (1/∞ = 0) or for atan2. Call such an operand edge *propagating*;
//! - so when output `a` reaches another output `b` along propagating edges, a non-finite `a`
//!   makes `b` non-finite, and testing `b` covers `a`. Testing the outputs that reach no other
//!   output (the sinks) covers all: every other one reaches a sink, since the program is acyclic.

use std::collections::BTreeSet;

use crate::lower::{Lowered, Op, ValueId};

/// Whether a non-finite operand always makes `op` non-finite, per operand.
fn propagating(op: &Op) -> Vec<ValueId> {
    match *op {
        Op::Add(a, b) | Op::Sub(a, b) | Op::Mul(a, b) => vec![a, b],
        Op::Neg(a) | Op::Sqrt(a) | Op::Sin(a) | Op::Cos(a) | Op::Div(a, _) => vec![a],
        Op::Recip(_) | Op::Atan2(..) | Op::Input(_) | Op::Const(_) => vec![],
    }
}

/// For each operation, whether it can be non-finite when every input is finite.
fn may_overflow(lw: &Lowered) -> Vec<bool> {
    let mut m: Vec<bool> = Vec::with_capacity(lw.ops.len());
    for op in &lw.ops {
        let v = match *op {
            Op::Input(_) | Op::Const(_) => false,
            Op::Sin(a) | Op::Cos(a) => m[a as usize],
            Op::Atan2(y, x) => m[y as usize] || m[x as usize],
            _ => true,
        };
        m.push(v);
    }
    m
}

/// The outputs to test, distinct, in increasing operation order: those that can overflow and
/// reach no other such output along propagating edges (see the module's argument). Empty when
/// no output can overflow.
pub fn checks(lw: &Lowered) -> Vec<ValueId> {
    let m = may_overflow(lw);
    let outs: BTreeSet<ValueId> = lw.outputs.iter().copied().filter(|&o| m[o as usize]).collect();
    // users[a]: the operations a propagates into
    let mut users: Vec<Vec<ValueId>> = vec![Vec::new(); lw.ops.len()];
    for (i, op) in lw.ops.iter().enumerate() {
        for a in propagating(op) {
            users[a as usize].push(i as ValueId);
        }
    }
    let reaches_other = |o: ValueId| -> bool {
        let mut seen = vec![false; lw.ops.len()];
        let mut stack = users[o as usize].clone();
        while let Some(x) = stack.pop() {
            if std::mem::replace(&mut seen[x as usize], true) {
                continue;
            }
            if outs.contains(&x) {
                return true;
            }
            stack.extend(&users[x as usize]);
        }
        false
    };
    outs.iter().copied().filter(|&o| !reaches_other(o)).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::{FnKind, Input};

    fn lw(ops: Vec<Op>, outputs: Vec<ValueId>) -> Lowered {
        Lowered {
            ops,
            outputs,
            guards: vec![],
        }
    }

    #[test]
    fn an_output_feeding_another_through_a_product_is_covered_by_it() {
        // t2 = x · y, t3 = t2 · x: a non-finite t2 makes t3 non-finite
        let l = lw(
            vec![
                Op::Input(Input::Cx(0)),
                Op::Input(Input::Cx(1)),
                Op::Mul(0, 1),
                Op::Mul(2, 0),
            ],
            vec![2, 3],
        );
        assert_eq!(checks(&l), vec![3]);
    }

    #[test]
    fn a_denominator_and_an_atan2_argument_are_not_covered() {
        // t2 = x · y, t3 = 1 / t2 (1/∞ = 0), t4 = atan2(t2, x) (finite for infinite t2)
        let l = lw(
            vec![
                Op::Input(Input::Cx(0)),
                Op::Input(Input::Cx(1)),
                Op::Mul(0, 1),
                Op::Recip(2),
                Op::Atan2(2, 0),
            ],
            vec![2, 3, 4],
        );
        assert_eq!(checks(&l), vec![2, 3, 4]);
    }

    #[test]
    fn inputs_constants_and_trig_of_them_need_no_test() {
        let l = lw(
            vec![Op::Input(Input::Cx(0)), Op::Const(0), Op::Sin(0), Op::Atan2(0, 2)],
            vec![0, 1, 2, 3, 3],
        );
        assert!(checks(&l).is_empty());
    }

    #[test]
    fn every_shipped_flat_map_tests_fewer_values_than_it_outputs() {
        for n in 1..=3 {
            let model = crate::model::build(n);
            let f = model
                .functions
                .iter()
                .find(|f| f.kind == FnKind::FlatMap)
                .expect("flat map");
            let l = crate::lower::lower(&model, f);
            let c = checks(&l);
            assert!(
                !c.is_empty() && c.len() < l.outputs.len(),
                "n = {n}: {} of {}",
                c.len(),
                l.outputs.len()
            );
        }
    }
}
