//! The one timing loop of the bench: a pass over the inputs repeated, timed as a whole and
//! divided into a mean per call, and the best of several such rounds.

use std::time::Instant;

/// Mean ns per call of `pass`, which makes `calls_per_pass` calls, run `reps` times in a row.
/// One clock around all the passes: a clock read per call would cost as much as the short
/// functions it times.
pub fn per_call_ns(reps: usize, calls_per_pass: usize, mut pass: impl FnMut()) -> f64 {
    let t = Instant::now();
    for _ in 0..reps {
        pass();
    }
    t.elapsed().as_secs_f64() * 1e9 / (reps * calls_per_pass).max(1) as f64
}

/// The repetitions that make one round of a pass costing about `probe_ns` per call over
/// `calls_per_pass` calls last about `budget_ns` (at least one).
pub fn reps_for(budget_ns: f64, probe_ns: f64, calls_per_pass: usize) -> usize {
    ((budget_ns / (probe_ns.max(1.0) * calls_per_pass as f64)) as usize).max(1)
}

/// The fastest of several timings (each a mean over one round's calls): on a shared machine the
/// minimum is the least noisy estimate of the cost.
#[derive(Clone, Copy, Debug)]
pub struct Best(pub f64);

impl Best {
    /// Keeps `t` if it is the fastest so far.
    pub fn add(&mut self, t: f64) {
        self.0 = self.0.min(t);
    }
}

impl Default for Best {
    fn default() -> Self {
        Best(f64::INFINITY)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pass_is_run_reps_times_and_divided_per_call() {
        let mut passes = 0;
        let ns = per_call_ns(3, 4, || passes += 1);
        assert_eq!(passes, 3);
        assert!(ns >= 0.0 && ns.is_finite());
        assert_eq!(reps_for(1e6, 1e3, 10), 100);
        assert_eq!(reps_for(1.0, 1e3, 10), 1);
        let mut b = Best::default();
        b.add(3.0);
        b.add(2.0);
        b.add(5.0);
        assert_eq!(b.0, 2.0);
    }
}
