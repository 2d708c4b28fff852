//! Writing a recorded run as an MCAP log in the Foxglove JSON layout, the layout
//! [`crate::import_log`] (and `exp import`) reads back, and that Foxglove opens.
//!
//! Poses are `foxglove.PoseInFrame` in frame `world` (z = 0, yaw as a quaternion about z),
//! the command is `{linear: {x, y, z}, angular: {x, y, z}}` (schema `exp.Twist`). Every
//! message's log time and publish time are the `t_ns` given, and so is the pose's
//! `timestamp`. Extra topics (scene updates, plans) go through
//! [`FoxgloveLogWriter::add_json_channel`].
//!
//! ```
//! use exp_core::{Action, Global, Object, Robot, Se2};
//! use exp_store::log::{FoxgloveLogWriter, LogTopics};
//!
//! let dir = tempfile::tempdir()?;
//! let path = dir.path().join("run.mcap");
//! let mut log = FoxgloveLogWriter::create(&path, &LogTopics::default())?;
//! for k in 0..10u64 {
//!     let t_ns = k * 100_000_000;
//!     log.robot_pose(t_ns, &Se2::<Global, Robot>::new(-0.5 + 0.01 * k as f64, 0.0, 0.0)?)?;
//!     log.object_pose(t_ns, &Se2::<Global, Object>::identity())?;
//!     log.command(t_ns, &Action::new(0.1, 0.0, 0.0)?)?;
//! }
//! log.finish()?;
//! assert!(path.exists());
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

use std::collections::{BTreeMap, BTreeSet};
use std::fs::{File, OpenOptions};
use std::io::BufWriter;
use std::path::{Path, PathBuf};

use exp_core::{Action, Footprint, Global, Object, Robot, Se2};
use mcap::records::{MessageHeader, Metadata};
use serde_json::json;

use crate::atomic;
use crate::error::{Error, Result, io_err};
use crate::foxglove;

/// The frame id of logged poses.
pub const WORLD_FRAME: &str = "world";
/// Name of the optional metadata record describing the pushed object and the robot.
pub const LOG_METADATA_NAME: &str = "exp-log";

/// The topics of a recorded run.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LogTopics {
    /// The robot's global pose.
    pub robot: String,
    /// The object's global pose.
    pub object: String,
    /// The velocity command.
    pub command: String,
}

impl Default for LogTopics {
    fn default() -> Self {
        Self {
            robot: "/robot/pose".into(),
            object: "/object/pose".into(),
            command: "/cmd_vel".into(),
        }
    }
}

/// Streams a run into an MCAP file (chunked, zstd, indexed), crash-safely: the messages go
/// to a temporary file beside `path`, which [`FoxgloveLogWriter::finish`] syncs and renames
/// over `path`. Dropped without `finish`, the temporary file is removed and `path` is left
/// as it was.
pub struct FoxgloveLogWriter {
    path: PathBuf,
    tmp: PathBuf,
    writer: Option<mcap::Writer<BufWriter<File>>>,
    robot: u16,
    object: u16,
    command: u16,
    sequences: BTreeMap<u16, u32>,
    channels: BTreeSet<u16>,
}

impl std::fmt::Debug for FoxgloveLogWriter {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("FoxgloveLogWriter")
            .field("path", &self.path)
            .finish_non_exhaustive()
    }
}

/// `{sec, nsec}` of a nanosecond time.
#[must_use]
pub fn timestamp_json(t_ns: u64) -> serde_json::Value {
    json!({ "sec": t_ns / 1_000_000_000, "nsec": t_ns % 1_000_000_000 })
}

/// A `foxglove.PoseInFrame` message for a planar pose (z = 0, rotation about z).
#[must_use]
pub fn pose_in_frame_json<A, B>(t_ns: u64, frame_id: &str, pose: &Se2<A, B>) -> serde_json::Value {
    let half = pose.theta() / 2.0;
    json!({
        "timestamp": timestamp_json(t_ns),
        "frame_id": frame_id,
        "pose": {
            "position": { "x": pose.x(), "y": pose.y(), "z": 0.0 },
            "orientation": { "x": 0.0, "y": 0.0, "z": half.sin(), "w": half.cos() },
        },
    })
}

impl FoxgloveLogWriter {
    /// Starts a log at `path` with the three channels of `topics`.
    pub fn create(path: &Path, topics: &LogTopics) -> Result<Self> {
        let tmp = atomic::temp_path(path);
        let file = OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(&tmp)
            .map_err(io_err(&tmp, "create a temporary file"))?;
        let mcap_err = |source| Error::McapWrite {
            path: path.to_path_buf(),
            source: Box::new(source),
        };
        let result = (|| {
            let mut w = mcap::WriteOptions::new()
                .library(concat!("exp-store/", env!("CARGO_PKG_VERSION")))
                .compression(Some(mcap::Compression::Zstd))
                .compression_threads(0)
                .create(BufWriter::new(file))
                .map_err(mcap_err)?;
            let pose_schema = w
                .add_schema(
                    foxglove::POSE_IN_FRAME_NAME,
                    foxglove::SCHEMA_ENCODING,
                    foxglove::POSE_IN_FRAME.as_bytes(),
                )
                .map_err(mcap_err)?;
            let cmd_schema = w
                .add_schema(
                    foxglove::COMMAND_NAME,
                    foxglove::SCHEMA_ENCODING,
                    foxglove::COMMAND.as_bytes(),
                )
                .map_err(mcap_err)?;
            let none = BTreeMap::new();
            let json = foxglove::MESSAGE_ENCODING;
            let robot = w
                .add_channel(pose_schema, &topics.robot, json, &none)
                .map_err(mcap_err)?;
            let object = w
                .add_channel(pose_schema, &topics.object, json, &none)
                .map_err(mcap_err)?;
            let command = w
                .add_channel(cmd_schema, &topics.command, json, &none)
                .map_err(mcap_err)?;
            Ok((w, robot, object, command))
        })();
        match result {
            Ok((w, robot, object, command)) => Ok(Self {
                path: path.to_path_buf(),
                tmp,
                writer: Some(w),
                robot,
                object,
                command,
                sequences: BTreeMap::new(),
                channels: [robot, object, command].into(),
            }),
            Err(e) => {
                let _ = std::fs::remove_file(&tmp);
                Err(e)
            }
        }
    }

    fn writer(&mut self) -> &mut mcap::Writer<BufWriter<File>> {
        // `writer` is `Some` from `create` until `finish` consumes `self`.
        self.writer
            .as_mut()
            .unwrap_or_else(|| unreachable!("writer taken before finish"))
    }

    fn write_raw(&mut self, channel: u16, t_ns: u64, data: &[u8]) -> Result<()> {
        let seq = self.sequences.entry(channel).or_insert(0);
        let sequence = *seq;
        *seq = seq.wrapping_add(1);
        let path = self.path.clone();
        self.writer()
            .write_to_known_channel(
                &MessageHeader {
                    channel_id: channel,
                    sequence,
                    log_time: t_ns,
                    publish_time: t_ns,
                },
                data,
            )
            .map_err(|source| Error::McapWrite {
                path,
                source: Box::new(source),
            })
    }

    fn write_json(&mut self, channel: u16, t_ns: u64, value: &serde_json::Value) -> Result<()> {
        let bytes = serde_json::to_vec(value).unwrap_or_default();
        self.write_raw(channel, t_ns, &bytes)
    }

    fn check_pose<A, B>(&self, what: &'static str, pose: &Se2<A, B>) -> Result<()> {
        Se2::<A, B>::from_array(pose.to_array())
            .map(|_| ())
            .map_err(|source| Error::BadLogValue {
                path: self.path.clone(),
                what,
                source: Box::new(source),
            })
    }

    /// Logs the robot's global pose at `t_ns`.
    pub fn robot_pose(&mut self, t_ns: u64, pose: &Se2<Global, Robot>) -> Result<()> {
        self.check_pose("robot pose", pose)?;
        let v = pose_in_frame_json(t_ns, WORLD_FRAME, pose);
        self.write_json(self.robot, t_ns, &v)
    }

    /// Logs the object's global pose at `t_ns`.
    pub fn object_pose(&mut self, t_ns: u64, pose: &Se2<Global, Object>) -> Result<()> {
        self.check_pose("object pose", pose)?;
        let v = pose_in_frame_json(t_ns, WORLD_FRAME, pose);
        self.write_json(self.object, t_ns, &v)
    }

    /// Logs the command sent at `t_ns` (in force until the next one).
    pub fn command(&mut self, t_ns: u64, action: &Action) -> Result<()> {
        Action::new(action.vx, action.vy, action.vtheta).map_err(|source| Error::BadLogValue {
            path: self.path.clone(),
            what: "command",
            source: Box::new(source),
        })?;
        let v = json!({
            "linear": { "x": action.vx, "y": action.vy, "z": 0.0 },
            "angular": { "x": 0.0, "y": 0.0, "z": action.vtheta },
        });
        self.write_json(self.command, t_ns, &v)
    }

    /// Records which object was pushed and the footprints, so `exp import` need not be
    /// told them (metadata record [`LOG_METADATA_NAME`], footprints as exp-core JSON).
    pub fn object_info(
        &mut self,
        object: &str,
        object_footprint: &Footprint,
        robot_footprint: &Footprint,
    ) -> Result<()> {
        let json = |f: &Footprint| serde_json::to_string(f).unwrap_or_default();
        let metadata: BTreeMap<String, String> = [
            ("object".to_owned(), object.to_owned()),
            ("object_footprint".to_owned(), json(object_footprint)),
            ("robot_footprint".to_owned(), json(robot_footprint)),
        ]
        .into();
        let path = self.path.clone();
        self.writer()
            .write_metadata(&Metadata {
                name: LOG_METADATA_NAME.to_owned(),
                metadata,
            })
            .map_err(|source| Error::McapWrite {
                path,
                source: Box::new(source),
            })
    }

    /// Adds a JSON channel on `topic` with a JSON Schema (for example
    /// [`foxglove::SCENE_UPDATE`]); returns its id for [`FoxgloveLogWriter::json_message`].
    pub fn add_json_channel(
        &mut self,
        topic: &str,
        schema_name: &str,
        json_schema: &str,
    ) -> Result<u16> {
        let path = self.path.clone();
        let mcap_err = |source| Error::McapWrite {
            path: path.clone(),
            source: Box::new(source),
        };
        let w = self.writer();
        let schema = w
            .add_schema(
                schema_name,
                foxglove::SCHEMA_ENCODING,
                json_schema.as_bytes(),
            )
            .map_err(&mcap_err)?;
        let id = w
            .add_channel(schema, topic, foxglove::MESSAGE_ENCODING, &BTreeMap::new())
            .map_err(&mcap_err)?;
        self.channels.insert(id);
        Ok(id)
    }

    /// Logs a JSON message on a channel from [`FoxgloveLogWriter::add_json_channel`].
    pub fn json_message(
        &mut self,
        channel: u16,
        t_ns: u64,
        value: &serde_json::Value,
    ) -> Result<()> {
        if !self.channels.contains(&channel) {
            return Err(Error::UnknownChannel {
                path: self.path.clone(),
                channel,
            });
        }
        self.write_json(channel, t_ns, value)
    }

    /// Finishes the file (summary, indexes), syncs it and renames it over `path`.
    pub fn finish(mut self) -> Result<()> {
        let Some(w) = self.writer.take() else {
            return Ok(());
        };
        let result = finish_file(w, &self.path, &self.tmp);
        if result.is_err() {
            let _ = std::fs::remove_file(&self.tmp);
        }
        result
    }
}

fn finish_file(mut w: mcap::Writer<BufWriter<File>>, path: &Path, tmp: &Path) -> Result<()> {
    w.finish().map_err(|source| Error::McapWrite {
        path: path.to_path_buf(),
        source: Box::new(source),
    })?;
    let file = w.into_inner().into_inner().map_err(|e| Error::Io {
        path: tmp.to_path_buf(),
        op: "write",
        source: e.into_error(),
    })?;
    file.sync_all().map_err(io_err(tmp, "fsync"))?;
    drop(file);
    atomic::commit(tmp, path)
}

impl Drop for FoxgloveLogWriter {
    fn drop(&mut self) {
        if let Some(w) = self.writer.take() {
            // Not finished: leave `path` alone and remove the partial temporary file.
            drop(w);
            let _ = std::fs::remove_file(&self.tmp);
        }
    }
}
