//! Behaviour 9 (bitwise repeatability, O(h) convergence), the spread from unknown caster
//! angles, and parallel runs that do not depend on the thread count.

use exp_core::{Global, Object, Se2, Welford};
use exp_sim::{ObjectSpec, PushOutcome, PushSpec, SimConfig, SimWorld, push_many, push_once};

fn bits(o: &PushOutcome) -> Vec<u64> {
    let mut v: Vec<u64> = o
        .object_final
        .to_array()
        .iter()
        .chain(o.robot_final.to_array().iter())
        .map(|x| x.to_bits())
        .collect();
    v.push(o.sim_secs.to_bits());
    v.push(o.collisions.len() as u64);
    v
}

fn room() -> exp_core::Map {
    exp_core::Map::from_toml_str(
        "name = \"room\"\n[bounds]\nmin = [-1.5, -1.5]\nmax = [1.6, 1.5]\n\
         [[obstacles]]\nkind = \"circle\"\ncenter = [1.0, 0.9]\nradius = 0.3\n",
    )
    .unwrap()
}

#[test]
fn same_seed_same_bits_different_seed_different_run() {
    // With noise, friction variation, obstacles and wall contacts all on.
    let spec = ObjectSpec::resolve("chair").unwrap();
    let mut cfg = SimConfig::default();
    cfg.observation_noise.position_std_m = 0.005;
    cfg.observation_noise.yaw_std_rad = 0.01;
    let push = PushSpec {
        offset_m: 0.1,
        speed_mps: 0.5,
        ..PushSpec::default()
    };
    let map = room();
    let run = |seed| push_once(&spec, Some(&map), &cfg, &Se2::identity(), &push, seed).unwrap();
    let a = run(11);
    let b = run(11);
    assert_eq!(bits(&a), bits(&b));
    assert_eq!(a.collisions, b.collisions);
    assert!(!a.collisions.is_empty(), "the run should hit the walls");
    assert_ne!(bits(&a), bits(&run(12)));
}

#[test]
fn parallel_results_do_not_depend_on_the_thread_count() {
    let spec = ObjectSpec::resolve("stool").unwrap();
    let cfg = SimConfig::default();
    let push = PushSpec {
        duration_secs: 1.5,
        ..PushSpec::default()
    };
    let run = |threads| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| push_many(&spec, None, &cfg, &Se2::identity(), &push, 99, 6).unwrap())
    };
    let one: Vec<_> = run(1).iter().map(bits).collect();
    let two: Vec<_> = run(2).iter().map(bits).collect();
    assert_eq!(one, two);
    // Run i is exactly push_once with substream_seed(99, i).
    let third = push_once(
        &spec,
        None,
        &cfg,
        &Se2::identity(),
        &push,
        exp_core::rng::substream_seed(99, 2),
    )
    .unwrap();
    assert_eq!(one[2], bits(&third));
}

fn coast(dt_secs: f64) -> Se2<Global, Object> {
    let spec = ObjectSpec::resolve("chair").unwrap();
    let cfg = SimConfig {
        dt_secs,
        ..SimConfig::deterministic()
    };
    let mut w = SimWorld::new(&spec, None, cfg, 0).unwrap();
    super::park_robot(&mut w);
    w.set_caster_angles(&[0.3, -1.0, 2.0, 0.5, -2.5]).unwrap();
    w.set_object_velocity([0.5, 0.1], 0.3).unwrap();
    w.advance_by(1.0).unwrap();
    w.object_pose()
}

#[test]
fn halving_the_step_halves_the_error() {
    // Semi-implicit Euler with impulses is first order: the error against a fine reference
    // (h = 1/32 ms) halves when h halves. The log-log slope over h = 4 ... 0.25 ms must lie in
    // [0.8, 1.25] (a second-order scheme gives 2, a non-converging one 0).
    let reference = coast(1e-3 / 32.0);
    let hs = [4e-3, 2e-3, 1e-3, 5e-4, 2.5e-4];
    let err: Vec<f64> = hs
        .iter()
        .map(|&h| {
            let p = coast(h);
            p.distance(&reference) + 0.3 * p.angle_to(&reference)
        })
        .collect();
    let n = hs.len() as f64;
    let (lx, ly): (Vec<f64>, Vec<f64>) = hs.iter().zip(&err).map(|(h, e)| (h.ln(), e.ln())).unzip();
    let (mx, my) = (lx.iter().sum::<f64>() / n, ly.iter().sum::<f64>() / n);
    let slope = lx
        .iter()
        .zip(&ly)
        .map(|(x, y)| (x - mx) * (y - my))
        .sum::<f64>()
        / lx.iter().map(|x| (x - mx).powi(2)).sum::<f64>();
    assert!(
        (0.8..=1.25).contains(&slope),
        "errors {err:?}: slope {slope}"
    );
    assert!(err[2] < 1e-3, "error at 1 ms: {} m", err[2]);
}

#[test]
fn random_caster_angles_spread_the_outcome() {
    // The same push of the chair with different seeds ends in a spread of poses: non-zero
    // covariance, of the order of centimetres and degrees (not metres: pushes stay pushes).
    let spec = ObjectSpec::resolve("chair").unwrap();
    let cfg = SimConfig::deterministic(); // casters only: the spread comes from them alone
    let outs = push_many(
        &spec,
        None,
        &cfg,
        &Se2::identity(),
        &PushSpec::default(),
        5,
        16,
    )
    .unwrap();
    let mut w = Welford::new();
    for o in &outs {
        assert!(o.settled);
        w.push(&o.object_final);
    }
    let c = w.covariance();
    let (sy, syaw) = (c[(1, 1)].sqrt(), c[(2, 2)].sqrt());
    assert!(sy > 1e-3 && sy < 0.2, "lateral std {sy} m");
    assert!(syaw > 1e-3 && syaw < 0.3, "yaw std {syaw} rad");
    assert!(w.mean()[0] > 0.8, "mean advance {} m", w.mean()[0]);
}

#[test]
fn worlds_are_send() {
    fn send<T: Send>() {}
    send::<SimWorld>();
}
