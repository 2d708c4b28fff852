//! The scenario of `exp demo`: the chair across the built-in office map.

use exp_core::{Global, Map, Object, Se2};

use crate::error::Result;

/// The office map (`fixtures/maps/office.toml`), built into the binary.
pub const OFFICE_MAP: &str = include_str!("../../../fixtures/maps/office.toml");

/// The demo's object.
pub const OBJECT: &str = "chair";

/// The demo's start and goal poses in the office map: from one corner of the room to the
/// other, between the desk clusters, 12 m apart.
#[must_use]
pub fn start_goal() -> (Se2<Global, Object>, Se2<Global, Object>) {
    (
        Se2::new_unchecked(1.5, 6.0, 0.0),
        Se2::new_unchecked(13.0, 9.5, std::f64::consts::FRAC_PI_2),
    )
}

/// The office map, parsed.
pub fn office_map() -> Result<Map> {
    Ok(Map::from_toml_str(OFFICE_MAP)?)
}
