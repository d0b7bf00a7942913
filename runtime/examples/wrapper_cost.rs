//! The checked flat map against the raw emitted one, for profiling the wrapper's cost under
//! `valgrind --tool=callgrind` (instruction counts do not depend on the machine's load):
//! `cargo run --release -p runtime --example wrapper_cost -- N FUNCTION checked|raw CALLS [ROUNDS]`.
//! With ROUNDS, the fastest of ROUNDS rounds of CALLS calls each is printed: short rounds
//! (a few microseconds) escape the preemption of a loaded machine, which `xynr bench`'s 20 ms
//! rounds cannot.

use generated::Module;
use runtime::app::bench::{inputs, Raw};
use runtime::maps::{state_jet_len, ControlOutput, FlatOutput, TrackStep};
use runtime::maps::{FlatMaps, Generated};
use std::hint::black_box;

fn run<M: Module>(function: &str, checked: bool, calls: usize, rounds: usize) -> anyhow::Result<()> {
    let inp = inputs(M::N, 32, 0x5eed + M::N as u64)?;
    let reps = (calls / inp.states.len()).max(1);
    if !checked {
        let raw = Raw::<M>::new(&inp)?;
        let best = (0..rounds)
            .map(|_| raw.time(function, reps))
            .fold(f64::INFINITY, f64::min);
        println!("raw {function} n={}: {best:.1} ns", M::N);
        return Ok(());
    }
    let mut g: Box<dyn FlatMaps> = Box::new(Generated::<M>::new(&inp.robot)?);
    let n = M::N;
    let mut fo = FlatOutput::new(n);
    let mut co = ControlOutput::new(n);
    let mut ts = TrackStep::new(n);
    let (mut jx, mut jy) = (vec![0.0; state_jet_len(n)], vec![0.0; state_jet_len(n)]);
    let r = [&inp.reference[0][..], &inp.reference[1][..]];
    let mut best = f64::INFINITY;
    for _ in 0..rounds {
        let t = std::time::Instant::now();
        for _ in 0..reps {
            for (k, s) in inp.states.iter().enumerate() {
                let ok = match function {
                    "flat_map" => {
                        let (cx, cy) = &inp.jets[k];
                        g.flat_map_into(black_box(&inp.sigma), black_box(cx), black_box(cy), &mut fo)
                            .is_ok()
                    }
                    "state_to_flat" => g.state_to_flat_into(black_box(s), &mut jx, &mut jy).is_ok(),
                    "f" => g.f(black_box(s)).is_ok(),
                    "g" => g.g(black_box(s), black_box([0.1, -0.2])).is_ok(),
                    "controller" => g.controller_into(black_box(s), black_box([0.1, -0.2]), &mut co).is_ok(),
                    _ => g
                        .track_step_into(black_box(s), black_box(r), black_box(&inp.gains), &mut ts)
                        .is_ok(),
                };
                black_box(ok);
            }
        }
        best = best.min(t.elapsed().as_secs_f64() * 1e9 / (reps * inp.states.len()) as f64);
    }
    println!("checked {function} n={n}: {best:.1} ns");
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a.get(1).map_or(Ok(2), |s| s.parse())?;
    let function = a.get(2).map_or("flat_map", |s| s.as_str());
    let checked = a.get(3).map_or(true, |s| s == "checked");
    let calls: usize = a.get(4).map_or(Ok(320_000), |s| s.parse())?;
    let rounds: usize = a.get(5).map_or(Ok(1), |s| s.parse())?;
    macro_rules! arm {
        ($k:literal, $m:ident, $t:ty) => {
            if n == $k {
                return run::<$t>(function, checked, calls, rounds);
            }
        };
    }
    generated::for_each_module!(arm);
    anyhow::bail!("no generated module for n = {n}")
}
