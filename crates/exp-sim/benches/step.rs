//! Criterion benchmark of the dynamics step: the chair pushed by the robot (in contact)
//! through the 30-obstacle bench map at 1 ms. `cargo bench -p exp-sim`.
#![allow(missing_docs, clippy::unwrap_used)] // a benchmark setup failure should panic

use criterion::{Criterion, criterion_group, criterion_main};
use exp_sim::bench::bench_world;
use exp_sim::{ObjectSpec, SimConfig};

fn step(c: &mut Criterion) {
    let mut g = c.benchmark_group("step");
    g.sample_size(20);
    for name in ["chair", "shopping-cart"] {
        let spec = ObjectSpec::resolve(name).unwrap();
        // 1000 steps (1 s simulated) per iteration from a world already in contact; the
        // world is rebuilt every 5 s of pushing so the robot stays in the corridor.
        let fresh = || bench_world(&spec, SimConfig::default(), 1).unwrap();
        let mut w = fresh();
        g.bench_function(format!("{name}_1000_steps_in_contact"), |b| {
            b.iter(|| {
                if w.time_secs() > 5.0 {
                    w = fresh();
                }
                w.step_n(1000);
            });
        });
    }
    g.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
