//! # exp-viz
//!
//! Pictures for experience-based push-manipulation: maps with planned and executed pushes in
//! the style of the paper's Figure 4 (SVG, and PNG through resvg), and simple charts for
//! benchmark reports.
//!
//! ```
//! use exp_core::{Footprint, Global, Map, Object, Se2};
//! use exp_viz::{Scene, Style};
//!
//! let map = Map::from_toml_str("name = \"m\"\n[bounds]\nmin = [0.0, 0.0]\nmax = [4.0, 3.0]\n")?;
//! let mut scene = Scene::of_map(&map, 50.0);
//! let chair = Footprint::circle(0.33)?;
//! scene.footprint(&chair, &Se2::<Global, Object>::new(1.0, 1.5, 0.0)?, &Style::filled("#4a90d9", "#1d4e89", 0.5));
//! let svg = scene.to_svg();
//! assert!(svg.starts_with("<svg") && svg.contains("<polygon"));
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod chart;
pub mod draw;
mod error;
mod png;
mod scene;

pub use error::{Error, Result};
pub use png::svg_to_png;
pub use scene::{Scene, Style, escape};

/// Writes `svg` to `path`, and a PNG of it next to it when `png` is true (same name,
/// `.png`). Written through a temporary file and renamed, so a reader never sees half a file.
pub fn write_svg(path: &std::path::Path, svg: &str, png: bool) -> Result<()> {
    write_atomic(path, svg.as_bytes())?;
    if png {
        let bytes = svg_to_png(svg, 1.0)?;
        write_atomic(&path.with_extension("png"), &bytes)?;
    }
    Ok(())
}

fn write_atomic(path: &std::path::Path, bytes: &[u8]) -> Result<()> {
    let io = |source| Error::Io {
        path: path.to_owned(),
        source,
    };
    let tmp = path.with_extension(format!(
        "{}.tmp",
        path.extension().and_then(|e| e.to_str()).unwrap_or("out")
    ));
    std::fs::write(&tmp, bytes).map_err(io)?;
    std::fs::rename(&tmp, path).map_err(io)
}
