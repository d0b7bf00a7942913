//! `xynr bench`: generated against generic per function and n (interleaved), the closed loop's
//! rate under both integrators, and the integrators' work–precision.

use crate::app::bench;
use crate::app::bench::per_function::{self, Report};
use crate::app::report::work_precision;
use crate::maps::Impl;
use crate::sim::simulate::Method;
use anyhow::{Context, Result};
use std::path::PathBuf;

/// `xynr bench`.
#[derive(clap::Args)]
pub struct Args {
    /// A shorter run (under 30 s on two cores).
    #[arg(long)]
    pub quick: bool,
    /// Also draw the integrators' work–precision diagram into this PNG.
    #[arg(long)]
    pub plot: Option<PathBuf>,
    /// Also time CasADi's generated C for the flat map, from the libraries in this directory
    /// (`python3 python/bench/casadi_flat_map.py --out DIR` builds them; each formulation found,
    /// jtimes, leibniz, folded and folded_leibniz), in the same rounds.
    #[arg(long, value_name = "DIR")]
    pub casadi: Option<PathBuf>,
    /// Also time the emitted C flat map (`generated/c/xynr_nN.c`, compiled with `$CC` or `cc`
    /// at `-std=c99 -O3` into the target directory), checked bit for bit against the Rust first.
    #[arg(long)]
    pub c: bool,
    /// Only the per-function table (no closed loop, no work–precision).
    #[arg(long)]
    pub maps_only: bool,
}

/// Runs every benchmark and prints one `bench ...` line per measurement.
pub fn main(args: Args) -> Result<()> {
    let Args {
        quick,
        plot,
        casadi,
        c,
        maps_only,
    } = args;
    let with = per_function::Contestants {
        casadi: casadi.as_deref(),
        c,
    };
    // the rows are the output; the notes on the contestants go to stderr
    per_function::pairs(quick, with, |r| match r {
        Report::Row(r) => println!("{}", r.line()),
        Report::Note(note) => eprintln!("{note}"),
    })?;
    if maps_only {
        return Ok(());
    }
    // best of three, the two integrators interleaved so that machine load hits both alike
    let (mut adaptive, mut rk4) = (0f64, 0f64);
    for _ in 0..3 {
        adaptive = adaptive.max(bench::tracking_rate(Impl::Auto)?);
        rk4 = rk4.max(bench::tracking_rate_with(Impl::Auto, Method::Rk4)?);
    }
    println!("bench closed_loop n=2 method=adaptive sim_seconds_per_wall_second={adaptive:.0}");
    println!("bench closed_loop n=2 method=rk4 dt=0.001 sim_seconds_per_wall_second={rk4:.0}");
    let wp = bench::work_precision::integrate(quick, |r| println!("{}", r.line()))?;
    if let Some(path) = plot {
        work_precision::draw(&wp, &path).with_context(|| format!("cannot draw {}", path.display()))?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
