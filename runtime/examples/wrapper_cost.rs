//! The checked flat map against the raw emitted one, for profiling the wrapper's cost under
//! `valgrind --tool=callgrind` (instruction counts do not depend on the machine's load):
//! `cargo run --release -p runtime --example wrapper_cost -- N FUNCTION checked|raw CALLS [ROUNDS]`.
//! With ROUNDS, the fastest of ROUNDS rounds of CALLS calls each is printed: short rounds
//! (a few microseconds) escape the preemption of a loaded machine, which `xynr bench`'s 20 ms
//! rounds cannot.

use generated::Module;
use runtime::app::bench::per_function::time_dyn;
use runtime::app::bench::{inputs, Function, Raw};
use runtime::maps::{FlatMaps, Generated};

fn run<M: Module>(function: Function, checked: bool, calls: usize, rounds: usize) -> anyhow::Result<()> {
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
    let best = (0..rounds)
        .map(|_| time_dyn(g.as_mut(), &inp, function, reps))
        .fold(f64::INFINITY, f64::min);
    let n = M::N;
    println!("checked {function} n={n}: {best:.1} ns");
    Ok(())
}

fn main() -> anyhow::Result<()> {
    let a: Vec<String> = std::env::args().collect();
    let n: usize = a.get(1).map_or(Ok(2), |s| s.parse())?;
    let function: Function = a
        .get(2)
        .map_or("flat_map", |s| s.as_str())
        .parse()
        .map_err(anyhow::Error::msg)?;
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
