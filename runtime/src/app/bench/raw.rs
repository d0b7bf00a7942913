//! The raw emitted functions of a generated module on the benchmark inputs (converted to the
//! module's arrays once), timed without the checked wrapper: the third column of `xynr bench`,
//! and the loop other timings of the raw functions (the emitted C's comparison,
//! `codegen/examples/c_bench.rs`) measure against.

use std::hint::black_box;

use generated::{Arr, ControllerBuf, FlatMapBuf, Module, TrackBuf};

use crate::app::bench::function::Function;
use crate::app::bench::inputs::Inputs;
use crate::app::bench::timing::per_call_ns;
use crate::error::{InputError, Result};
use crate::maps::{guard_error, Generated};

/// The raw emitted functions of module M on the same inputs (converted to its arrays first).
/// Public so that other timings of the raw functions (the C comparison,
/// `codegen/examples/c_bench.rs`) measure exactly this loop.
pub struct Raw<M: Module> {
    p: M::Params,
    states: Vec<M::State>,
    jets: Vec<(M::FlatJet, M::FlatJet)>,
    sigma: M::Links,
    reference: [M::FlatJet; 2],
    gains: M::StateJet,
}

impl<M: Module> Raw<M> {
    /// M's arrays of `inp`; `WrongLength` when `inp` is not for M's n.
    pub fn new(inp: &Inputs) -> Result<Self> {
        let bad = || {
            InputError::WrongLength {
                what: "benchmark inputs",
                n: Some(inp.robot.n()),
                expected: M::N,
                got: inp.robot.n(),
            }
            .into()
        };
        let g = Generated::<M>::new(&inp.robot)?;
        let arr = |v: &[f64]| M::FlatJet::from_ref(v).copied().ok_or_else(bad);
        Ok(Raw {
            p: *g.params(),
            states: inp
                .states
                .iter()
                .map(|s| M::State::from_ref(s).copied().ok_or_else(bad))
                .collect::<Result<_>>()?,
            jets: inp
                .jets
                .iter()
                .map(|(x, y)| Ok((arr(x)?, arr(y)?)))
                .collect::<Result<_>>()?,
            sigma: M::Links::from_ref(&inp.sigma).copied().ok_or_else(bad)?,
            reference: [arr(&inp.reference[0])?, arr(&inp.reference[1])?],
            gains: M::StateJet::from_ref(&inp.gains).copied().ok_or_else(bad)?,
        })
    }

    /// The raw flat map's outputs on every jet, each flattened in the order of the emitted C's out
    /// struct (q, q̇, base acceleration, a, frame acceleration, θ̈, ζ_n^(k), ξ_n^(k), LRAP
    /// accelerations); an error is the guard that fired, as the checked map reports it.
    pub fn flat_map_outputs(&self) -> Result<Vec<Vec<f64>>> {
        self.jets
            .iter()
            .map(|(cx, cy)| {
                let mut o = FlatMapBuf::<M>::default();
                M::flat_map(&self.p, &self.sigma, cx, cy, o.out()).map_err(guard_error)?;
                Ok(o.fields().concat())
            })
            .collect()
    }

    /// Mean ns per call of the raw `function`, `reps` passes over the states (the jets for the
    /// flat map).
    pub fn time(&self, function: Function, reps: usize) -> f64 {
        let p = &self.p;
        let u = [0.1, -0.2];
        let calls = self.states.len();
        // one loop per function: dispatching on it inside the loop would add a constant to
        // every column and blur the ratios
        match function {
            Function::FlatMap => {
                let mut o = FlatMapBuf::<M>::default();
                per_call_ns(reps, self.jets.len(), || {
                    for (cx, cy) in &self.jets {
                        let _ = black_box(M::flat_map(
                            p,
                            black_box(&self.sigma),
                            black_box(cx),
                            black_box(cy),
                            o.out(),
                        ));
                        black_box(&o);
                    }
                })
            }
            Function::StateToFlat => {
                let (mut x, mut y) = (M::StateJet::zeroed(), M::StateJet::zeroed());
                per_call_ns(reps, calls, || {
                    for s in &self.states {
                        let _ = black_box(M::state_to_flat(p, black_box(s), &mut x, &mut y));
                        black_box(&x);
                    }
                })
            }
            Function::F => per_call_ns(reps, calls, || {
                for s in &self.states {
                    black_box(M::f(p, black_box(s)).ok());
                }
            }),
            Function::G => per_call_ns(reps, calls, || {
                for s in &self.states {
                    black_box(M::g(p, black_box(s), black_box(&u)).ok());
                }
            }),
            Function::Controller => {
                let mut o = ControllerBuf::<M>::default();
                per_call_ns(reps, calls, || {
                    for s in &self.states {
                        let _ = black_box(M::controller(p, black_box(s), black_box(&u), o.out()));
                        black_box(&o);
                    }
                })
            }
            Function::TrackStep => {
                let mut o = TrackBuf::<M>::default();
                let r = [&self.reference[0], &self.reference[1]];
                per_call_ns(reps, calls, || {
                    for s in &self.states {
                        let _ = black_box(M::track_step(
                            p,
                            black_box(s),
                            black_box(r),
                            black_box(&self.gains),
                            o.out(),
                        ));
                        black_box(&o);
                    }
                })
            }
        }
    }
}
