//! SVG to PNG with resvg, using the system's fonts for text.

use std::sync::{Arc, OnceLock};

use resvg::{tiny_skia, usvg};

use crate::error::{Error, Result};

fn fontdb() -> Arc<usvg::fontdb::Database> {
    static DB: OnceLock<Arc<usvg::fontdb::Database>> = OnceLock::new();
    DB.get_or_init(|| {
        let mut db = usvg::fontdb::Database::new();
        db.load_system_fonts();
        db.set_sans_serif_family("DejaVu Sans");
        Arc::new(db)
    })
    .clone()
}

/// Renders an SVG document to PNG bytes at `scale` (1.0 = the SVG's pixel size).
/// Text uses the system fonts; without any installed, labels are left out.
pub fn svg_to_png(svg: &str, scale: f32) -> Result<Vec<u8>> {
    let opt = usvg::Options {
        fontdb: fontdb(),
        ..usvg::Options::default()
    };
    let tree = usvg::Tree::from_str(svg, &opt).map_err(|e| Error::Svg {
        reason: e.to_string(),
    })?;
    let size = tree
        .size()
        .to_int_size()
        .scale_by(scale)
        .ok_or(Error::Svg {
            reason: "empty picture".into(),
        })?;
    let mut pixmap = tiny_skia::Pixmap::new(size.width(), size.height()).ok_or(Error::Svg {
        reason: format!("cannot allocate {}x{} pixels", size.width(), size.height()),
    })?;
    resvg::render(
        &tree,
        tiny_skia::Transform::from_scale(scale, scale),
        &mut pixmap.as_mut(),
    );
    pixmap.encode_png().map_err(|e| Error::Svg {
        reason: e.to_string(),
    })
}
