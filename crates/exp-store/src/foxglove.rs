//! JSON Schemas of the Foxglove message types the workspace writes, for MCAP schema
//! records with encoding `jsonschema` (message encoding `json`).
//!
//! Foxglove picks its panels by the schema *name* (`foxglove.PoseInFrame`, ...) and reads the
//! JSON messages directly; the schema text documents the fields. These schemas follow the
//! field layout of Foxglove's published message definitions (same names, types, nesting and
//! required fields; descriptions left out). Times are `{sec, nsec}`; positions, sizes and
//! scales are metres; colours are `r, g, b, a` in `[0, 1]`.
//!
//! ```
//! use exp_store::foxglove;
//! let v: serde_json::Value = serde_json::from_str(foxglove::POSE_IN_FRAME)?;
//! assert_eq!(v["title"], foxglove::POSE_IN_FRAME_NAME);
//! # Ok::<(), serde_json::Error>(())
//! ```

macro_rules! time {
    () => {
        r#"{"type":"object","title":"time","properties":{"sec":{"type":"integer","minimum":0},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}}"#
    };
}
macro_rules! duration {
    () => {
        r#"{"type":"object","title":"duration","properties":{"sec":{"type":"integer"},"nsec":{"type":"integer","minimum":0,"maximum":999999999}}}"#
    };
}
macro_rules! vector3 {
    () => {
        r#"{"title":"foxglove.Vector3","type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}},"required":["x","y","z"]}"#
    };
}
macro_rules! point3 {
    () => {
        r#"{"title":"foxglove.Point3","type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"}},"required":["x","y","z"]}"#
    };
}
macro_rules! quaternion {
    () => {
        r#"{"title":"foxglove.Quaternion","type":"object","properties":{"x":{"type":"number"},"y":{"type":"number"},"z":{"type":"number"},"w":{"type":"number"}},"required":["x","y","z","w"]}"#
    };
}
macro_rules! pose {
    () => {
        concat!(
            r#"{"title":"foxglove.Pose","type":"object","properties":{"position":"#,
            vector3!(),
            r#","orientation":"#,
            quaternion!(),
            r#"},"required":["position","orientation"]}"#
        )
    };
}
macro_rules! color {
    () => {
        r#"{"title":"foxglove.Color","type":"object","properties":{"r":{"type":"number"},"g":{"type":"number"},"b":{"type":"number"},"a":{"type":"number"}},"required":["r","g","b","a"]}"#
    };
}
/// A primitive with a pose, a size (Vector3) and a colour: cubes and spheres.
macro_rules! sized_primitive {
    ($title:literal) => {
        concat!(
            r#"{"title":""#,
            $title,
            r#"","type":"object","properties":{"pose":"#,
            pose!(),
            r#","size":"#,
            vector3!(),
            r#","color":"#,
            color!(),
            r#"},"required":["pose","size","color"]}"#
        )
    };
}

/// Schema name of [`POSE_IN_FRAME`].
pub const POSE_IN_FRAME_NAME: &str = "foxglove.PoseInFrame";
/// Schema name of [`FRAME_TRANSFORM`].
pub const FRAME_TRANSFORM_NAME: &str = "foxglove.FrameTransform";
/// Schema name of [`SCENE_UPDATE`].
pub const SCENE_UPDATE_NAME: &str = "foxglove.SceneUpdate";
/// The MCAP schema encoding of these schemas.
pub const SCHEMA_ENCODING: &str = "jsonschema";
/// The MCAP message encoding of messages with these schemas.
pub const MESSAGE_ENCODING: &str = "json";

/// `foxglove.PoseInFrame`: `{timestamp, frame_id, pose: {position, orientation}}`.
pub const POSE_IN_FRAME: &str = concat!(
    r#"{"title":"foxglove.PoseInFrame","description":"A timestamped pose for an object or reference frame in 3D space","type":"object","properties":{"timestamp":"#,
    time!(),
    r#","frame_id":{"type":"string"},"pose":"#,
    pose!(),
    r#"},"required":["timestamp","frame_id","pose"]}"#
);

/// `foxglove.FrameTransform`: `{timestamp, parent_frame_id, child_frame_id, translation,
/// rotation}`.
pub const FRAME_TRANSFORM: &str = concat!(
    r#"{"title":"foxglove.FrameTransform","description":"A transform between two reference frames in 3D space","type":"object","properties":{"timestamp":"#,
    time!(),
    r#","parent_frame_id":{"type":"string"},"child_frame_id":{"type":"string"},"translation":"#,
    vector3!(),
    r#","rotation":"#,
    quaternion!(),
    r#"},"required":["timestamp","parent_frame_id","child_frame_id","translation","rotation"]}"#
);

/// `foxglove.SceneUpdate`: `{deletions: [SceneEntityDeletion], entities: [SceneEntity]}`,
/// entities with arrows, cubes, spheres, cylinders, lines (strip, loop, list), triangle
/// lists and texts.
pub const SCENE_UPDATE: &str = concat!(
    r#"{"title":"foxglove.SceneUpdate","description":"An update to the entities displayed in a 3D scene","type":"object","properties":{"#,
    r#""deletions":{"type":"array","items":{"title":"foxglove.SceneEntityDeletion","type":"object","properties":{"timestamp":"#,
    time!(),
    r#","type":{"title":"foxglove.SceneEntityDeletionType","oneOf":[{"title":"MATCHING_ID","const":0},{"title":"ALL","const":1}]},"id":{"type":"string"}},"required":["timestamp","type","id"]}},"#,
    r#""entities":{"type":"array","items":{"title":"foxglove.SceneEntity","type":"object","properties":{"timestamp":"#,
    time!(),
    r#","frame_id":{"type":"string"},"id":{"type":"string"},"lifetime":"#,
    duration!(),
    r#","frame_locked":{"type":"boolean"},"#,
    r#""metadata":{"type":"array","items":{"title":"foxglove.KeyValuePair","type":"object","properties":{"key":{"type":"string"},"value":{"type":"string"}},"required":["key","value"]}},"#,
    r#""arrows":{"type":"array","items":{"title":"foxglove.ArrowPrimitive","type":"object","properties":{"pose":"#,
    pose!(),
    r#","shaft_length":{"type":"number"},"shaft_diameter":{"type":"number"},"head_length":{"type":"number"},"head_diameter":{"type":"number"},"color":"#,
    color!(),
    r#"},"required":["pose","shaft_length","shaft_diameter","head_length","head_diameter","color"]}},"#,
    r#""cubes":{"type":"array","items":"#,
    sized_primitive!("foxglove.CubePrimitive"),
    r#"},"spheres":{"type":"array","items":"#,
    sized_primitive!("foxglove.SpherePrimitive"),
    r#"},"cylinders":{"type":"array","items":{"title":"foxglove.CylinderPrimitive","type":"object","properties":{"pose":"#,
    pose!(),
    r#","size":"#,
    vector3!(),
    r#","bottom_scale":{"type":"number"},"top_scale":{"type":"number"},"color":"#,
    color!(),
    r#"},"required":["pose","size","bottom_scale","top_scale","color"]}},"#,
    r#""lines":{"type":"array","items":{"title":"foxglove.LinePrimitive","type":"object","properties":{"type":{"title":"foxglove.LineType","oneOf":[{"title":"LINE_STRIP","const":0},{"title":"LINE_LOOP","const":1},{"title":"LINE_LIST","const":2}]},"pose":"#,
    pose!(),
    r#","thickness":{"type":"number"},"scale_invariant":{"type":"boolean"},"points":{"type":"array","items":"#,
    point3!(),
    r#"},"color":"#,
    color!(),
    r#","colors":{"type":"array","items":"#,
    color!(),
    r#"},"indices":{"type":"array","items":{"type":"integer","minimum":0}}},"required":["type","pose","thickness","scale_invariant","points","color","colors","indices"]}},"#,
    r#""triangles":{"type":"array","items":{"title":"foxglove.TriangleListPrimitive","type":"object","properties":{"pose":"#,
    pose!(),
    r#","points":{"type":"array","items":"#,
    point3!(),
    r#"},"color":"#,
    color!(),
    r#","colors":{"type":"array","items":"#,
    color!(),
    r#"},"indices":{"type":"array","items":{"type":"integer","minimum":0}}},"required":["pose","points","color","colors","indices"]}},"#,
    r#""texts":{"type":"array","items":{"title":"foxglove.TextPrimitive","type":"object","properties":{"pose":"#,
    pose!(),
    r#","billboard":{"type":"boolean"},"font_size":{"type":"number"},"scale_invariant":{"type":"boolean"},"color":"#,
    color!(),
    r#","text":{"type":"string"}},"required":["pose","billboard","font_size","scale_invariant","color","text"]}}"#,
    r#"},"required":["timestamp","frame_id","id","lifetime","frame_locked","metadata","arrows","cubes","spheres","cylinders","lines","triangles","texts"]}}"#,
    r#"},"required":["deletions","entities"]}"#
);

/// The JSON Schema of the velocity command that [`crate::log::FoxgloveLogWriter::command`]
/// writes (schema name [`COMMAND_NAME`]): `{linear: {x, y, z}, angular: {x, y, z}}`, m/s
/// and rad/s in the robot's frame, like `geometry_msgs/Twist`.
pub const COMMAND: &str = concat!(
    r#"{"title":"exp.Twist","description":"Velocity command in the robot's frame (m/s, rad/s), like geometry_msgs/Twist","type":"object","properties":{"linear":"#,
    vector3!(),
    r#","angular":"#,
    vector3!(),
    r#"},"required":["linear","angular"]}"#
);
/// Schema name of [`COMMAND`].
pub const COMMAND_NAME: &str = "exp.Twist";

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn schemas_are_json_with_their_titles() {
        for (text, name) in [
            (POSE_IN_FRAME, POSE_IN_FRAME_NAME),
            (FRAME_TRANSFORM, FRAME_TRANSFORM_NAME),
            (SCENE_UPDATE, SCENE_UPDATE_NAME),
            (COMMAND, COMMAND_NAME),
        ] {
            let v: serde_json::Value = serde_json::from_str(text).unwrap();
            assert_eq!(v["title"], name);
            assert_eq!(v["type"], "object");
        }
        let v: serde_json::Value = serde_json::from_str(SCENE_UPDATE).unwrap();
        let entity = &v["properties"]["entities"]["items"]["properties"];
        for prim in [
            "cubes",
            "spheres",
            "cylinders",
            "lines",
            "triangles",
            "texts",
        ] {
            assert_eq!(entity[prim]["type"], "array", "{prim}");
        }
        assert_eq!(
            entity["lines"]["items"]["properties"]["points"]["items"]["title"],
            "foxglove.Point3"
        );
    }
}
