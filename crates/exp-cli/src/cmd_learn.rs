//! `exp learn`: self-explore an object in the simulator and save its experience library.

use std::path::PathBuf;
use std::time::Instant;

use anyhow::Context as _;
use clap::Args;
use exp_behave::explore::{ExploreConfig, planned_runs};
use exp_sim::{ObjectSpec, SimConfig};

use crate::progress;

/// Learn an experience library by pushing an object in the simulator.
///
/// Pushes the object from `--directions` directions for each duration (straight) and with
/// two turning profiles, records each push, replays it `--replays` times from the same
/// relative start with unknown caster angles, and keeps the Welford statistics of where the
/// object came to rest.
///
/// Example: `exp learn --object chair --out chair.mcap --seed 1`
#[derive(Debug, Args)]
pub struct LearnArgs {
    /// Object: a built-in name (chair, tray-cart, shopping-cart, stool) or an object file.
    #[arg(long)]
    object: String,
    /// Where to write the library (MCAP); written crash-safely.
    #[arg(long)]
    out: PathBuf,
    /// Seed of every random choice (caster angles, friction, noise).
    #[arg(long, default_value_t = 1)]
    seed: u64,
    /// Replays per new sequence.
    #[arg(long, default_value_t = ExploreConfig::default().replays)]
    replays: usize,
    /// Push directions around the object.
    #[arg(long, default_value_t = ExploreConfig::default().directions)]
    directions: usize,
    /// Print a JSON summary (and no progress bar).
    #[arg(long)]
    json: bool,
}

pub fn run(a: &LearnArgs) -> anyhow::Result<()> {
    let spec = ObjectSpec::resolve(&a.object)?;
    anyhow::ensure!(a.replays >= 1, "--replays must be at least 1");
    anyhow::ensure!(a.directions >= 1, "--directions must be at least 1");
    let cfg = ExploreConfig {
        replays: a.replays,
        directions: a.directions,
        ..ExploreConfig::default()
    };
    let sim = SimConfig::default();
    let pb = progress::bar(planned_runs(&cfg) as u64, "learning", a.json);
    let started = Instant::now();
    let (library, ex) = exp_lab::learn::learn(&spec, &sim, &cfg, a.seed, &|n| pb.inc(n as u64))?;
    pb.finish_and_clear();
    let wall = started.elapsed().as_secs_f64();
    exp_store::save_library(&a.out, &library)
        .with_context(|| format!("cannot save {}", a.out.display()))?;
    if a.json {
        let v = serde_json::json!({
            "object": spec.name, "out": a.out, "seed": a.seed, "experiences": library.experiences.len(),
            "pushes_tried": ex.pushes_tried, "discarded_no_motion": ex.discarded_no_motion,
            "unsettled_runs": ex.unsettled_runs, "replays": a.replays,
            "sim_secs": ex.world_secs, "wall_secs": wall,
        });
        outln!("{v}");
    } else {
        outln!(
            "learned {} experiences for {} from {} pushes x {} replays ({:.0} s simulated in {:.1} s) -> {}",
            library.experiences.len(),
            spec.name,
            ex.pushes_tried,
            a.replays,
            ex.world_secs,
            wall,
            a.out.display()
        );
        if ex.discarded_no_motion > 0 {
            outln!(
                "  {} pushes left out: the object barely moved",
                ex.discarded_no_motion
            );
        }
    }
    Ok(())
}
