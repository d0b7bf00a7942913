//! Closed-loop rate of the paper tracking scenario (for profiling): `cargo run --release -p runtime --example closed_loop_rate`.
fn main() {
    for _ in 0..5 {
        let r = runtime::app::bench::tracking_rate(runtime::maps::Impl::Auto).unwrap();
        println!("sim_seconds_per_wall_second={r:.0}");
    }
}
