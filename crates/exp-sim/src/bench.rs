//! The benchmark scenario behind `exp sim bench` and `cargo bench -p exp-sim`: the object
//! pushed by the robot, in contact the whole time, through a 16 m x 16 m map with 30
//! obstacles (ten of them lining the push corridor, close enough to stay on the
//! broad-phase candidate lists).

use std::time::Instant;

use exp_core::{Action, Global, Map, Object, Obstacle, Se2, World};
use serde::Serialize;

use crate::config::SimConfig;
use crate::error::Result;
use crate::push::{PushSpec, start_pose};
use crate::spec::ObjectSpec;
use crate::world::SimWorld;

/// The benchmark map: bounds 16 m x 16 m, 10 boxes along the corridor y = 8 (inner edges
/// 0.65 m from its centre line), 10 discs and 10 triangles elsewhere.
#[must_use]
pub fn bench_map() -> Map {
    let mut obstacles = Vec::with_capacity(30);
    for k in 0..5 {
        let x = 2.5 + f64::from(k);
        for y in [8.0 - 0.85, 8.0 + 0.85] {
            obstacles.push(Obstacle::Box {
                center: [x, y],
                size: [0.4, 0.4],
                yaw: 0.0,
            });
        }
    }
    for k in 0..10 {
        let x = 1.0 + 1.4 * f64::from(k);
        obstacles.push(Obstacle::Circle {
            center: [x, if k % 2 == 0 { 3.0 } else { 13.0 }],
            radius: 0.3,
        });
        let (px, py) = (x, if k % 2 == 0 { 11.0 } else { 5.0 });
        obstacles.push(Obstacle::Polygon {
            points: vec![[px - 0.3, py - 0.2], [px + 0.3, py - 0.2], [px, py + 0.3]],
        });
    }
    Map {
        name: "bench".into(),
        bounds: exp_core::Bounds {
            min: [0.0, 0.0],
            max: [16.0, 16.0],
        },
        obstacles,
    }
}

/// A world for the benchmark: the object at (2, 8) facing +x and the robot already in
/// contact behind it, driving at 0.3 m/s along +x.
pub fn bench_world(spec: &ObjectSpec, cfg: SimConfig, seed: u64) -> Result<SimWorld> {
    let map = bench_map();
    let mut w = SimWorld::new(spec, Some(&map), cfg, seed)?;
    let object = Se2::<Global, Object>::new(2.0, 8.0, 0.0)?;
    w.set_object_pose(&object)?;
    let push = PushSpec {
        gap_m: 0.0,
        ..PushSpec::default()
    };
    let robot = start_pose(&w, &object, &push)?;
    w.set_robot_pose(&robot)?;
    w.command(Action::new(push.speed_mps, 0.0, 0.0)?);
    // Get up to speed and into contact before timing.
    w.advance(0.5)?;
    Ok(w)
}

/// What `exp sim bench` prints.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct BenchReport {
    /// The dynamics step, seconds.
    pub dt_secs: f64,
    /// Simulated seconds timed.
    pub sim_secs: f64,
    /// Wall-clock seconds.
    pub wall_secs: f64,
    /// Dynamics steps per wall-clock second.
    pub steps_per_sec: f64,
    /// Simulated seconds per wall-clock second.
    pub real_time_factor: f64,
    /// Fraction of the timed steps with robot-object contact rows.
    pub contact_fraction: f64,
    /// Collision events during the timed run.
    pub collisions: usize,
    /// Obstacles in the map.
    pub obstacles: usize,
}

/// Times `sim_secs` of the benchmark scenario on the calling thread.
pub fn run_bench(
    spec: &ObjectSpec,
    cfg: SimConfig,
    sim_secs: f64,
    seed: u64,
) -> Result<BenchReport> {
    let mut w = bench_world(spec, cfg, seed)?;
    let dt = w.config().dt_secs;
    let steps = (sim_secs / dt).round().max(1.0) as u64;
    let events0 = w.collision_count();
    // Count contact steps in chunks of 100 steps, so the check costs nothing measurable.
    let chunk = 100;
    let (mut done, mut contact_chunks, mut chunks) = (0, 0u64, 0u64);
    let start = Instant::now();
    while done < steps {
        let n = chunk.min(steps - done);
        w.step_n(n);
        done += n;
        chunks += 1;
        if w.contacts().iter().any(|c| c.obstacle.is_none()) {
            contact_chunks += 1;
        }
    }
    let wall = start.elapsed().as_secs_f64();
    let sim = steps as f64 * dt;
    Ok(BenchReport {
        dt_secs: dt,
        sim_secs: sim,
        wall_secs: wall,
        steps_per_sec: steps as f64 / wall,
        real_time_factor: sim / wall,
        contact_fraction: contact_chunks as f64 / chunks as f64,
        collisions: w.collision_count() - events0,
        obstacles: bench_map().obstacles.len(),
    })
}
