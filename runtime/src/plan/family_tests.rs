//! Tests of the measure's vector-dual pass: each lane of [`Measure::along_lanes`] carries the
//! same value and derivative as the scalar dual pass [`Measure::along`] along its direction.

use crate::maps::generic::Generic;
use crate::model::robot::{PassiveLink, Robot};
use crate::plan::family::{Directions, Family, Lanes, Measure, Quantities, LANES};
use crate::plan::planner::Plan;
use num_dual::{Dual64, DualNum};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use super::fixtures::{rest_state as rest, UP};

/// Every quantity the costs and limits read, and ζ_1..ζ_n, as one list.
fn flat<T: DualNum<f64> + Copy>(q: &Quantities<T>, zeta: &[T]) -> Vec<T> {
    let mut v = vec![q.swing];
    for pair in [q.base_pos, q.base_acc, q.base_vel, q.force, q.torque] {
        v.extend(pair);
    }
    v.extend_from_slice(zeta);
    v
}

/// Random robots (n = 2..4, random rods, with and without gravity), random members of families
/// with 2, 6, 16 and 18 free coefficients (so a last pass with unused lanes, one full pass and
/// several passes), at random times: the lanes' values equal the scalar pass's, and every
/// derivative equals the scalar pass's along that direction to 1e-13 of the quantity's scale.
#[test]
fn lanes_equal_the_scalar_passes() {
    let mut rng = ChaCha8Rng::seed_from_u64(36);
    let mut compared = 0;
    for trial in 0..6 {
        let n = 2 + trial % 3;
        let g0 = if trial % 2 == 0 { 9.81 } else { 0.0 };
        let links = (0..n)
            .map(|_| PassiveLink::rod(rng.gen_range(0.5..1.5), rng.gen_range(0.5..2.0)))
            .collect();
        let robot = Robot::new(links, g0).unwrap();
        let mut maps = Generic::new(&robot).unwrap();
        let zeta0 = if g0 > 0.0 { g0 } else { 0.3 };
        let theta: Vec<f64> = (0..n).map(|i| if g0 > 0.0 { UP } else { 0.2 * i as f64 }).collect();
        let start = rest(n, [1.0, 1.0], &theta, zeta0);
        let goal = rest(n, [1.6, 1.3], &theta, zeta0);
        let minimal = Plan::new(&mut maps, &start, &goal, 10.0).unwrap();
        let mut measure = Measure::new(&robot, minimal.sigma());
        for extra in [1, 3, 8, 9] {
            let family = Family::new(&minimal, extra).unwrap();
            let dim = family.dim();
            let c: Vec<f64> = (0..dim).map(|_| rng.gen_range(-0.01..0.01)).collect();
            for _ in 0..4 {
                let node = family.jets_at(rng.gen_range(0.0..10.0));
                for first in (0..dim).step_by(LANES) {
                    let mut zl = vec![Lanes::from(0.0); n];
                    let lanes = flat(&measure.along_lanes(&node, &c, first, &mut zl).unwrap(), &zl);
                    for dir in first..dim.min(first + LANES) {
                        let mut zs = vec![Dual64::from(0.0); n];
                        let scalar = flat(&measure.along(&node, &c, dir, &mut zs).unwrap(), &zs);
                        for (k, (l, s)) in lanes.iter().zip(&scalar).enumerate() {
                            let mut row = vec![f64::NAN; dim];
                            l.spread(&mut row, first);
                            let scale = s.re.abs().max(s.eps.abs()).max(1.0);
                            assert_eq!(l.re, s.re, "n = {n}, extra = {extra}, entry {k}: the value");
                            assert!(
                                (row[dir] - s.eps).abs() <= 1e-13 * scale,
                                "n = {n}, extra = {extra}, entry {k}, direction {dir}: {} vs {}",
                                row[dir],
                                s.eps
                            );
                            compared += 1;
                        }
                    }
                }
            }
        }
    }
    assert!(compared > 10_000, "only {compared} derivatives compared");
}

/// A lane past the last free coefficient carries zeros, and `spread` writes nothing past the
/// row's end.
#[test]
fn unused_lanes_are_zero_and_stay_inside_the_row() {
    let robot = Robot::paper(9.81);
    let mut maps = Generic::new(&robot).unwrap();
    let minimal = Plan::new(
        &mut maps,
        &rest(2, [1.0, 1.0], &[UP, UP], 9.81),
        &rest(2, [2.0, 1.0], &[UP, UP], 9.81),
        10.0,
    )
    .unwrap();
    let family = Family::new(&minimal, 1).unwrap();
    let mut measure = Measure::new(&robot, minimal.sigma());
    let mut zeta = vec![Lanes::from(0.0); 2];
    let q = measure
        .along_lanes(&family.jets_at(3.0), &[0.01, -0.02], 0, &mut zeta)
        .unwrap();
    let eps = q.base_acc[0].eps.unwrap_generic(nalgebra::Const::<LANES>, nalgebra::U1);
    assert!(eps[0] != 0.0);
    assert!(eps.iter().skip(2).all(|&v| v == 0.0), "{eps:?}");
    let mut row = vec![7.0; 2];
    q.base_acc[0].spread(&mut row, 0);
    assert_eq!(row, [eps[0], eps[1]]);
}
