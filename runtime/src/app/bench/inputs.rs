//! The benchmark inputs: one robot with unequal links per n and regular states and jets from a
//! fixed seed, so that every timing (`xynr bench`, the criterion benchmarks, the examples)
//! measures the same calls. A leaf: it imports nothing else of the bench.

use crate::error::Result;
use crate::maps::{state_jet_len, FlatOutput};
use crate::model::robot::{PassiveLink, Robot};
use crate::Generic;

/// Deterministic inputs for n links: a robot with unequal links and `count` regular states and
/// jets, plus a tracking reference and gains for `track_step`.
pub struct Inputs {
    pub robot: Robot,
    pub states: Vec<Vec<f64>>,
    pub jets: Vec<(Vec<f64>, Vec<f64>)>,
    pub sigma: Vec<f64>,
    /// Reference CP_n derivatives 0..=2n+2 per axis (the first jet; zeros when `count` is 0).
    pub reference: [Vec<f64>; 2],
    /// Tracking-law gains, 2n + 2 of them.
    pub gains: Vec<f64>,
}

/// A small linear congruential generator: the benchmark inputs must not depend on a crate.
struct Lcg(u64);
impl Lcg {
    fn next(&mut self) -> f64 {
        self.0 = self
            .0
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (self.0 >> 11) as f64 / (1u64 << 53) as f64
    }
    fn range(&mut self, a: f64, b: f64) -> f64 {
        a + (b - a) * self.next()
    }
}

/// The seed of `xynr bench`'s inputs for n links (its robot is the one the folded CasADi build
/// and the codegen robot files under `codegen/robots/bench-nN.toml` hold as numbers).
pub fn bench_seed(n: usize) -> u64 {
    0x5eed + n as u64
}

/// Builds benchmark inputs: states come from the flat map of gentle random jets, so every one
/// is regular (no singularity), as a control loop would see.
pub fn inputs(n: usize, count: usize, seed: u64) -> Result<Inputs> {
    let mut r = Lcg(seed);
    let links = (0..n)
        .map(|_| {
            let mass = r.range(0.5, 2.0);
            let com = r.range(0.3, 0.6);
            PassiveLink {
                mass,
                com,
                inertia: mass * com * com * r.range(0.2, 0.6),
                spacing: None,
            }
        })
        .collect();
    let robot = Robot::new(links, 9.81)?;
    let mut gm = Generic::new(&robot)?;
    let sigma = vec![1.0; n];
    let mut states = Vec::with_capacity(count);
    let mut jets = Vec::with_capacity(count);
    let mut out = FlatOutput::new(n);
    while states.len() < count {
        let len = 2 * n + 3;
        let mut cx: Vec<f64> = (0..len).map(|_| r.range(-0.05, 0.05)).collect();
        let mut cy: Vec<f64> = (0..len).map(|_| r.range(-0.05, 0.05)).collect();
        cx[2] = r.range(-1.0, 1.0);
        cy[2] = r.range(-1.0, 1.0);
        if gm.flat_map_into(&sigma, &cx, &cy, &mut out).is_ok() && gm.controller(&out.ext_state(), [0.1, 0.1]).is_ok() {
            states.push(out.ext_state());
            jets.push((cx, cy));
        }
    }
    let reference = match jets.first() {
        Some((x, y)) => [x.clone(), y.clone()],
        None => [vec![0.0; 2 * n + 3], vec![0.0; 2 * n + 3]],
    };
    let gains = (0..state_jet_len(n)).map(|j| 1.0 + j as f64).collect();
    Ok(Inputs {
        robot,
        states,
        jets,
        sigma,
        reference,
        gains,
    })
}
