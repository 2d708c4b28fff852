//! `exp map check MAP`: validate a map file and summarise it.

use std::path::PathBuf;

use anyhow::Context as _;
use clap::{Args, Subcommand};
use exp_core::{Map, Obstacle};

/// Map files (`fixtures/maps/*.toml`).
#[derive(Debug, Args)]
pub struct MapArgs {
    #[command(subcommand)]
    command: MapCommand,
}

#[derive(Debug, Subcommand)]
enum MapCommand {
    /// Parse and validate a map; print its size and obstacle counts.
    ///
    /// Example: `exp map check fixtures/maps/office.toml --json`
    Check {
        /// The map file.
        map: PathBuf,
        /// Print JSON instead of text.
        #[arg(long)]
        json: bool,
    },
}

pub fn run(args: MapArgs) -> anyhow::Result<()> {
    match args.command {
        MapCommand::Check { map, json } => {
            let m = Map::load(&map).context("cannot load the map")?;
            let count = |f: fn(&Obstacle) -> bool| m.obstacles.iter().filter(|o| f(o)).count();
            let boxes = count(|o| matches!(o, Obstacle::Box { .. }));
            let circles = count(|o| matches!(o, Obstacle::Circle { .. }));
            let polygons = count(|o| matches!(o, Obstacle::Polygon { .. }));
            let size = [
                m.bounds.max[0] - m.bounds.min[0],
                m.bounds.max[1] - m.bounds.min[1],
            ];
            if json {
                let v = serde_json::json!({
                    "name": m.name, "size_m": size, "obstacles": m.obstacles.len(),
                    "boxes": boxes, "circles": circles, "polygons": polygons,
                });
                outln!("{v}");
            } else {
                outln!(
                    "{}: {:.1} m x {:.1} m, {} obstacles ({boxes} boxes, {circles} circles, {polygons} polygons)",
                    m.name,
                    size[0],
                    size[1],
                    m.obstacles.len()
                );
            }
            Ok(())
        }
    }
}
