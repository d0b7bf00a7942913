//! The hot paths allocate nothing per call: the plant's derivative (Eq. 10 assembly and its
//! Cholesky solve, fixed-size for n <= 4 and dynamic above), the Eq. (3) force, and a DOP853
//! step with its rejected trials and dense output, counted by a global allocator wrapper after
//! one warm-up call.

use runtime::model::CartesianForce;
use runtime::model::ChainPlant;
use runtime::sim::{Dop853, Dop853Options};
use runtime::{PassiveLink, Robot};
use std::alloc::{GlobalAlloc, Layout, System};
use std::sync::atomic::{AtomicUsize, Ordering};

struct Counting;
static ALLOCATIONS: AtomicUsize = AtomicUsize::new(0);

// SAFETY: forwards every call to the system allocator unchanged; only counts.
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        System.alloc(layout)
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        System.dealloc(ptr, layout)
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        ALLOCATIONS.fetch_add(1, Ordering::SeqCst);
        System.realloc(ptr, layout, new_size)
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by `f` (the test runs on its own thread; other tests' threads may
/// allocate concurrently, so there is only one test in this file).
fn allocations(mut f: impl FnMut()) -> usize {
    let before = ALLOCATIONS.load(Ordering::SeqCst);
    f();
    ALLOCATIONS.load(Ordering::SeqCst) - before
}

#[test]
fn plant_and_force_do_not_allocate_per_call() {
    for n in 1..=6 {
        let links = (0..n)
            .map(|k| PassiveLink {
                mass: 1.0 + 0.1 * k as f64,
                com: 0.4,
                inertia: 0.05,
                spacing: None,
            })
            .collect();
        let robot = Robot::new(links, 9.81).unwrap();
        let mut plant = ChainPlant::from_robot(&robot);
        let mut force = CartesianForce::new(plant.clone(), Some([[1.0, 0.0], [0.0, 1.0]])).unwrap();
        let state: Vec<f64> = (0..2 * n + 4).map(|i| 0.1 * i as f64).collect();
        let mut ds = vec![0.0; 2 * n + 4];
        let (th, thd) = (&state[2..n + 2], &state[n + 4..]);
        plant.derivative(&state, [0.3, -0.2], &mut ds).unwrap();
        force.force(th, thd, [0.3, 9.0]).unwrap();
        let count = allocations(|| {
            for _ in 0..10 {
                plant.derivative(&state, [0.3, -0.2], &mut ds).unwrap();
                force.force(th, thd, [0.3, 9.0]).unwrap();
            }
        });
        assert_eq!(count, 0, "n = {n}: {count} allocations in 10 plant + force calls");
        // The counter works: the one-shot mass_matrix allocates its work space.
        let mut m = vec![0.0; n * n];
        assert!(allocations(|| plant.mass_matrix(th, &mut m).unwrap()) > 0);
    }
    dop853_steps_do_not_allocate();
}

/// DOP853 through a steep front (a forced oscillator whose forcing switches within ~0.03 s),
/// where the step control rejects trials: neither the accepted steps, the rejected trials nor
/// the dense output allocate. In the one test above: the counter is global.
fn dop853_steps_do_not_allocate() {
    let opts = Dop853Options {
        rtol: 1e-10,
        atol: 1e-12,
        ..Dop853Options::default()
    };
    let mut dp = Dop853::new(2, opts).unwrap();
    let mut f = |t: f64, y: &[f64], dy: &mut [f64]| -> runtime::Result<()> {
        dy[0] = y[1];
        dy[1] = -y[0] + 1e3 * (40.0 * (t - 1.0)).tanh();
        Ok(())
    };
    dp.start(&mut f, 0.0, &[1.0, 0.0], 2.0).unwrap();
    dp.step(&mut f, 2.0).unwrap();
    let mut out = [0.0; 2];
    dp.dense(&mut f, 0.5 * (dp.t_old() + dp.t()), &mut out).unwrap();
    let before = dp.stats();
    let count = allocations(|| {
        while dp.t() < 2.0 {
            dp.step(&mut f, 2.0).unwrap();
            dp.dense(&mut f, 0.5 * (dp.t_old() + dp.t()), &mut out).unwrap();
        }
    });
    let after = dp.stats();
    assert!(
        after.rejected > before.rejected,
        "the front rejects trials: {before:?} -> {after:?}"
    );
    assert!(out.iter().all(|v| v.is_finite()));
    assert_eq!(
        count,
        0,
        "{count} allocations in {} steps",
        after.accepted - before.accepted
    );
}
