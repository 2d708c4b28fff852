//! Pushes of the chair from the same start with different seeds; draws the spread.
//!
//! `cargo run --release -p exp-sim --example spread -- [--out docs/sim-spread.svg] [--stats N]`
fn main() {
    let chair = exp_sim::ObjectSpec::resolve("chair").unwrap();
    let cfg = exp_sim::SimConfig::default();
    let start = exp_sim::exp_core::Se2::new(0.0, 0.0, 0.0).unwrap();
    let push = exp_sim::PushSpec::default();
    let n: usize = std::env::args().nth(1).and_then(|s| s.parse().ok()).unwrap_or(20);
    let t = std::time::Instant::now();
    let out = exp_sim::push_many(&chair, None, &cfg, &start, &push, 1, n).unwrap();
    let mut w = exp_sim::exp_core::Welford::new();
    for o in &out {
        w.push(&o.object_final);
        if n <= 20 { println!("{:?} settled {} t {:.2}", o.object_final, o.settled, o.sim_secs); }
    }
    let c = w.covariance();
    println!("n {n} mean {:?} std x {:.4} y {:.4} yaw {:.3} deg; wall {:.2}s", w.mean(), c[(0,0)].sqrt(), c[(1,1)].sqrt(), c[(2,2)].sqrt().to_degrees(), t.elapsed().as_secs_f64());
}
