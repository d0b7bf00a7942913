//! Criterion benchmarks: generic against checked generated for flat_map, state_to_flat, f, g,
//! the fused controller step and the closed-loop `track_step`, for every shipped n (the modules
//! `generated::for_each_module!` lists), on the same deterministic robots and regular states.
//! Run with `cargo bench -p runtime --bench maps`; `xynr bench` adds the raw emitted functions.

use criterion::{criterion_group, criterion_main, BenchmarkId, Criterion};
use runtime::app::bench::inputs;
use runtime::maps::{select, shipped, Impl};
use runtime::maps::{state_jet_len, TrackStep};
use runtime::{ControlOutput, FlatOutput};
use std::hint::black_box;

fn maps(c: &mut Criterion) {
    for &n in shipped() {
        let inp = inputs(n, 16, 0x5eed + n as u64).expect("benchmark inputs");
        for (label, which) in [("generic", Impl::Generic), ("generated", Impl::Generated)] {
            let mut m = select(&inp.robot, which).expect("shipped n");
            let mut fo = FlatOutput::new(n);
            let mut co = ControlOutput::new(n);
            let k = state_jet_len(n);
            let (mut jx, mut jy) = (vec![0.0; k], vec![0.0; k]);
            let mut g = c.benchmark_group(format!("n{n}"));
            // each iteration runs all 16 inputs; criterion reports time per iteration
            g.bench_function(BenchmarkId::new("flat_map", label), |b| {
                b.iter(|| {
                    for (cx, cy) in &inp.jets {
                        m.flat_map_into(black_box(&inp.sigma), black_box(cx), black_box(cy), &mut fo)
                            .unwrap();
                    }
                })
            });
            g.bench_function(BenchmarkId::new("state_to_flat", label), |b| {
                b.iter(|| {
                    for s in &inp.states {
                        m.state_to_flat_into(black_box(s), &mut jx, &mut jy).unwrap();
                    }
                })
            });
            g.bench_function(BenchmarkId::new("f", label), |b| {
                b.iter(|| inp.states.iter().map(|s| m.f(black_box(s)).unwrap()).sum::<f64>())
            });
            g.bench_function(BenchmarkId::new("g", label), |b| {
                b.iter(|| {
                    inp.states
                        .iter()
                        .map(|s| m.g(black_box(s), black_box([0.1, -0.2])).unwrap())
                        .sum::<f64>()
                })
            });
            g.bench_function(BenchmarkId::new("controller", label), |b| {
                b.iter(|| {
                    for s in &inp.states {
                        m.controller_into(black_box(s), black_box([0.1, -0.2]), &mut co)
                            .unwrap();
                    }
                })
            });
            let mut ts = TrackStep::new(n);
            let r = [&inp.reference[0][..], &inp.reference[1][..]];
            g.bench_function(BenchmarkId::new("track_step", label), |b| {
                b.iter(|| {
                    for s in &inp.states {
                        m.track_step_into(black_box(s), r, &inp.gains, &mut ts).unwrap();
                    }
                })
            });
            g.finish();
        }
    }
}

fn tracking_rate(c: &mut Criterion) {
    let mut g = c.benchmark_group("closed_loop");
    g.sample_size(10);
    for (label, which) in [("generic", Impl::Generic), ("generated", Impl::Generated)] {
        g.bench_function(BenchmarkId::new("paper_tracking_10s", label), |b| {
            b.iter(|| runtime::app::bench::tracking_rate(which).unwrap())
        });
    }
    g.finish();
}

criterion_group!(benches, maps, tracking_rate);
criterion_main!(benches);
