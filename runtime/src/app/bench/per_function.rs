//! `xynr bench`'s per-function table: per function and n (every module
//! `generated::for_each_module!` lists), three columns timed interleaved in one run so that
//! machine noise hits them alike: the generic implementation, the checked generated one
//! (`Generated<M>` behind `dyn FlatMaps`: lengths, input finiteness, in-line guards, output
//! overflow check) and the raw emitted function (its in-line guards included, no wrapper); for
//! the flat map also the emitted C and CasADi's C when asked for. The criterion benchmarks in
//! `runtime/benches/` measure the same with statistics.

use std::hint::black_box;
use std::path::Path;

use generated::Module;

use crate::app::bench::casadi::{library_path, CasadiFlatMap, Formulation};
use crate::app::bench::contestant::Verified;
use crate::app::bench::emitted_c::CFlatMap;
use crate::app::bench::function::Function;
use crate::app::bench::inputs::{bench_seed, inputs, Inputs};
use crate::app::bench::raw::Raw;
use crate::app::bench::timing::{per_call_ns, reps_for, Best};
use crate::maps::{select, state_jet_len, ControlOutput, FlatMaps, FlatOutput, Generated, Impl, TrackStep};

/// Mean ns per call of `function` through `dyn FlatMaps` (the generic or the checked generated
/// implementation) over all inputs, `reps` passes.
pub fn time_dyn(m: &mut dyn FlatMaps, inp: &Inputs, function: Function, reps: usize) -> f64 {
    let n = inp.robot.n();
    let u = [0.1, -0.2];
    let calls = inp.states.len();
    // one loop per function: dispatching on it inside the loop would add a constant to both
    // sides and blur the ratio
    match function {
        Function::FlatMap => {
            let mut fo = FlatOutput::new(n);
            per_call_ns(reps, inp.jets.len(), || {
                for (cx, cy) in &inp.jets {
                    let _ = m.flat_map_into(black_box(&inp.sigma), black_box(cx), black_box(cy), &mut fo);
                    black_box(&fo);
                }
            })
        }
        Function::StateToFlat => {
            let k = state_jet_len(n);
            let (mut jx, mut jy) = (vec![0.0; k], vec![0.0; k]);
            per_call_ns(reps, calls, || {
                for s in &inp.states {
                    let _ = m.state_to_flat_into(black_box(s), &mut jx, &mut jy);
                    black_box(&jx);
                }
            })
        }
        Function::F => per_call_ns(reps, calls, || {
            for s in &inp.states {
                black_box(m.f(black_box(s)).ok());
            }
        }),
        Function::G => per_call_ns(reps, calls, || {
            for s in &inp.states {
                black_box(m.g(black_box(s), black_box(u)).ok());
            }
        }),
        Function::Controller => {
            let mut co = ControlOutput::new(n);
            per_call_ns(reps, calls, || {
                for s in &inp.states {
                    let _ = m.controller_into(black_box(s), black_box(u), &mut co);
                    black_box(&co);
                }
            })
        }
        Function::TrackStep => {
            let mut ts = TrackStep::new(n);
            let r = [&inp.reference[0][..], &inp.reference[1][..]];
            per_call_ns(reps, calls, || {
                for s in &inp.states {
                    let _ = m.track_step_into(black_box(s), black_box(r), black_box(&inp.gains), &mut ts);
                    black_box(&ts);
                }
            })
        }
    }
}

/// One result line.
#[derive(Debug, Clone, PartialEq)]
pub struct PairResult {
    pub function: Function,
    pub n: usize,
    /// The generic implementation, through `dyn FlatMaps`.
    pub generic_ns: f64,
    /// The checked generated implementation, `Generated<M>` through `dyn FlatMaps`.
    pub generated_ns: f64,
    /// The raw emitted function (in-line guards included, no wrapper).
    pub raw_ns: f64,
    /// The emitted C (`generated/c`, `cc -O3`; `flat_map` only, with `--c`).
    pub c_ns: Option<f64>,
    /// CasADi's generated C for the same map, per formulation found (`flat_map` only, with
    /// `--casadi DIR`).
    pub casadi_ns: Vec<(Formulation, f64)>,
}

impl PairResult {
    /// `bench FUNCTION n=N generic_ns=X generated_ns=Y raw_ns=Z speedup=X/Y check_overhead=Y/Z-1`,
    /// then ` c_ns=C c_over_raw=C/Z` when the emitted C was timed and
    /// ` casadi_F_ns=D casadi_F_over_checked=D/Y` for each CasADi formulation F timed.
    pub fn line(&self) -> String {
        let mut s = format!(
            "bench {} n={} generic_ns={:.1} generated_ns={:.1} raw_ns={:.1} speedup={:.2} check_overhead={:+.0}%",
            self.function,
            self.n,
            self.generic_ns,
            self.generated_ns,
            self.raw_ns,
            self.generic_ns / self.generated_ns,
            100.0 * (self.generated_ns / self.raw_ns - 1.0)
        );
        if let Some(c) = self.c_ns {
            s += &format!(" c_ns={c:.1} c_over_raw={:.2}", c / self.raw_ns);
        }
        for (f, c) in &self.casadi_ns {
            let f = f.name();
            s += &format!(
                " casadi_{f}_ns={c:.1} casadi_{f}_over_checked={:.2}",
                c / self.generated_ns
            );
        }
        s
    }
}

/// What `xynr bench` times besides xynr's own three columns (flat map only).
#[derive(Clone, Copy, Debug, Default)]
pub struct Contestants<'a> {
    /// CasADi's flat maps from this directory (`python/bench/casadi_flat_map.py` builds them).
    pub casadi: Option<&'a Path>,
    /// The emitted C (`generated/c/xynr_nN.c`), compiled at bench time.
    pub c: bool,
}

/// What the per-function table reports as it goes: a row, or a note on a contestant (which
/// compiler line built the emitted C, which CasADi library is missing) that the caller shows
/// apart from the rows.
pub enum Report<'a> {
    /// One measured row.
    Row(&'a PairResult),
    /// One line about the contestants of an n.
    Note(String),
}

/// Times every function of module M: rounds alternate generic, checked and raw (and for the flat
/// map the emitted C's and CasADi's, when asked for), and the fastest round of each is kept: the
/// minimum is the least noisy estimate of the cost on a shared machine, and many short rounds
/// make it likely that some round of every column ran without being preempted. Checked and raw
/// swap places every round, so that neither always runs right after the generic code.
fn module_rows<M: Module>(
    quick: bool,
    with: Contestants,
    report: &mut dyn FnMut(Report),
) -> anyhow::Result<Vec<PairResult>> {
    let (rounds, budget_ns) = if quick { (40, 2.5e5) } else { (200, 1e6) };
    let n = M::N;
    let inp = inputs(n, 32, bench_seed(n))?;
    let mut generic = select(&inp.robot, Impl::Generic)?;
    let mut gen: Box<dyn FlatMaps> = Box::new(Generated::<M>::new(&inp.robot)?);
    let raw = Raw::<M>::new(&inp)?;
    let mut c = if with.c {
        let (c, line) = CFlatMap::build(&inp, raw.flat_map_outputs()?)?;
        let c = Verified::verify(c, &inp)?;
        report(Report::Note(format!(
            "bench: n = {n}: emitted C compiled with `{line}`, bit-identical to the Rust on every jet"
        )));
        Some(c)
    } else {
        None
    };
    let mut cas = Vec::new();
    for form in Formulation::ALL {
        let Some(dir) = with.casadi else { break };
        let path = library_path(dir, form, n);
        if path.is_file() {
            cas.push((form, Verified::verify(CasadiFlatMap::load(dir, form, n)?, &inp)?));
        } else {
            report(Report::Note(format!(
                "bench: no CasADi ({}) flat map for n = {n} ({} not found)",
                form.name(),
                path.display()
            )));
        }
    }
    let mut results = Vec::new();
    for function in Function::ALL {
        let flat = function == Function::FlatMap;
        // calibrate repetitions so one round takes about `budget_ns` on the slower side
        let reps = reps_for(
            budget_ns,
            time_dyn(generic.as_mut(), &inp, function, 1),
            inp.states.len(),
        );
        let (mut a, mut b, mut r, mut cc) = <(Best, Best, Best, Best)>::default();
        // CasADi's own repetitions, calibrated like the others' (the jtimes formulation is ×30
        // slower at n = 5)
        let cas_reps: Vec<usize> = cas
            .iter_mut()
            .filter(|_| flat)
            .map(|(_, c)| reps_for(budget_ns, c.time(1), inp.jets.len()))
            .collect();
        let mut d = vec![Best::default(); cas_reps.len()];
        for round in 0..rounds {
            a.add(time_dyn(generic.as_mut(), &inp, function, reps));
            if round % 2 == 0 {
                b.add(time_dyn(gen.as_mut(), &inp, function, reps));
                r.add(raw.time(function, reps));
            } else {
                r.add(raw.time(function, reps));
                b.add(time_dyn(gen.as_mut(), &inp, function, reps));
            }
            if let (Some(c), true) = (&mut c, flat) {
                cc.add(c.time(reps));
            }
            for (((_, c), &k), d) in cas.iter_mut().zip(&cas_reps).zip(&mut d) {
                d.add(c.time(k));
            }
        }
        let r = PairResult {
            function,
            n,
            generic_ns: a.0,
            generated_ns: b.0,
            raw_ns: r.0,
            c_ns: (c.is_some() && flat).then_some(cc.0),
            casadi_ns: cas.iter().zip(&d).map(|((f, _), d)| (*f, d.0)).collect(),
        };
        report(Report::Row(&r));
        results.push(r);
    }
    Ok(results)
}

/// Times every function for every module `generated::for_each_module!` lists (n = 1..6 as
/// shipped, and any n emitted since), with the flat map's other contestants `with` names
/// (`crate::app::bench::emitted_c`, `crate::app::bench::casadi`), calling `report` with each
/// row and note as it goes.
pub fn pairs(quick: bool, with: Contestants, mut report: impl FnMut(Report)) -> anyhow::Result<Vec<PairResult>> {
    let mut results = Vec::new();
    macro_rules! run {
        ($n:literal, $m:ident, $t:ty) => {
            results.extend(module_rows::<$t>(quick, with, &mut report)?);
        };
    }
    generated::for_each_module!(run);
    Ok(results)
}
