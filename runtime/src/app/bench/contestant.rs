//! A flat map in native code that `xynr bench` times beside xynr's own (the emitted C, CasADi's
//! C). Calling it passes raw pointers, so it may only be timed on inputs it was checked on: a
//! [`Verified`] handle, which only [`Verified::verify`] makes, is the one way to time it.

use std::hint::black_box;

use anyhow::Result;

use crate::app::bench::inputs::Inputs;
use crate::app::bench::timing::per_call_ns;

/// A native flat map that can be checked against xynr's on the benchmark inputs and then called
/// on them.
///
/// # Safety
/// An implementation guarantees that when [`Contestant::check`] returns `Ok` for `inp`,
/// [`Contestant::call_unchecked`] is sound for `inp.sigma` and every jet of `inp.jets`: `check`
/// tests every length the native code reads or writes.
pub unsafe trait Contestant {
    /// Checks the lengths of `inp` (σ, every jet) and of the outputs against what the native code
    /// declares, then its outputs against xynr's on every jet; an error says which jet and
    /// output differ.
    fn check(&mut self, inp: &Inputs) -> Result<()>;

    /// One call on σ and the jet `(cx, cy)`; returns the native status (0 = ok).
    ///
    /// # Safety
    /// `sigma`, `cx` and `cy` must come from inputs that [`Contestant::check`] accepted.
    unsafe fn call_unchecked(&mut self, sigma: &[f64], cx: &[f64], cy: &[f64]) -> i32;
}

/// A contestant together with the inputs it was checked on (borrowed, so they cannot change).
pub struct Verified<'a, C: Contestant> {
    contestant: C,
    inputs: &'a Inputs,
}

impl<'a, C: Contestant> Verified<'a, C> {
    /// Checks `contestant` on `inputs` ([`Contestant::check`]); only a checked one can be timed.
    pub fn verify(mut contestant: C, inputs: &'a Inputs) -> Result<Self> {
        contestant.check(inputs)?;
        Ok(Verified { contestant, inputs })
    }

    /// Mean ns per call over the checked jets, `reps` passes (the loop of the raw Rust's timing).
    pub fn time(&mut self, reps: usize) -> f64 {
        let inp = self.inputs;
        let c = &mut self.contestant;
        per_call_ns(reps, inp.jets.len(), || {
            for (cx, cy) in &inp.jets {
                // SAFETY: `inp` is the value `verify` checked, borrowed unchanged since
                black_box(unsafe { c.call_unchecked(black_box(&inp.sigma), black_box(cx), black_box(cy)) });
            }
        })
    }

    /// The contestant, to be checked again (on other inputs or with another expectation).
    pub fn into_inner(self) -> C {
        self.contestant
    }
}
