//! Pushes of the chair from the same start with different seeds, drawn as an SVG (the
//! spread the unknown caster angles cause), and the spread and parallel speed-up measured.
//!
//! ```text
//! cargo run --release -p exp-sim --example spread -- draw docs/sim-spread.svg [N=12]
//! cargo run --release -p exp-sim --example spread -- stats [N=200]
//! cargo run --release -p exp-sim --example spread -- speedup [N=400]
//! ```

use std::fmt::Write as _;
use std::time::Instant;

use exp_core::{Global, Object, Se2, Welford, World as _};
use exp_sim::{ObjectSpec, PushSpec, SimConfig, SimWorld, par_map_seeds, push_many, run_push};

type Res<T> = Result<T, Box<dyn std::error::Error>>;

fn main() -> Res<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let chair = ObjectSpec::resolve("chair")?;
    let cfg = SimConfig::default();
    let push = PushSpec::default(); // 3 s at 0.3 m/s through the centre, then coast to rest
    let arg = |i: usize, d: usize| args.get(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    match args.first().map(String::as_str) {
        Some("draw") => {
            let path = args.get(1).ok_or("draw needs an output path")?;
            draw(&chair, &cfg, &push, path, arg(2, 12))
        }
        Some("stats") => stats(&chair, &cfg, &push, arg(1, 200)),
        Some("speedup") => speedup(&chair, &cfg, &push, arg(1, 400)),
        _ => Err("usage: spread draw PATH [N] | stats [N] | speedup [N]".into()),
    }
}

fn stats(chair: &ObjectSpec, cfg: &SimConfig, push: &PushSpec, n: usize) -> Res<()> {
    let outs = push_many(chair, None, cfg, &Se2::identity(), push, 1, n)?;
    let mut w = Welford::new();
    for o in &outs {
        w.push(&o.object_final);
    }
    let (m, c) = (w.mean(), w.covariance());
    println!(
        "chair, {n} pushes of {} s at {} m/s through the centre, random caster angles: \
         advance {:.3} m (std {:.1} cm), lateral std {:.1} cm, yaw std {:.2} deg, all settled: {}",
        push.duration_secs,
        push.speed_mps,
        m[0],
        100.0 * c[(0, 0)].sqrt(),
        100.0 * c[(1, 1)].sqrt(),
        c[(2, 2)].sqrt().to_degrees(),
        outs.iter().all(|o| o.settled)
    );
    Ok(())
}

fn speedup(chair: &ObjectSpec, cfg: &SimConfig, push: &PushSpec, n: usize) -> Res<()> {
    let time = |threads: usize| -> Res<f64> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()?;
        let t = Instant::now();
        pool.install(|| push_many(chair, None, cfg, &Se2::identity(), push, 3, n))?;
        Ok(t.elapsed().as_secs_f64())
    };
    let mut one = Vec::new();
    let mut two = Vec::new();
    for _ in 0..5 {
        one.push(time(1)?);
        two.push(time(2)?);
    }
    one.sort_by(f64::total_cmp);
    two.sort_by(f64::total_cmp);
    println!(
        "{n} pushes: 1 thread {:.3} s, 2 threads {:.3} s (medians of 5): speed-up {:.2}x",
        one[2],
        two[2],
        one[2] / two[2]
    );
    Ok(())
}

/// Object trajectories (observed every 20 ms) and the final pose of `n` seeded pushes.
fn runs(
    chair: &ObjectSpec,
    cfg: &SimConfig,
    push: &PushSpec,
    n: usize,
) -> Vec<Res<Vec<Se2<Global, Object>>>> {
    par_map_seeds(7, n, |_, seed| {
        let mut w = SimWorld::new(chair, None, cfg.clone(), seed)?;
        let mut track = Vec::new();
        run_push(&mut w, push, |s| track.push(s.object))?;
        track.push(w.observe().object);
        Ok(track)
    })
    .into_iter()
    .map(|r: Result<_, exp_sim::Error>| r.map_err(Into::into))
    .collect()
}

#[allow(clippy::too_many_lines)] // one SVG, written top to bottom
fn draw(chair: &ObjectSpec, cfg: &SimConfig, push: &PushSpec, path: &str, n: usize) -> Res<()> {
    let tracks = runs(chair, cfg, push, n)
        .into_iter()
        .collect::<Res<Vec<_>>>()?;
    let (x0, x1, y0, y1) = (-1.0, 2.0, -0.75, 0.75);
    let s = 320.0; // px per metre
    let (wpx, hpx) = ((x1 - x0) * s, (y1 - y0) * s + 60.0);
    let px = |x: f64, y: f64| ((x - x0) * s, (y1 - y) * s);
    let outline = |pose: &Se2<Global, Object>, pts: &[[f64; 2]]| {
        pts.iter()
            .map(|p| {
                let q = pose.transform_point(&exp_core::na::Point2::new(p[0], p[1]));
                let (a, b) = px(q.x, q.y);
                format!("{a:.1},{b:.1}")
            })
            .collect::<Vec<_>>()
            .join(" ")
    };
    let mut svg = String::new();
    writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{wpx:.0}" height="{hpx:.0}" viewBox="0 0 {wpx:.0} {hpx:.0}" font-family="sans-serif" font-size="14">"#
    )?;
    writeln!(svg, r#"<rect width="100%" height="100%" fill="white"/>"#)?;
    // 0.5 m grid.
    let mut g = x0;
    while g <= x1 + 1e-9 {
        let (a, _) = px(g, 0.0);
        writeln!(
            svg,
            r##"<line x1="{a:.1}" y1="0" x2="{a:.1}" y2="{:.1}" stroke="#eee"/>"##,
            (y1 - y0) * s
        )?;
        writeln!(
            svg,
            r##"<text x="{:.1}" y="{:.1}" fill="#999" font-size="11">{g:.1} m</text>"##,
            a + 2.0,
            (y1 - y0) * s - 4.0
        )?;
        g += 0.5;
    }
    let parts = chair.footprint.outlines();
    let start = tracks[0][0];
    for p in &parts {
        writeln!(
            svg,
            r##"<polygon points="{}" fill="#ddd" stroke="#555" stroke-width="1.5"/>"##,
            outline(&start, p)
        )?;
    }
    let colours = [
        "#1f77b4", "#d62728", "#2ca02c", "#9467bd", "#ff7f0e", "#17becf", "#8c564b", "#e377c2",
        "#7f7f7f", "#bcbd22",
    ];
    let mut stats = Welford::new();
    for (k, track) in tracks.iter().enumerate() {
        let c = colours[k % colours.len()];
        let line = track
            .iter()
            .map(|p| {
                let (a, b) = px(p.x(), p.y());
                format!("{a:.1},{b:.1}")
            })
            .collect::<Vec<_>>()
            .join(" ");
        writeln!(
            svg,
            r#"<polyline points="{line}" fill="none" stroke="{c}" stroke-width="1.5"/>"#
        )?;
        let fin = track[track.len() - 1];
        stats.push(&fin);
        for p in &parts {
            writeln!(
                svg,
                r#"<polygon points="{}" fill="{c}" fill-opacity="0.08" stroke="{c}" stroke-width="1"/>"#,
                outline(&fin, p)
            )?;
        }
        // Heading tick on the final pose.
        let (a, b) = px(fin.x(), fin.y());
        let tip = fin.transform_point(&exp_core::na::Point2::new(0.33, 0.0));
        let (ta, tb) = px(tip.x, tip.y);
        writeln!(
            svg,
            r#"<line x1="{a:.1}" y1="{b:.1}" x2="{ta:.1}" y2="{tb:.1}" stroke="{c}" stroke-width="2"/>"#
        )?;
    }
    let (m, cov) = (stats.mean(), stats.covariance());
    writeln!(
        svg,
        r#"<text x="10" y="{:.0}">chair, {n} seeds: {} s push at {} m/s through the centre from random caster angles, then coast to rest.</text>"#,
        (y1 - y0) * s + 22.0,
        push.duration_secs,
        push.speed_mps
    )?;
    writeln!(
        svg,
        r#"<text x="10" y="{:.0}">mean advance {:.2} m; std: along {:.1} cm, lateral {:.1} cm, yaw {:.1} deg. Grey: start footprint; colours: object paths and final footprints.</text>"#,
        (y1 - y0) * s + 44.0,
        m[0],
        100.0 * cov[(0, 0)].sqrt(),
        100.0 * cov[(1, 1)].sqrt(),
        cov[(2, 2)].sqrt().to_degrees()
    )?;
    writeln!(svg, "</svg>")?;
    std::fs::write(path, svg)?;
    println!("wrote {path}");
    Ok(())
}
