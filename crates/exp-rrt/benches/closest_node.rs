//! Closest-node query (Eq. 3, exact) at 1k, 10k and 33,750 nodes spread over the map, and
//! at 1k and 10k nodes bunched in a 1 m square with samples all over the map (a stuck
//! search's tree: distance hardly tells the nodes apart, headings must).
//!
//! `cargo bench -p exp-rrt --bench closest_node`

use criterion::{BenchmarkId, Criterion, criterion_group, criterion_main};
use exp_core::rng::rng_from_seed;
use exp_core::{Bounds, Global, Object, Se2};
use exp_rrt::index::SimilarityIndex;
use rand::RngExt as _;

fn bench(c: &mut Criterion) {
    let bounds = Bounds {
        min: [0.0, 0.0],
        max: [15.0, 15.0],
    };
    let d_max = 15.0 * 2f64.sqrt();
    let mut group = c.benchmark_group("closest_node");
    for n in [1_000usize, 10_000, 33_750] {
        let mut rng = rng_from_seed(n as u64);
        let pose = |rng: &mut exp_core::rng::DetRng| {
            Se2::<Global, Object>::new_unchecked(
                rng.random_range(0.0..15.0),
                rng.random_range(0.0..15.0),
                rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
            )
        };
        let mut index = SimilarityIndex::<Global, Object>::new(&bounds, d_max);
        for _ in 0..n {
            index.insert(&pose(&mut rng));
        }
        let samples: Vec<_> = (0..1024).map(|_| pose(&mut rng)).collect();
        let mut k = 0;
        group.bench_with_input(BenchmarkId::from_parameter(n), &n, |b, _| {
            b.iter(|| {
                k = (k + 1) % samples.len();
                index.closest(&samples[k])
            });
        });
    }
    group.finish();
    let mut group = c.benchmark_group("closest_node_clustered");
    for n in [1_000usize, 10_000] {
        let mut rng = rng_from_seed(n as u64 + 7);
        let mut index = SimilarityIndex::<Global, Object>::new(&bounds, d_max);
        for _ in 0..n {
            index.insert(&Se2::<Global, Object>::new_unchecked(
                rng.random_range(7.0..8.0),
                rng.random_range(7.0..8.0),
                rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
            ));
        }
        let samples: Vec<_> = (0..1024)
            .map(|_| {
                Se2::<Global, Object>::new_unchecked(
                    rng.random_range(0.0..15.0),
                    rng.random_range(0.0..15.0),
                    rng.random_range(-std::f64::consts::PI..std::f64::consts::PI),
                )
            })
            .collect();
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

criterion_group!(benches, bench);
criterion_main!(benches);
