//! Shared fixtures.

use exp_core::{Library, Map};
use exp_rrt::synthetic::{KinematicSpec, kinematic_library};

/// The shipped maps directory.
pub fn maps_dir() -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../fixtures/maps")
}

/// The six shipped maps, sorted by name.
pub fn shipped_maps() -> Vec<Map> {
    Map::files_in(maps_dir())
        .unwrap()
        .iter()
        .map(|p| Map::load(p).unwrap())
        .collect()
}

/// The synthetic chair library.
pub fn library() -> Library {
    kinematic_library(&KinematicSpec::default())
}

/// A small map: 8 m x 6 m with a wall that leaves a gap at the top, and a pillar.
pub fn small_map() -> Map {
    Map::from_toml_str(
        r#"
name = "small"
[bounds]
min = [0.0, 0.0]
max = [8.0, 6.0]
[[obstacles]]
kind = "box"
center = [4.0, 2.0]
size = [0.3, 4.0]
[[obstacles]]
kind = "circle"
center = [6.0, 4.5]
radius = 0.3
[[obstacles]]
kind = "polygon"
points = [[1.5, 4.5], [2.5, 4.5], [2.0, 5.5]]
"#,
    )
    .unwrap()
}
