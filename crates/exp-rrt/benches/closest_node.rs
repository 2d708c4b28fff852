//! Closest-node query (Eq. 3, exact) at 1k, 10k and 33,750 nodes spread over the map, and
//! at 1k and 10k nodes bunched in a 1 m square with samples all over the map (a stuck
//! search's tree: distance hardly tells the nodes apart, headings must).
//!
//! `cargo bench -p exp-rrt --bench closest_node`

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use exp_core::rng::{DetRng, rng_from_seed};
use exp_core::{Bounds, Global, Object, Se2};
use exp_rrt::index::SimilarityIndex;
use rand::RngExt as _;

/// A pose with its position uniform in `[lo, hi)` squared and any heading.
fn pose(rng: &mut DetRng, lo: f64, hi: f64) -> Se2<Global, Object> {
    Se2::new_unchecked(
        rng.random_range(lo..hi),
        rng.random_range(lo..hi),
        rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
    )
}

fn bench(c: &mut Criterion) {
    let bounds = Bounds {
        min: [0.0, 0.0],
        max: [15.0, 15.0],
    };
    let d_max = 15.0 * 2f64.sqrt();
    // (group, node counts, seed offset, the square the nodes lie in); samples anywhere.
    let cases: [(&str, &[usize], u64, [f64; 2]); 2] = [
        ("closest_node", &[1_000, 10_000, 33_750], 0, [0.0, 15.0]),
        ("closest_node_clustered", &[1_000, 10_000], 7, [7.0, 8.0]),
    ];
    for (name, counts, offset, [lo, hi]) in cases {
        let mut group = c.benchmark_group(name);
        for &n in counts {
            let mut rng = rng_from_seed(n as u64 + offset);
            let mut index = SimilarityIndex::<Global, Object>::new(&bounds, d_max);
            for _ in 0..n {
                index.insert(&pose(&mut rng, lo, hi));
            }
            let samples: Vec<_> = (0..1024).map(|_| pose(&mut rng, 0.0, 15.0)).collect();
            let mut k = 0;
            group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
                b.iter(|| {
                    k = (k + 1) % samples.len();
                    index.closest(&samples[k])
                });
            });
        }
        group.finish();
    }
}

criterion_group!(benches, bench);
criterion_main!(benches);
