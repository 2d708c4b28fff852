//! Converting a recorded log into experiences: read the three topics, resample to a fixed
//! timestep, smooth, cut into pushes, merge repeats.
//!
//! The steps, in order:
//!
//! 1. **Topics.** The type of each topic comes from the file's schema records: ROS 2
//!    (`cdr`) `nav_msgs/msg/Odometry`, `geometry_msgs/msg/PoseStamped` and
//!    `PoseWithCovarianceStamped` for poses, `geometry_msgs/msg/Twist` and `TwistStamped`
//!    for the command; Foxglove JSON `foxglove.PoseInFrame` for poses and any JSON message
//!    with `linear` and `angular` (x, y, z) for the command. Poses are timed by their own
//!    stamp (the source time), commands without a header by their log time.
//! 2. **Resampling.** Both pose streams are interpolated along the SE(2) geodesic
//!    ([`Se2::interpolate`]) onto a grid of `dt_secs` over the time both cover; the command
//!    is held from one message to the next. Streams at different rates and with jitter
//!    are fine; a hole in a pose stream longer than `max_gap_secs` is remembered.
//! 3. **Smoothing.** x, y and the unwrapped yaw of both pose streams are smoothed by
//!    penalised least squares (see the crate's `smooth` module, solved with faer).
//! 4. **Segmentation.** The object rests while its speed stays below `rest_speed_mps` and
//!    its yaw rate below `rest_yaw_rate` for at least `min_rest_secs`. A push runs from the
//!    last sample of one rest (phi_S, the last stationary pose) to the first sample of the
//!    next. A push that overlaps a gap, or is longer than `max_push_secs`, is skipped with
//!    the reason; so is motion at the very start or end of the log.
//! 5. **Repeats.** Pushes that start from the same robot pose relative to the object
//!    (within `repeat_position_m`, `repeat_angle_rad`) with the same commands (within
//!    `repeat_command_tol`, lengths within `repeat_length_tol`) are one experience: the
//!    first push's sequence, and one Welford count per repeat of its final pose in phi_S.

use std::collections::BTreeMap;
use std::path::Path;
use std::sync::Arc;

use exp_core::{
    Action, Experience, Footprint, Global, Library, Object, Provenance, Robot, Se2, Sequence,
    Welford, wrap_angle,
};
use serde::{Deserialize, Serialize};

use crate::error::{Error, MessageError, Result, TopicInfo, io_err};
use crate::format::summary_topics;
use crate::log::{LOG_METADATA_NAME, LogTopics};
use crate::mcapio;
use crate::ros2;
use crate::smooth;

/// How to read and cut a log. [`ImportOptions::new`] gives the defaults.
#[derive(Debug, Clone, PartialEq)]
pub struct ImportOptions {
    /// The robot pose, object pose and command topics.
    pub topics: LogTopics,
    /// The object's name; `None` takes it from the log's `exp-log` metadata.
    pub object: Option<String>,
    /// The object's footprint; `None` takes it from the log's metadata (or the existing
    /// library).
    pub object_footprint: Option<Footprint>,
    /// The robot's footprint; `None` as for the object.
    pub robot_footprint: Option<Footprint>,
    /// The library's timestep, seconds.
    pub dt_secs: f64,
    /// Speed below which the object counts as resting, m/s.
    pub rest_speed_mps: f64,
    /// Yaw rate below which the object counts as resting, rad/s.
    pub rest_yaw_rate: f64,
    /// How long the object must rest to end or begin a push, seconds.
    pub min_rest_secs: f64,
    /// Longest tolerated hole in a pose topic inside a push, seconds.
    pub max_gap_secs: f64,
    /// Motion smaller than this (m, and `min_push_rad` in yaw) between two rests is noise.
    pub min_push_m: f64,
    /// See `min_push_m`, radians.
    pub min_push_rad: f64,
    /// Pushes longer than this are skipped, seconds.
    pub max_push_secs: f64,
    /// Smoothing weight lambda (samples^4); 0 turns smoothing off.
    pub smoothing: f64,
    /// Merge repeated pushes into one experience.
    pub merge_repeats: bool,
    /// Start-pose tolerance for repeats, metres.
    pub repeat_position_m: f64,
    /// Start-pose tolerance for repeats, radians.
    pub repeat_angle_rad: f64,
    /// Largest command difference for repeats (m/s and rad/s).
    pub repeat_command_tol: f64,
    /// Largest relative length difference for repeats.
    pub repeat_length_tol: f64,
}

impl ImportOptions {
    /// Defaults for a pushed cart or chair logged at 10 Hz or faster.
    #[must_use]
    pub fn new() -> Self {
        Self {
            topics: LogTopics::default(),
            object: None,
            object_footprint: None,
            robot_footprint: None,
            dt_secs: 0.1,
            rest_speed_mps: 0.02,
            rest_yaw_rate: 0.05,
            min_rest_secs: 0.5,
            max_gap_secs: 0.3,
            min_push_m: 0.02,
            min_push_rad: 0.05,
            max_push_secs: 120.0,
            smoothing: 4.0,
            merge_repeats: true,
            repeat_position_m: 0.05,
            repeat_angle_rad: 0.1,
            repeat_command_tol: 0.05,
            repeat_length_tol: 0.2,
        }
    }

    fn validate(&self) -> Result<()> {
        let positive = [
            ("dt_secs", self.dt_secs),
            ("min_rest_secs", self.min_rest_secs),
            ("max_gap_secs", self.max_gap_secs),
            ("max_push_secs", self.max_push_secs),
            ("rest_speed_mps", self.rest_speed_mps),
            ("rest_yaw_rate", self.rest_yaw_rate),
        ];
        for (name, value) in positive {
            if !(value.is_finite() && value > 0.0) {
                return Err(Error::BadOption {
                    name,
                    value,
                    reason: "must be a positive number",
                });
            }
        }
        let non_negative = [
            ("min_push_m", self.min_push_m),
            ("min_push_rad", self.min_push_rad),
            ("smoothing", self.smoothing),
            ("repeat_position_m", self.repeat_position_m),
            ("repeat_angle_rad", self.repeat_angle_rad),
            ("repeat_command_tol", self.repeat_command_tol),
            ("repeat_length_tol", self.repeat_length_tol),
        ];
        for (name, value) in non_negative {
            if !(value.is_finite() && value >= 0.0) {
                return Err(Error::BadOption {
                    name,
                    value,
                    reason: "must be a non-negative number",
                });
            }
        }
        Ok(())
    }
}

impl Default for ImportOptions {
    fn default() -> Self {
        Self::new()
    }
}

/// The result of an import: the library and what happened.
#[derive(Debug, Clone)]
pub struct Imported {
    /// The library (the base library with the new experiences and observations).
    pub library: Library,
    /// The report.
    pub report: ImportReport,
}

/// What an import found, for people and for `exp import --json`.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct ImportReport {
    /// The log file.
    pub log: String,
    /// The three topics with their types and message counts.
    pub topics: Vec<TopicReport>,
    /// Timestep of the library, seconds.
    pub dt_secs: f64,
    /// Log time of the first message, ns (the origin of the `*_secs` times below).
    pub log_start_ns: u64,
    /// Seconds covered by both pose topics.
    pub duration_secs: f64,
    /// Pushes found (imported and skipped).
    pub pushes_found: usize,
    /// Experiences this import created or added observations to.
    pub experiences_written: usize,
    /// Of those, new ones.
    pub experiences_new: usize,
    /// Every imported push.
    pub pushes: Vec<PushReport>,
    /// Every skipped push, with the reason.
    pub skipped: Vec<SkippedPush>,
    /// Things worth knowing that did not stop the import.
    pub warnings: Vec<String>,
}

/// One topic the import read.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TopicReport {
    /// `robot pose`, `object pose` or `command`.
    pub role: &'static str,
    /// The topic.
    pub topic: String,
    /// Its schema name.
    pub schema: String,
    /// Messages read.
    pub messages: usize,
}

/// An imported push.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PushReport {
    /// Start (phi_S), seconds since the log start.
    pub start_secs: f64,
    /// End (first rest sample), seconds since the log start.
    pub end_secs: f64,
    /// Samples in the sequence.
    pub samples: usize,
    /// The experience it became or was folded into.
    pub experience_id: u32,
    /// Whether it repeated an earlier push (folded into its statistics).
    pub repeat: bool,
    /// The object's final pose in phi_S, `[x, y, yaw]`.
    pub final_in_stationary: [f64; 3],
}

/// A push that was not imported.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SkippedPush {
    /// Start, seconds since the log start.
    pub start_secs: f64,
    /// End, seconds since the log start.
    pub end_secs: f64,
    /// Why.
    pub reason: String,
}

/// Imports a log into a new library.
pub fn import_log(path: &Path, opts: &ImportOptions) -> Result<Imported> {
    import_log_into(path, opts, None)
}

/// Imports a log, adding to `base` when given: pushes that repeat one of its experiences
/// add an observation to it, others become new experiences with fresh ids.
pub fn import_log_into(
    path: &Path,
    opts: &ImportOptions,
    base: Option<Library>,
) -> Result<Imported> {
    opts.validate()?;
    let bytes = std::fs::read(path).map_err(io_err(path, "read"))?;
    let streams = read_streams(path, &bytes, &opts.topics)?;
    let mut warnings = streams.warnings.clone();
    let library = start_library(path, opts, &streams.log_meta, base)?;
    let log_start_ns = streams.first_log_time;
    let file_name = path.file_name().map_or_else(
        || path.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    );

    let mut grid = resample(path, &streams, opts, &mut warnings)?;
    let pushes = segment(&mut grid, opts);
    let secs = |t_ns: u64| (t_ns.saturating_sub(log_start_ns)) as f64 * 1e-9;

    let mut candidates = Vec::new();
    let mut skipped = Vec::new();
    for push in &pushes {
        let (ts, te) = (grid.times[push.start], grid.times[push.end]);
        let skip = |reason: String| SkippedPush {
            start_secs: secs(ts),
            end_secs: secs(te),
            reason,
        };
        match push.problem {
            Some(PushProblem::AtStart) => {
                skipped.push(skip(
                    "the log starts while the object moves (no rest before the push)".into(),
                ));
                continue;
            }
            Some(PushProblem::AtEnd) => {
                skipped.push(skip(
                    "the log ends while the object moves (no rest after the push)".into(),
                ));
                continue;
            }
            None => {}
        }
        if let Some(g) = grid.gap_in(ts, te) {
            skipped.push(skip(format!(
                "gap of {:.2} s in {} from {:.2} s to {:.2} s (longer than max_gap_secs {:.2} s)",
                (g.to_ns - g.from_ns) as f64 * 1e-9,
                g.topic,
                secs(g.from_ns),
                secs(g.to_ns),
                opts.max_gap_secs
            )));
            continue;
        }
        let duration = (te - ts) as f64 * 1e-9;
        if duration > opts.max_push_secs {
            skipped.push(skip(format!(
                "push lasts {duration:.1} s, longer than max_push_secs {:.1} s",
                opts.max_push_secs
            )));
            continue;
        }
        let r = push.start..=push.end;
        let sequence = Sequence::record(
            opts.dt_secs,
            &grid.robot[r.clone()],
            &grid.command[r.clone()],
            &grid.object[r],
        )
        .map_err(|source| Error::BadLogValue {
            path: path.to_path_buf(),
            what: "push sequence",
            source: Box::new(source),
        })?;
        candidates.push((ts, te, sequence));
    }

    let (library, push_reports, written, new) =
        merge_pushes(library, candidates, opts, &file_name, secs);
    let report = ImportReport {
        log: path.display().to_string(),
        topics: streams.reports.clone(),
        dt_secs: opts.dt_secs,
        log_start_ns,
        duration_secs: grid
            .times
            .last()
            .map_or(0.0, |t| (t - grid.times[0]) as f64 * 1e-9),
        pushes_found: pushes.len(),
        experiences_written: written,
        experiences_new: new,
        pushes: push_reports,
        skipped,
        warnings,
    };
    for s in &report.skipped {
        tracing::warn!(
            "{}: skipped push at {:.2}-{:.2} s: {}",
            report.log,
            s.start_secs,
            s.end_secs,
            s.reason
        );
    }
    Ok(Imported { library, report })
}

// ---- reading the topics ---------------------------------------------------------------

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PoseType {
    Odometry,
    PoseStamped,
    PoseWithCovarianceStamped,
    FoxglovePoseInFrame,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum CommandType {
    Twist,
    TwistStamped,
    JsonTwist,
}

/// Log chunks that claim to decompress to more than this are damage (writers use a few MiB).
const MAX_LOG_CHUNK_BYTES: u64 = 1 << 30;

const POSE_TYPES: &str = "nav_msgs/msg/Odometry, geometry_msgs/msg/PoseStamped, \
geometry_msgs/msg/PoseWithCovarianceStamped (cdr), foxglove.PoseInFrame (json)";
const COMMAND_TYPES: &str = "geometry_msgs/msg/Twist, geometry_msgs/msg/TwistStamped (cdr), \
a JSON message with linear and angular {x, y, z} (json)";

/// `pkg/msg/Name` and `pkg/Name` are the same type.
fn ros_type(name: &str) -> String {
    name.replacen("/msg/", "/", 1)
}

fn pose_type(ch: &mcap::Channel<'_>) -> Option<PoseType> {
    let name = ch.schema.as_ref().map_or("", |s| s.name.as_str());
    match ch.message_encoding.as_str() {
        "cdr" => match ros_type(name).as_str() {
            "nav_msgs/Odometry" => Some(PoseType::Odometry),
            "geometry_msgs/PoseStamped" => Some(PoseType::PoseStamped),
            "geometry_msgs/PoseWithCovarianceStamped" => Some(PoseType::PoseWithCovarianceStamped),
            _ => None,
        },
        "json" => (name == "foxglove.PoseInFrame").then_some(PoseType::FoxglovePoseInFrame),
        _ => None,
    }
}

fn command_type(ch: &mcap::Channel<'_>) -> Option<CommandType> {
    let schema = ch.schema.as_ref();
    let name = schema.map_or("", |s| s.name.as_str());
    match ch.message_encoding.as_str() {
        "cdr" => match ros_type(name).as_str() {
            "geometry_msgs/Twist" => Some(CommandType::Twist),
            "geometry_msgs/TwistStamped" => Some(CommandType::TwistStamped),
            _ => None,
        },
        "json" => {
            // Any JSON schema with `linear` and `angular` properties (or no schema at all:
            // the messages are checked as they are decoded).
            let Some(s) = schema.filter(|s| !s.data.is_empty()) else {
                return Some(CommandType::JsonTwist);
            };
            let v: serde_json::Value = serde_json::from_slice(&s.data).ok()?;
            let props = v.get("properties")?;
            (props.get("linear").is_some() && props.get("angular").is_some())
                .then_some(CommandType::JsonTwist)
        }
        _ => None,
    }
}

/// A pose sample: time (ns), x, y, yaw.
#[derive(Debug, Clone, Copy)]
struct PoseSample {
    t_ns: u64,
    x: f64,
    y: f64,
    yaw: f64,
}

#[derive(Debug, Clone, Copy)]
struct CommandSample {
    t_ns: u64,
    action: Action,
}

struct Streams {
    robot: Vec<PoseSample>,
    object: Vec<PoseSample>,
    command: Vec<CommandSample>,
    robot_topic: String,
    object_topic: String,
    reports: Vec<TopicReport>,
    first_log_time: u64,
    log_meta: BTreeMap<String, String>,
    warnings: Vec<String>,
}

#[derive(Deserialize)]
struct JsonTime {
    sec: u64,
    nsec: u64,
}

#[derive(Deserialize, Default)]
struct JsonVec3 {
    #[serde(default)]
    x: f64,
    #[serde(default)]
    y: f64,
    #[serde(default)]
    z: f64,
}

#[derive(Deserialize)]
struct JsonQuat {
    #[serde(default)]
    x: f64,
    #[serde(default)]
    y: f64,
    #[serde(default)]
    z: f64,
    #[serde(default = "one")]
    w: f64,
}

fn one() -> f64 {
    1.0
}

#[derive(Deserialize)]
struct JsonPose {
    position: JsonVec3,
    orientation: JsonQuat,
}

#[derive(Deserialize)]
struct JsonPoseInFrame {
    timestamp: Option<JsonTime>,
    pose: JsonPose,
}

#[derive(Deserialize)]
struct JsonTwist {
    linear: JsonVec3,
    angular: JsonVec3,
}

fn decode_pose(kind: PoseType, data: &[u8], log_time: u64) -> Result<PoseSample, MessageError> {
    let (stamp, position, orientation) = match kind {
        PoseType::Odometry | PoseType::PoseStamped | PoseType::PoseWithCovarianceStamped => {
            let k = match kind {
                PoseType::Odometry => ros2::PoseKind::Odometry,
                PoseType::PoseStamped => ros2::PoseKind::PoseStamped,
                _ => ros2::PoseKind::PoseWithCovarianceStamped,
            };
            let (stamp, pose) = ros2::decode_stamped_pose(k, data)?;
            (stamp, pose.position, pose.orientation)
        }
        PoseType::FoxglovePoseInFrame => {
            let m: JsonPoseInFrame = serde_json::from_slice(data)?;
            let stamp = m
                .timestamp
                .map(|t| t.sec.saturating_mul(1_000_000_000).saturating_add(t.nsec))
                .filter(|&t| t > 0);
            let p = m.pose.position;
            let q = m.pose.orientation;
            (stamp, [p.x, p.y, p.z], [q.x, q.y, q.z, q.w])
        }
    };
    for (field, v) in [("position.x", position[0]), ("position.y", position[1])] {
        if !v.is_finite() {
            return Err(MessageError::BadNumber { field, value: v });
        }
    }
    Ok(PoseSample {
        t_ns: stamp.unwrap_or(log_time),
        x: position[0],
        y: position[1],
        yaw: ros2::quaternion_yaw(orientation)?,
    })
}

fn decode_command(
    kind: CommandType,
    data: &[u8],
    log_time: u64,
) -> Result<CommandSample, MessageError> {
    let (t_ns, linear, angular) = match kind {
        CommandType::Twist => {
            let t = ros2::decode_twist(data)?;
            (log_time, t.linear, t.angular)
        }
        CommandType::TwistStamped => {
            let (stamp, t) = ros2::decode_stamped_twist(data)?;
            (stamp.unwrap_or(log_time), t.linear, t.angular)
        }
        CommandType::JsonTwist => {
            let t: JsonTwist = serde_json::from_slice(data)?;
            (
                log_time,
                [t.linear.x, t.linear.y, t.linear.z],
                [t.angular.x, t.angular.y, t.angular.z],
            )
        }
    };
    for (field, v) in [
        ("linear.x", linear[0]),
        ("linear.y", linear[1]),
        ("angular.z", angular[2]),
    ] {
        if !v.is_finite() {
            return Err(MessageError::BadNumber { field, value: v });
        }
    }
    Ok(CommandSample {
        t_ns,
        action: Action {
            vx: linear[0],
            vy: linear[1],
            vtheta: angular[2],
        },
    })
}

enum Decoder {
    Robot(PoseType),
    Object(PoseType),
    Command(CommandType),
}

/// Whether the summary section the footer points at can be handed to the `mcap` summary
/// reader (no attachment records in it; see `mcapio::RawRecords`). A log whose summary is
/// damaged is read linearly instead.
fn summary_section_is_safe(bytes: &[u8]) -> bool {
    let magic = mcap::MAGIC.len();
    let footer_len = 1 + 8 + 8 + 8 + 4;
    if bytes.len() < 2 * magic + footer_len {
        return false;
    }
    let footer_at = bytes.len() - magic - footer_len;
    let mut start = [0u8; 8];
    start.copy_from_slice(&bytes[footer_at + 9..footer_at + 17]);
    match usize::try_from(u64::from_le_bytes(start)) {
        Ok(0) => true,
        Ok(s) if s <= footer_at => mcapio::summary_is_safe(bytes, s, footer_at),
        _ => false,
    }
}

fn open_mcap_error(path: &Path, bytes: &[u8]) -> Option<Error> {
    let size = bytes.len() as u64;
    if !bytes.starts_with(mcap::MAGIC) {
        return Some(Error::NotMcap {
            path: path.to_path_buf(),
            size,
        });
    }
    None
}

#[allow(clippy::too_many_lines)] // resolving three topics, then one pass over the messages
fn read_streams(path: &Path, bytes: &[u8], topics: &LogTopics) -> Result<Streams> {
    if let Some(e) = open_mcap_error(path, bytes) {
        return Err(e);
    }
    let mut warnings = Vec::new();
    let mcap_err = |part: &str| {
        let part = part.to_owned();
        move |source| Error::Mcap {
            path: path.to_path_buf(),
            part,
            source: Box::new(source),
        }
    };
    // A complete file has a summary; a truncated recording (the robot lost power) is read
    // linearly up to the damage.
    let summary = if bytes.ends_with(mcap::MAGIC) && summary_section_is_safe(bytes) {
        mcap::Summary::read(bytes).map_err(mcap_err("summary"))?
    } else {
        None
    };

    let roles: [(&'static str, &str); 3] = [
        ("robot pose", &topics.robot),
        ("object pose", &topics.object),
        ("command", &topics.command),
    ];
    // The decoders for a channel: one per role whose topic it is (a topic may serve two).
    let resolve = |ch: &mcap::Channel<'_>,
                   available: &dyn Fn() -> Vec<TopicInfo>|
     -> Result<Vec<(usize, Decoder)>> {
        let mut out = Vec::new();
        for (ri, (role, topic)) in roles.iter().enumerate() {
            if *topic != ch.topic {
                continue;
            }
            let decoder = match ri {
                0 => pose_type(ch).map(Decoder::Robot),
                1 => pose_type(ch).map(Decoder::Object),
                _ => command_type(ch).map(Decoder::Command),
            };
            let Some(d) = decoder else {
                let schema = ch.schema.as_ref();
                return Err(Error::UnsupportedTopicType {
                    path: path.to_path_buf(),
                    topic: (*topic).to_owned(),
                    role,
                    schema: schema.map(|s| s.name.clone()).unwrap_or_default(),
                    encoding: format!(
                        "{} / {}",
                        schema.map_or("no schema", |s| s.encoding.as_str()),
                        ch.message_encoding
                    ),
                    supported: if ri == 2 { COMMAND_TYPES } else { POSE_TYPES },
                    available: available(),
                });
            };
            out.push((ri, d));
        }
        Ok(out)
    };

    let mut decoders: BTreeMap<u16, Vec<(usize, Decoder)>> = BTreeMap::new();
    let mut seen_roles = [false; 3];
    if let Some(s) = &summary {
        let available = || summary_topics(s);
        let mut ids: Vec<&u16> = s.channels.keys().collect();
        ids.sort();
        for id in ids {
            let ds = resolve(&s.channels[id], &available)?;
            for (ri, _) in &ds {
                seen_roles[*ri] = true;
            }
            if !ds.is_empty() {
                decoders.insert(*id, ds);
            }
        }
        for (ri, (role, topic)) in roles.iter().enumerate() {
            if !seen_roles[ri] {
                return Err(Error::TopicNotFound {
                    path: path.to_path_buf(),
                    topic: (*topic).to_owned(),
                    role,
                    available: available(),
                });
            }
        }
    }

    let mut robot = Vec::new();
    let mut object = Vec::new();
    let mut command = Vec::new();
    let mut counts = [0usize; 3];
    let mut schemas = [String::new(), String::new(), String::new()];
    let mut first_log_time = u64::MAX;
    let mut seen_channels: BTreeMap<u16, TopicInfo> = BTreeMap::new();
    let mut log_meta = BTreeMap::new();

    let mut handle = |m: &mcap::Message<'_>,
                      decoders: &mut BTreeMap<u16, Vec<(usize, Decoder)>>,
                      seen: &mut BTreeMap<u16, TopicInfo>|
     -> Result<()> {
        first_log_time = first_log_time.min(m.log_time);
        if let std::collections::btree_map::Entry::Vacant(slot) = seen.entry(m.channel.id) {
            slot.insert(TopicInfo {
                topic: m.channel.topic.clone(),
                schema: m
                    .channel
                    .schema
                    .as_ref()
                    .map(|s| s.name.clone())
                    .unwrap_or_default(),
                message_encoding: m.channel.message_encoding.clone(),
            });
            if summary.is_none() {
                let snapshot: Vec<TopicInfo> = seen.values().cloned().collect();
                let ds = resolve(&m.channel, &|| snapshot.clone())?;
                if !ds.is_empty() {
                    decoders.insert(m.channel.id, ds);
                }
            }
        }
        let Some(ds) = decoders.get(&m.channel.id) else {
            return Ok(());
        };
        let bad = |source| Error::BadMessage {
            path: path.to_path_buf(),
            topic: m.channel.topic.clone(),
            log_time_ns: m.log_time,
            source,
        };
        for (ri, d) in ds {
            counts[*ri] += 1;
            if schemas[*ri].is_empty() {
                schemas[*ri] = m
                    .channel
                    .schema
                    .as_ref()
                    .map(|s| s.name.clone())
                    .unwrap_or_default();
            }
            match d {
                Decoder::Robot(k) => {
                    robot.push(decode_pose(*k, &m.data, m.log_time).map_err(bad)?);
                }
                Decoder::Object(k) => {
                    object.push(decode_pose(*k, &m.data, m.log_time).map_err(bad)?);
                }
                Decoder::Command(k) => {
                    command.push(decode_command(*k, &m.data, m.log_time).map_err(bad)?);
                }
            }
        }
        Ok(())
    };

    if let Some(s) = &summary {
        // Indexed read: only the chunks that hold our channels.
        let mut chunks: Vec<&mcap::records::ChunkIndex> = s.chunk_indexes.iter().collect();
        chunks.sort_by_key(|c| c.chunk_start_offset);
        let mut decoder = mcapio::ChunkDecoder::new();
        for (ci, index) in chunks.iter().enumerate() {
            let relevant = index.message_index_offsets.is_empty()
                || index
                    .message_index_offsets
                    .keys()
                    .any(|id| decoders.contains_key(id));
            if !relevant {
                continue;
            }
            let chunk_err = |e: mcapio::ChunkError| e.into_error(path, ci, MAX_LOG_CHUNK_BYTES);
            let (chunk, data) =
                mcapio::indexed_chunk(bytes, index, bytes.len()).map_err(chunk_err)?;
            let buf = decoder
                .decompress(&chunk, data, MAX_LOG_CHUNK_BYTES, true)
                .map_err(chunk_err)?;
            for rec in mcapio::chunk_records(buf) {
                let rec = rec.map_err(|e| chunk_err(e.into()))?;
                let mcap::records::Record::Message { header, data } = rec else {
                    continue;
                };
                let Some(channel) = s.channels.get(&header.channel_id) else {
                    continue;
                };
                let m = mcap::Message {
                    channel: channel.clone(),
                    sequence: header.sequence,
                    log_time: header.log_time,
                    publish_time: header.publish_time,
                    data,
                };
                handle(&m, &mut decoders, &mut seen_channels)?;
            }
        }
        if s.chunk_indexes.is_empty() {
            // An unchunked file with a summary: read it linearly.
            mcapio::for_each_linear_message(bytes, false, MAX_LOG_CHUNK_BYTES, |m| {
                handle(m, &mut decoders, &mut seen_channels)
            })
            .map_err(|e| e.into_error(path, 0, MAX_LOG_CHUNK_BYTES))??;
        }
        for idx in &s.metadata_indexes {
            if idx.name == LOG_METADATA_NAME
                && idx
                    .offset
                    .checked_add(idx.length)
                    .is_some_and(|e| e <= bytes.len() as u64)
                && let Ok(offset) = usize::try_from(idx.offset)
                && let Some(Ok(mcap::records::Record::Metadata(m))) =
                    mcapio::record_at(bytes, offset, mcapio::op::METADATA)
            {
                log_meta = m.metadata;
            }
        }
    } else {
        let read = mcapio::for_each_linear_message(bytes, true, MAX_LOG_CHUNK_BYTES, |m| {
            handle(m, &mut decoders, &mut seen_channels)
        });
        match read {
            Ok(result) => result?,
            Err(e) => {
                let e = e.into_error(path, 0, MAX_LOG_CHUNK_BYTES);
                warnings.push(format!(
                    "the log is truncated or damaged ({}); read the messages before the damage",
                    exp_core::ErrorChain(&e)
                ));
            }
        }
        if bytes.len() > mcap::MAGIC.len() {
            for rec in mcapio::RawRecords::new(&bytes[mcap::MAGIC.len()..]) {
                match rec {
                    Ok((mcapio::op::METADATA, body)) => {
                        if let Ok(mcap::records::Record::Metadata(m)) =
                            mcap::parse_record(mcapio::op::METADATA, body)
                            && m.name == LOG_METADATA_NAME
                        {
                            log_meta = m.metadata;
                        }
                    }
                    Ok((mcapio::op::FOOTER, _)) | Err(_) => break,
                    Ok(_) => {}
                }
            }
        }
        let available: Vec<TopicInfo> = {
            let mut v: Vec<TopicInfo> = seen_channels.values().cloned().collect();
            v.sort();
            v
        };
        for (ri, (role, topic)) in roles.iter().enumerate() {
            if !decoders.values().flatten().any(|(r, _)| *r == ri) {
                return Err(Error::TopicNotFound {
                    path: path.to_path_buf(),
                    topic: (*topic).to_owned(),
                    role,
                    available: available.clone(),
                });
            }
        }
    }

    let reports = roles
        .iter()
        .enumerate()
        .map(|(ri, (role, topic))| TopicReport {
            role,
            topic: (*topic).to_owned(),
            schema: schemas[ri].clone(),
            messages: counts[ri],
        })
        .collect();
    for (list, topic) in [(&mut robot, &topics.robot), (&mut object, &topics.object)] {
        let before = list.len();
        list.sort_by_key(|s| s.t_ns);
        list.dedup_by_key(|s| s.t_ns);
        if list.len() < before {
            warnings.push(format!(
                "{topic}: {} messages with a repeated timestamp were dropped",
                before - list.len()
            ));
        }
        if list.len() < 2 {
            return Err(Error::TooFewMessages {
                path: path.to_path_buf(),
                topic: topic.clone(),
                count: list.len(),
            });
        }
    }
    command.sort_by_key(|c| c.t_ns);
    Ok(Streams {
        robot,
        object,
        command,
        robot_topic: topics.robot.clone(),
        object_topic: topics.object.clone(),
        reports,
        first_log_time: if first_log_time == u64::MAX {
            0
        } else {
            first_log_time
        },
        log_meta,
        warnings,
    })
}

fn start_library(
    path: &Path,
    opts: &ImportOptions,
    meta: &BTreeMap<String, String>,
    base: Option<Library>,
) -> Result<Library> {
    let from_meta = |key: &'static str| -> Result<Option<Footprint>> {
        let Some(text) = meta.get(key) else {
            return Ok(None);
        };
        let fp: Footprint = serde_json::from_str(text).map_err(|e| Error::BadMetadata {
            path: path.to_path_buf(),
            field: key,
            problem: format!("is not a footprint: {e}"),
        })?;
        Ok(Some(fp))
    };
    let object = opts.object.clone().or_else(|| meta.get("object").cloned());
    if let Some(lib) = base {
        if let Some(o) = object.filter(|o| *o != lib.object) {
            return Err(Error::ObjectMismatch {
                existing: lib.object,
                requested: o,
            });
        }
        return Ok(lib);
    }
    let missing = |field: &'static str| Error::BadMetadata {
        path: path.to_path_buf(),
        field,
        problem: "is not in the log's exp-log metadata and was not given (--object, \
                  --object-footprint, --robot-footprint)"
            .into(),
    };
    let object = object.ok_or_else(|| missing("object"))?;
    let object_footprint = match &opts.object_footprint {
        Some(f) => f.clone(),
        None => from_meta("object_footprint")?.ok_or_else(|| missing("object_footprint"))?,
    };
    let robot_footprint = match &opts.robot_footprint {
        Some(f) => f.clone(),
        None => from_meta("robot_footprint")?.ok_or_else(|| missing("robot_footprint"))?,
    };
    let lib = Library::new(object, object_footprint, robot_footprint);
    lib.validate().map_err(|source| Error::InvalidLibrary {
        path: path.to_path_buf(),
        source: Box::new(source),
    })?;
    Ok(lib)
}

// ---- resampling -----------------------------------------------------------------------

#[derive(Debug, Clone)]
struct Gap {
    topic: Arc<str>,
    from_ns: u64,
    to_ns: u64,
}

struct Grid {
    times: Vec<u64>,
    robot: Vec<Se2<Global, Robot>>,
    object: Vec<Se2<Global, Object>>,
    /// The object before smoothing (for the rest-pose means).
    object_raw: Vec<Se2<Global, Object>>,
    command: Vec<Action>,
    gaps: Vec<Gap>,
}

impl Grid {
    /// The first gap overlapping `[from, to]`.
    fn gap_in(&self, from: u64, to: u64) -> Option<&Gap> {
        self.gaps.iter().find(|g| g.from_ns < to && g.to_ns > from)
    }
}

fn gaps(samples: &[PoseSample], topic: &str, max_gap_ns: u64) -> Vec<Gap> {
    let topic: Arc<str> = topic.into();
    samples
        .windows(2)
        .filter(|w| w[1].t_ns - w[0].t_ns > max_gap_ns)
        .map(|w| Gap {
            topic: topic.clone(),
            from_ns: w[0].t_ns,
            to_ns: w[1].t_ns,
        })
        .collect()
}

/// Interpolates a sorted pose stream at sorted times (SE(2) geodesic between neighbours).
fn interpolate_at<A, B>(samples: &[PoseSample], times: &[u64]) -> Vec<Se2<A, B>> {
    let pose = |s: &PoseSample| Se2::<A, B>::new_unchecked(s.x, s.y, s.yaw);
    let mut out = Vec::with_capacity(times.len());
    let mut j = 0;
    for &t in times {
        while j + 2 < samples.len() && samples[j + 1].t_ns <= t {
            j += 1;
        }
        let (a, b) = (&samples[j], &samples[j + 1]);
        let span = (b.t_ns - a.t_ns) as f64;
        let u = ((t as f64 - a.t_ns as f64) / span).clamp(0.0, 1.0);
        out.push(pose(a).interpolate(&pose(b), u));
    }
    out
}

/// Smooths x, y and the unwrapped yaw of a resampled stream.
fn smooth_poses<A, B>(poses: &mut [Se2<A, B>], lambda: f64) -> Result<()> {
    if lambda <= 0.0 {
        return Ok(());
    }
    let mut rows = Vec::with_capacity(poses.len());
    let mut prev = 0.0;
    for (i, p) in poses.iter().enumerate() {
        let yaw = if i == 0 {
            p.theta()
        } else {
            prev + wrap_angle(p.theta() - prev)
        };
        prev = yaw;
        rows.push([p.x(), p.y(), yaw]);
    }
    smooth::whittaker(&mut rows, lambda)?;
    for (p, r) in poses.iter_mut().zip(&rows) {
        *p = Se2::new_unchecked(r[0], r[1], r[2]);
    }
    Ok(())
}

fn resample(
    path: &Path,
    s: &Streams,
    opts: &ImportOptions,
    warnings: &mut Vec<String>,
) -> Result<Grid> {
    let first = |v: &[PoseSample]| v[0].t_ns;
    let last = |v: &[PoseSample]| v[v.len() - 1].t_ns;
    let start = first(&s.robot).max(first(&s.object));
    let end = last(&s.robot).min(last(&s.object));
    if end <= start {
        return Err(Error::NoOverlap {
            path: path.to_path_buf(),
        });
    }
    let dt_ns = opts.dt_secs * 1e9;
    let n = ((end - start) as f64 / dt_ns).floor() as usize + 1;
    let times: Vec<u64> = (0..n)
        .map(|k| start + (k as f64 * dt_ns).round() as u64)
        .filter(|&t| t <= end)
        .collect();
    let mut robot = interpolate_at::<Global, Robot>(&s.robot, &times);
    let mut object = interpolate_at::<Global, Object>(&s.object, &times);
    let object_raw = object.clone();
    smooth_poses(&mut robot, opts.smoothing)?;
    smooth_poses(&mut object, opts.smoothing)?;

    // Zero-order hold: a command is in force until the next one.
    let mut command = Vec::with_capacity(times.len());
    let mut j = 0;
    let mut current = None;
    for &t in &times {
        while j < s.command.len() && s.command[j].t_ns <= t {
            current = Some(s.command[j].action);
            j += 1;
        }
        command.push(current.unwrap_or_default());
    }
    if s.command.first().is_none_or(|c| c.t_ns > start) {
        warnings.push(
            "no command before the first pose sample: the robot is taken to be stopped until the first one"
                .into(),
        );
    }
    let max_gap_ns = (opts.max_gap_secs * 1e9) as u64;
    let mut all_gaps = gaps(&s.robot, &s.robot_topic, max_gap_ns);
    all_gaps.extend(gaps(&s.object, &s.object_topic, max_gap_ns));
    all_gaps.sort_by_key(|g| g.from_ns);
    Ok(Grid {
        times,
        robot,
        object,
        object_raw,
        command,
        gaps: all_gaps,
    })
}

// ---- segmentation ---------------------------------------------------------------------

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum PushProblem {
    AtStart,
    AtEnd,
}

#[derive(Debug, Clone, Copy)]
struct Push {
    /// Grid index of phi_S (the last rest sample).
    start: usize,
    /// Grid index of the first sample of the next rest.
    end: usize,
    problem: Option<PushProblem>,
}

/// The mean of poses (yaw averaged as deviations from the first).
fn mean_pose<A, B>(poses: &[Se2<A, B>]) -> Se2<A, B> {
    let n = poses.len() as f64;
    let t0 = poses[0].theta();
    let (mut x, mut y, mut t) = (0.0, 0.0, 0.0);
    for p in poses {
        x += p.x();
        y += p.y();
        t += wrap_angle(p.theta() - t0);
    }
    Se2::new_unchecked(x / n, y / n, t0 + t / n)
}

/// Cuts the log into pushes. While the object rests its pose is known to be constant, so
/// every sample of a rest period gets the mean of its unsmoothed poses (a couple of samples
/// trimmed at each edge, where the motion may begin): phi_S and the final pose are then
/// averages over the whole rest instead of single noisy (or smoothing-biased) samples.
fn segment(grid: &mut Grid, opts: &ImportOptions) -> Vec<Push> {
    let n = grid.times.len();
    if n < 3 {
        return Vec::new();
    }
    let o = &grid.object;
    // Central differences (one-sided at the ends).
    let rest: Vec<bool> = (0..n)
        .map(|i| {
            let (a, b) = (i.saturating_sub(1), (i + 1).min(n - 1));
            let dt = (grid.times[b] - grid.times[a]) as f64 * 1e-9;
            let v = o[a].distance(&o[b]) / dt;
            let w = o[a].angle_to(&o[b]) / dt;
            v < opts.rest_speed_mps && w < opts.rest_yaw_rate
        })
        .collect();
    let min_rest = ((opts.min_rest_secs / opts.dt_secs).round() as usize).max(1);
    // Rest periods: maximal runs of rest samples at least `min_rest` long.
    let mut rests: Vec<(usize, usize)> = Vec::new();
    let mut i = 0;
    while i < n {
        if rest[i] {
            let j = (i..n).find(|&k| !rest[k]).unwrap_or(n);
            if j - i >= min_rest {
                rests.push((i, j - 1));
            }
            i = j;
        } else {
            i += 1;
        }
    }
    for &(a, b) in &rests {
        let len = b - a + 1;
        let trim = if len >= 7 { 2 } else { 0 };
        let m = mean_pose(&grid.object_raw[a + trim..=b - trim]);
        for p in &mut grid.object[a..=b] {
            *p = m;
        }
    }
    let o = &grid.object;
    let moved = |a: usize, b: usize| {
        let rel = o[a].inverse() * o[b];
        let dist = rel.x().hypot(rel.y());
        // Also the largest excursion, so a push that ends where it began still counts.
        let excursion = (a..=b).map(|k| o[a].distance(&o[k])).fold(0.0, f64::max);
        dist.max(excursion) >= opts.min_push_m || rel.theta().abs() >= opts.min_push_rad
    };
    let mut pushes = Vec::new();
    match rests.first() {
        None => {
            if moved(0, n - 1) {
                pushes.push(Push {
                    start: 0,
                    end: n - 1,
                    problem: Some(PushProblem::AtStart),
                });
            }
            return pushes;
        }
        Some(&(first, _)) if first > 0 && moved(0, first) => pushes.push(Push {
            start: 0,
            end: first,
            problem: Some(PushProblem::AtStart),
        }),
        Some(_) => {}
    }
    for w in rests.windows(2) {
        let (start, end) = (w[0].1, w[1].0);
        if moved(start, end) {
            pushes.push(Push {
                start,
                end,
                problem: None,
            });
        }
    }
    if let Some(&(_, last)) = rests.last()
        && last < n - 1
        && moved(last, n - 1)
    {
        pushes.push(Push {
            start: last,
            end: n - 1,
            problem: Some(PushProblem::AtEnd),
        });
    }
    pushes
}

// ---- repeats --------------------------------------------------------------------------

/// Whether `b` repeats `a`: same start pose of the robot relative to the object, same
/// commands (allowing the cut to differ by up to two samples), similar length.
fn is_repeat(a: &Sequence, b: &Sequence, opts: &ImportOptions) -> bool {
    if (a.dt_secs() - b.dt_secs()).abs() > 1e-9 * a.dt_secs() {
        return false;
    }
    let (la, lb) = (a.len() as f64, b.len() as f64);
    if (la - lb).abs() > opts.repeat_length_tol * la.max(lb) + 2.0 {
        return false;
    }
    let (sa, sb) = (a.start_robot_in_object(), b.start_robot_in_object());
    if sa.distance(&sb) > opts.repeat_position_m || sa.angle_to(&sb) > opts.repeat_angle_rad {
        return false;
    }
    let ca: Vec<Action> = a.actions().collect();
    let cb: Vec<Action> = b.actions().collect();
    (-2isize..=2).any(|shift| {
        let mut worst: f64 = 0.0;
        let mut compared = 0;
        for (i, x) in ca.iter().enumerate() {
            if let Some(y) = i.checked_add_signed(shift).and_then(|j| cb.get(j)) {
                worst = worst.max(x.max_abs_diff(y));
                compared += 1;
            }
        }
        compared * 2 >= ca.len().min(cb.len()) && worst <= opts.repeat_command_tol
    })
}

type Merged = (Library, Vec<PushReport>, usize, usize);

fn merge_pushes(
    mut library: Library,
    candidates: Vec<(u64, u64, Sequence)>,
    opts: &ImportOptions,
    file_name: &str,
    secs: impl Fn(u64) -> f64,
) -> Merged {
    let mut reports = Vec::new();
    let mut touched = std::collections::BTreeSet::new();
    let mut new = 0;
    for (ts, te, sequence) in candidates {
        let fin = sequence.final_object_in_stationary();
        let samples = sequence.len();
        let existing = if opts.merge_repeats {
            library
                .experiences
                .iter()
                .position(|e| is_repeat(&e.sequence, &sequence, opts))
        } else {
            None
        };
        let (id, repeat) = if let Some(i) = existing {
            let e = &mut library.experiences[i];
            e.outcome.push(&fin);
            (e.id, true)
        } else {
            let id = library.next_id();
            let mut outcome = Welford::new();
            outcome.push(&fin);
            library.experiences.push(Experience {
                id,
                sequence,
                outcome,
                provenance: Provenance::Log {
                    file: file_name.to_owned(),
                    start_ns: ts,
                    end_ns: te,
                },
            });
            new += 1;
            (id, false)
        };
        touched.insert(id);
        reports.push(PushReport {
            start_secs: secs(ts),
            end_secs: secs(te),
            samples,
            experience_id: id,
            repeat,
            final_in_stationary: fin.to_array(),
        });
    }
    (library, reports, touched.len(), new)
}
