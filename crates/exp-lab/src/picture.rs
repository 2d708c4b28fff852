//! Pictures of runs.

use std::path::Path;

use exp_core::{Global, Library, Map, Object, Se2};
use exp_viz::draw::{Executed, Figure, execution_scene};

use crate::error::Result;
use crate::run::RunOutcome;

/// Draws a run (plans, executed trajectories, re-plans) to `path` as SVG, and to PNG beside
/// it when `png` is set. `title` heads the picture; `notes` go under the legend.
#[allow(clippy::too_many_arguments)]
pub fn write_run_picture(
    path: &Path,
    map: &Map,
    library: &Library,
    start: Se2<Global, Object>,
    goal: Se2<Global, Object>,
    goal_tolerance_m: f64,
    outcome: &RunOutcome,
    title: &str,
    notes: &[String],
    png: bool,
) -> Result<()> {
    let fig = Figure {
        map,
        object: &library.object_footprint,
        robot: &library.robot_footprint,
        start,
        goal,
        goal_tolerance_m,
    };
    let executed = Executed {
        object: outcome.object_path(),
        robot: outcome.robot_path(),
        replans: outcome.replan_poses(),
    };
    let mut scene = execution_scene(&fig, &outcome.report.plans, &executed, title);
    for n in notes {
        scene.note(n.clone());
    }
    exp_viz::write_svg(path, &scene.to_svg(), png)?;
    Ok(())
}
