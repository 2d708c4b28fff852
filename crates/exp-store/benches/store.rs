//! Benchmarks: opening libraries of 1k to 10k experiences, and importing a ROS 2 log of a
//! few hundred MB (generated here, not committed).
//!
//! `cargo bench -p exp-store --bench store` (add `-- open` or `-- import` for one group).
//! `EXP_BENCH_LOG_MB` sets the log size (default 300).

// A benchmark is a test-like program: a failure should stop it loudly.
#![allow(clippy::unwrap_used)]

use std::path::PathBuf;
use std::time::Duration;

use criterion::{BenchmarkId, Criterion, Throughput, criterion_group, criterion_main};
use exp_store::log::LogTopics;
use exp_store::{ImportOptions, import_log, load_library, save_library};

#[path = "../tests/it/common.rs"]
mod common;

fn dir() -> PathBuf {
    let d = std::env::temp_dir().join(format!("exp-store-bench-{}", std::process::id()));
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn open(c: &mut Criterion) {
    let d = dir();
    let mut g = c.benchmark_group("open_library");
    g.sample_size(20);
    for n in [1_000usize, 3_000, 10_000] {
        let path = d.join(format!("lib-{n}.mcap"));
        save_library(&path, &common::library(n, 40, 1)).unwrap();
        let bytes = std::fs::metadata(&path).unwrap().len();
        eprintln!("library of {n} experiences x 40 samples: {bytes} bytes");
        g.throughput(Throughput::Elements(n as u64));
        g.bench_with_input(BenchmarkId::from_parameter(n), &path, |b, p| {
            b.iter(|| load_library(p).unwrap());
        });
    }
    g.finish();
    let _ = std::fs::remove_dir_all(&d);
}

fn import(c: &mut Criterion) {
    let target_mb: f64 = std::env::var("EXP_BENCH_LOG_MB")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300.0);
    let d = dir();
    let path = d.join("bag.mcap");
    // About 1.8 kB of compressed log per push cycle second at these rates; grow the number
    // of pushes until the file is big enough.
    let spec = common::LogSpec {
        robot_hz: 50.0,
        object_hz: 120.0,
        command_hz: 20.0,
        ..common::LogSpec::default()
    };
    let base = common::repeated_pushes(1, 3);
    let mut pushes = Vec::new();
    let mut size_mb = 0.0;
    let mut cycles = 64;
    while size_mb < target_mb {
        while pushes.len() < cycles * base.len() {
            pushes.extend_from_slice(&base);
        }
        let scenario = common::Scenario::new([0.0, 0.0, 0.0], pushes.clone(), 1.5);
        common::write_ros2(&path, &scenario, &spec, &LogTopics::default());
        size_mb = std::fs::metadata(&path).unwrap().len() as f64 / 1e6;
        eprintln!(
            "generated ROS 2 log: {:.0} s, {} pushes, {size_mb:.1} MB",
            scenario.duration_secs(),
            pushes.len()
        );
        cycles = ((cycles as f64) * (target_mb / size_mb) * 1.05).ceil() as usize;
    }
    let bytes = std::fs::metadata(&path).unwrap().len();
    let mut opts = ImportOptions::new();
    opts.object = Some("tray-cart".into());
    opts.object_footprint = Some(exp_core::Footprint::rectangle(0.8, 0.5).unwrap());
    opts.robot_footprint = Some(exp_core::Footprint::circle(0.25).unwrap());
    let r = import_log(&path, &opts).unwrap().report;
    eprintln!(
        "import: {} pushes found, {} experiences, {} skipped",
        r.pushes_found,
        r.experiences_written,
        r.skipped.len()
    );
    let mut g = c.benchmark_group("import_ros2");
    g.sample_size(10);
    g.measurement_time(Duration::from_secs(20));
    g.throughput(Throughput::Bytes(bytes));
    g.bench_function(
        BenchmarkId::from_parameter(format!("{:.0}MB", bytes as f64 / 1e6)),
        |b| {
            b.iter(|| import_log(&path, &opts).unwrap());
        },
    );
    g.finish();
    let _ = std::fs::remove_dir_all(&d);
}

criterion_group!(benches, open, import);
criterion_main!(benches);
