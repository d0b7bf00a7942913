//! Property test: the symbolic d/dt agrees with the runtime's jet arithmetic. Along random
//! polynomial paths x(t), y(t), the k-th symbolic time derivative of expressions built from every
//! node kind (quotients, sqrt, sin, cos, atan2, powers), evaluated at t = 0, equals k! times the
//! k-th Taylor coefficient computed by `runtime::maps::jet`.

use std::collections::BTreeMap;

use codegen::deriv::Deriv;
use codegen::eval::eval_all;
use codegen::expr::Graph;
use codegen::sexpr::parse;
use proptest::prelude::*;
use runtime::maps::jet;

const ORDER: usize = 6;

/// Symbols x0..x6, y0..y6 with d/dt x_k = x_{k+1} (x_k = x^[k](0)).
fn chain(g: &mut Graph) -> Deriv {
    let mut rules = BTreeMap::new();
    for v in ["x", "y"] {
        for k in 0..ORDER {
            let a = g.sym(&format!("{v}{k}"));
            let b = g.sym(&format!("{v}{}", k + 1));
            rules.insert(g.as_sym(a).unwrap(), b);
        }
    }
    Deriv::new(rules)
}

fn fact(k: usize) -> f64 {
    (1..=k).fold(1.0, |a, i| a * i as f64)
}

/// The Taylor jets of the test expressions, computed with runtime::maps::jet.
fn jets(x: &[f64], y: &[f64]) -> Vec<Vec<f64>> {
    let len = ORDER + 1;
    let mut out = Vec::new();
    // (x*y)/(2 + x^2)
    let mut xy = vec![0.0; len];
    jet::mul_into(x, y, &mut xy);
    let mut den = vec![0.0; len];
    jet::mul_into(x, x, &mut den);
    den[0] += 2.0;
    let mut q = vec![0.0; len];
    jet::div_into(&xy, &den, &mut q);
    out.push(q);
    // sqrt(1 + x^2 + y^2)
    let mut r = vec![0.0; len];
    let mut y2 = vec![0.0; len];
    jet::mul_into(y, y, &mut y2);
    for k in 0..len {
        r[k] = den[k] + y2[k];
    }
    r[0] -= 1.0;
    let mut s = vec![0.0; len];
    jet::sqrt_into(&r, &mut s);
    out.push(s);
    // sin(x) * cos(y)
    let (mut sx, mut cx) = (vec![0.0; len], vec![0.0; len]);
    jet::sin_cos_into(x, &mut sx, &mut cx);
    let (mut sy, mut cy) = (vec![0.0; len], vec![0.0; len]);
    jet::sin_cos_into(y, &mut sy, &mut cy);
    let mut p = vec![0.0; len];
    jet::mul_into(&sx, &cy, &mut p);
    out.push(p);
    // atan2(y, 1 + x^2)
    let mut xx = vec![0.0; len];
    jet::mul_into(x, x, &mut xx);
    xx[0] += 1.0;
    let (mut a, mut sc) = (vec![0.0; len], vec![0.0; len]);
    jet::atan2_into(y, &xx, &mut a, &mut sc);
    out.push(a);
    out
}

const EXPRS: [&str; 4] = [
    "(/ (* x0 y0) (+ 2 (pow x0 2)))",
    "(sqrt (+ 1 (pow x0 2) (pow y0 2)))",
    "(* (sin x0) (cos y0))",
    "(atan2 y0 (+ 1 (pow x0 2)))",
];

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]
    #[test]
    fn symbolic_dt_equals_jets(xs in prop::collection::vec(-1.0f64..1.0, ORDER + 1),
                               ys in prop::collection::vec(-1.0f64..1.0, ORDER + 1)) {
        let mut g = Graph::new();
        let mut d = chain(&mut g);
        let mut roots = Vec::new();
        for e in EXPRS {
            let mut x = parse(&mut g, e).unwrap();
            let mut ds = vec![x];
            for _ in 0..ORDER {
                x = d.d(&mut g, x);
                ds.push(x);
            }
            roots.push(ds);
        }
        // Symbol values: x_k = k! * (Taylor coefficient k).
        let mut vals = vec![0.0; g.num_syms()];
        for k in 0..=ORDER {
            vals[g.lookup_sym(&format!("x{k}")).unwrap().0 as usize] = xs[k] * fact(k);
            vals[g.lookup_sym(&format!("y{k}")).unwrap().0 as usize] = ys[k] * fact(k);
        }
        let v = eval_all(&g, &vals);
        let want = jets(&xs, &ys);
        for (e, (ds, w)) in roots.iter().zip(&want).enumerate() {
            for k in 0..=ORDER {
                let got = v[ds[k].0 as usize];
                let exact = w[k] * fact(k);
                // 1e-9 absolute or relative (was 1e-9 (1 + |exact|): at most 2x tighter).
                prop_assert!(approx::relative_eq!(got, exact, epsilon = 1e-9, max_relative = 1e-9),
                    "{}: order {k}: symbolic {got} vs jets {exact}", EXPRS[e]);
            }
        }
    }
}
