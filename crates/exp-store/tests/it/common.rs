//! Shared helpers: random libraries, and synthetic push logs with known ground truth in
//! both layouts (ROS 2 CDR written with the `mcap` crate, Foxglove JSON through
//! `FoxgloveLogWriter`). Also included by the benchmarks.
#![allow(dead_code)]

use std::collections::BTreeMap;
use std::path::Path;

use exp_core::rng::rng_from_seed;
use exp_core::{
    Action, Experience, Footprint, Global, Library, Object, Provenance, Robot, Se2, Sequence,
    Stationary, Welford,
};
use exp_store::log::{FoxgloveLogWriter, LogTopics};
use exp_store::ros2::{self, Header, Pose, PoseStamped, Twist, schema};
use rand::RngExt as _;
use rand_distr::{Distribution, Normal};

/// A library with `n` experiences of `samples` samples each, deterministic in `seed`.
pub fn library(n: usize, samples: usize, seed: u64) -> Library {
    let mut rng = rng_from_seed(seed);
    let mut lib = Library::new(
        "tray-cart",
        Footprint::rectangle(0.8, 0.5).unwrap(),
        Footprint::circle(0.25).unwrap(),
    );
    for id in 0..n {
        let mut r = || rng.random_range(-1.0..1.0f64);
        let s: Vec<_> = (0..samples)
            .map(|_| exp_core::Sample {
                robot_in_object: Se2::new_unchecked(-0.6 + 0.1 * r(), 0.2 * r(), 0.3 * r()),
                action: Action::new(0.3 * r(), 0.1 * r(), 0.2 * r()).unwrap(),
                object_in_stationary: Se2::new_unchecked(r(), r(), 3.0 * r()),
            })
            .collect();
        let sequence = Sequence::new(0.1, s).unwrap();
        let mut outcome = Welford::new();
        let fin = sequence.final_object_in_stationary();
        for _ in 0..=id % 4 {
            outcome.push(&Se2::<Stationary, Object>::new_unchecked(
                fin.x() + 0.01 * r(),
                fin.y() + 0.01 * r(),
                fin.theta() + 0.01 * r(),
            ));
        }
        lib.experiences.push(Experience {
            id: id as u32,
            sequence,
            outcome,
            provenance: Provenance::Log {
                file: "bench.mcap".into(),
                start_ns: id as u64 * 1_000_000_000,
                end_ns: id as u64 * 1_000_000_000 + 500_000_000,
            },
        });
    }
    lib
}

/// The pose reached by moving with constant body twist `(v, 0, w)` for `secs`.
pub fn twist_motion(v: f64, w: f64, secs: f64) -> [f64; 3] {
    let th = w * secs;
    let d = v * secs;
    if th.abs() < 1e-9 {
        [d, 0.0, th]
    } else {
        [d * th.sin() / th, d * (1.0 - th.cos()) / th, th]
    }
}

/// One push of the synthetic scenario: the robot stands at `robot_in_object` and the
/// object moves with body twist `(v, 0, w)` for `secs`, the robot rigidly behind it.
#[derive(Debug, Clone, Copy)]
pub struct PushSpec {
    pub robot_in_object: [f64; 3],
    pub v: f64,
    pub w: f64,
    pub secs: f64,
}

impl PushSpec {
    /// The true final object pose in phi_S.
    pub fn truth(&self) -> [f64; 3] {
        twist_motion(self.v, self.w, self.secs)
    }
    /// The command (robot body twist) that moves the rigid pair.
    pub fn command(&self) -> Action {
        let [xr, yr, tr] = self.robot_in_object;
        // Velocity of the robot's origin in the object frame, then rotated into the robot's.
        let (vx_o, vy_o) = (self.v - self.w * yr, self.w * xr);
        let (s, c) = tr.sin_cos();
        Action::new(c * vx_o + s * vy_o, -s * vx_o + c * vy_o, self.w).unwrap()
    }
}

type Segment = (f64, f64, Se2<Global, Object>, Option<usize>);

/// The true world over time: rests of `rest_secs` around each push.
#[derive(Debug, Clone)]
pub struct Scenario {
    pub start: [f64; 3],
    pub pushes: Vec<PushSpec>,
    pub rest_secs: f64,
    /// Segments: (t0, t1, object pose at t0, push index or None for rest).
    segments: Vec<Segment>,
}

impl Scenario {
    pub fn new(start: [f64; 3], pushes: Vec<PushSpec>, rest_secs: f64) -> Self {
        let mut segments = Vec::new();
        let mut t = 0.0;
        let mut pose = Se2::<Global, Object>::from_array(start).unwrap();
        for (k, p) in pushes.iter().enumerate() {
            segments.push((t, t + rest_secs, pose, None));
            t += rest_secs;
            segments.push((t, t + p.secs, pose, Some(k)));
            t += p.secs;
            pose = pose * Se2::<Object, Object>::from_array(p.truth()).unwrap();
        }
        segments.push((t, t + rest_secs, pose, None));
        Self {
            start,
            pushes,
            rest_secs,
            segments,
        }
    }

    pub fn duration_secs(&self) -> f64 {
        self.segments.last().map_or(0.0, |s| s.1)
    }

    /// (object, robot, command) at time `t` seconds.
    pub fn at(&self, t: f64) -> (Se2<Global, Object>, Se2<Global, Robot>, Action) {
        let k = self.segments.partition_point(|s| s.1 <= t);
        let seg = self
            .segments
            .get(k)
            .unwrap_or_else(|| self.segments.last().unwrap());
        let (t0, _, pose, push) = *seg;
        if let Some(k) = push {
            let p = &self.pushes[k];
            let rel = twist_motion(p.v, p.w, (t - t0).clamp(0.0, p.secs));
            let o = pose * Se2::<Object, Object>::from_array(rel).unwrap();
            let r = o * Se2::<Object, Robot>::from_array(p.robot_in_object).unwrap();
            (o, r, p.command())
        } else {
            // At rest the robot waits at the next push's start pose (or the last one's).
            let next = push_after(self, t0);
            let rio = next.map_or([-1.0, 0.0, 0.0], |k| self.pushes[k].robot_in_object);
            let r = pose * Se2::<Object, Robot>::from_array(rio).unwrap();
            (pose, r, Action::stop())
        }
    }

    /// Start and end (s) of push `k`.
    pub fn push_window(&self, k: usize) -> (f64, f64) {
        let s = self.segments.iter().find(|s| s.3 == Some(k)).unwrap();
        (s.0, s.1)
    }
}

fn push_after(s: &Scenario, t0: f64) -> Option<usize> {
    let k = s.segments.partition_point(|x| x.0 < t0);
    s.segments[k..]
        .iter()
        .find(|x| x.3.is_some())
        .and_then(|x| x.3)
}

/// How a synthetic log is sampled.
#[derive(Debug, Clone)]
#[allow(clippy::struct_excessive_bools)] // one switch per wart
pub struct LogSpec {
    pub robot_hz: f64,
    pub object_hz: f64,
    pub command_hz: f64,
    /// Timing jitter as a fraction of the period (uniform +-).
    pub jitter: f64,
    /// Position noise (m) and yaw noise (rad) of the object and robot poses.
    pub noise_m: f64,
    pub noise_rad: f64,
    /// Flip the quaternion sign on every other pose message.
    pub flip_quaternions: bool,
    /// Windows (s) where the object topic has no messages.
    pub object_gaps: Vec<(f64, f64)>,
    /// Offset of all stamps, ns (a realistic epoch).
    pub t0_ns: u64,
    pub seed: u64,
    /// ROS 2 types: (robot is Odometry, object is PoseWithCovarianceStamped, cmd is
    /// TwistStamped).
    pub odometry_robot: bool,
    pub covariance_object: bool,
    pub stamped_command: bool,
    /// Receive latency: log_time = stamp + latency (ns).
    pub latency_ns: u64,
}

impl Default for LogSpec {
    fn default() -> Self {
        Self {
            robot_hz: 50.0,
            object_hz: 100.0,
            command_hz: 20.0,
            jitter: 0.2,
            noise_m: 0.002,
            noise_rad: 0.004,
            flip_quaternions: true,
            object_gaps: Vec::new(),
            t0_ns: 1_700_000_000_000_000_000,
            seed: 7,
            odometry_robot: true,
            covariance_object: false,
            stamped_command: false,
            latency_ns: 3_000_000,
        }
    }
}

/// A timed message of the log in the making.
pub enum Msg {
    Robot(u64, [f64; 3], bool),
    Object(u64, [f64; 3], bool),
    Command(u64, Action),
}

/// Samples the scenario into messages (time-ordered per topic).
pub fn sample(s: &Scenario, spec: &LogSpec) -> Vec<Msg> {
    let mut rng = rng_from_seed(spec.seed);
    let pos = Normal::new(0.0, spec.noise_m.max(1e-300)).unwrap();
    let ang = Normal::new(0.0, spec.noise_rad.max(1e-300)).unwrap();
    let dur = s.duration_secs();
    let mut out = Vec::new();
    for (topic, hz) in [
        (0, spec.robot_hz),
        (1, spec.object_hz),
        (2, spec.command_hz),
    ] {
        let period = 1.0 / hz;
        let mut k = 0u64;
        loop {
            let jitter = rng.random_range(-spec.jitter..=spec.jitter) * period;
            let t = (k as f64 * period + jitter).max(0.0);
            k += 1;
            if t > dur {
                break;
            }
            let t_ns = spec.t0_ns + (t * 1e9) as u64;
            let (o, r, a) = s.at(t);
            let flip = spec.flip_quaternions && k.is_multiple_of(2);
            let noisy = |p: [f64; 3], rng: &mut exp_core::rng::DetRng| {
                if spec.noise_m == 0.0 && spec.noise_rad == 0.0 {
                    return p;
                }
                [
                    p[0] + pos.sample(rng),
                    p[1] + pos.sample(rng),
                    p[2] + ang.sample(rng),
                ]
            };
            match topic {
                0 => out.push(Msg::Robot(t_ns, noisy(r.to_array(), &mut rng), flip)),
                1 => {
                    if spec.object_gaps.iter().any(|g| t >= g.0 && t < g.1) {
                        continue;
                    }
                    out.push(Msg::Object(t_ns, noisy(o.to_array(), &mut rng), flip));
                }
                _ => out.push(Msg::Command(t_ns, a)),
            }
        }
    }
    out
}

fn quat(yaw: f64, flip: bool) -> [f64; 4] {
    let q = ros2::yaw_quaternion(yaw);
    if flip { q.map(|v| -v) } else { q }
}

fn header(t_ns: u64, frame: &str) -> Header {
    Header {
        sec: (t_ns / 1_000_000_000) as i32,
        nanosec: (t_ns % 1_000_000_000) as u32,
        frame_id: frame.into(),
    }
}

/// Writes the scenario as a rosbag2-style MCAP (profile `ros2`, `ros2msg` schemas, CDR).
pub fn write_ros2(path: &Path, s: &Scenario, spec: &LogSpec, topics: &LogTopics) {
    let msgs = sample(s, spec);
    write_ros2_msgs(path, &msgs, spec, topics, &[]);
}

/// Writes messages as a rosbag2-style MCAP, with `extra` unrelated topics of
/// (topic, type) carrying one empty-ish message each.
#[allow(clippy::too_many_lines)] // one loop over the message kinds
pub fn write_ros2_msgs(
    path: &Path,
    msgs: &[Msg],
    spec: &LogSpec,
    topics: &LogTopics,
    extra: &[(&str, &str)],
) {
    let file = std::io::BufWriter::new(std::fs::File::create(path).unwrap());
    let mut w = mcap::WriteOptions::new()
        .profile("ros2")
        .library("rosbag2 (exp-store tests)")
        .compression(Some(mcap::Compression::Zstd))
        .compression_threads(0)
        .create(file)
        .unwrap();
    let qos = BTreeMap::from([(
        "offered_qos_profiles".to_owned(),
        "- history: 3\n  depth: 0\n  reliability: 1\n  durability: 2\n".to_owned(),
    )]);
    let channel = |w: &mut mcap::Writer<_>, topic: &str, ty: &str| {
        let text = schema::text(ty).unwrap();
        let sid = w.add_schema(ty, "ros2msg", text.as_bytes()).unwrap();
        w.add_channel(sid, topic, "cdr", &qos).unwrap()
    };
    let robot_ty = if spec.odometry_robot {
        schema::ODOMETRY
    } else {
        schema::POSE_STAMPED
    };
    let object_ty = if spec.covariance_object {
        schema::POSE_WITH_COVARIANCE_STAMPED
    } else {
        schema::POSE_STAMPED
    };
    let cmd_ty = if spec.stamped_command {
        schema::TWIST_STAMPED
    } else {
        schema::TWIST
    };
    let rc = channel(&mut w, &topics.robot, robot_ty);
    let oc = channel(&mut w, &topics.object, object_ty);
    let cc = channel(&mut w, &topics.command, cmd_ty);
    for (topic, ty) in extra {
        let c = channel(&mut w, topic, ty);
        let m = PoseStamped::default();
        let data = ros2::encode_pose_stamped(&m);
        write_msg(&mut w, c, spec.t0_ns, &data, 0);
    }
    let mut seq = 0u32;
    // Interleave by log time, as a recorder would.
    let mut order: Vec<(u64, usize)> = msgs
        .iter()
        .enumerate()
        .map(|(i, m)| {
            let t = match m {
                Msg::Robot(t, ..) | Msg::Object(t, ..) | Msg::Command(t, _) => *t,
            };
            (t + spec.latency_ns, i)
        })
        .collect();
    order.sort_unstable();
    for (log_time, i) in order {
        seq += 1;
        match &msgs[i] {
            Msg::Robot(t, p, flip) => {
                let m = PoseStamped {
                    header: header(*t, "odom"),
                    pose: Pose {
                        position: [p[0], p[1], 0.0],
                        orientation: quat(p[2], *flip),
                    },
                };
                let data = if spec.odometry_robot {
                    ros2::encode_odometry(&m, "base_link", &Twist::default())
                } else {
                    ros2::encode_pose_stamped(&m)
                };
                write_msg(&mut w, rc, log_time, &data, seq);
            }
            Msg::Object(t, p, flip) => {
                let m = PoseStamped {
                    header: header(*t, "odom"),
                    pose: Pose {
                        position: [p[0], p[1], 0.0],
                        orientation: quat(p[2], *flip),
                    },
                };
                let data = if spec.covariance_object {
                    ros2::encode_pose_with_covariance_stamped(&m, &[0.0; 36])
                } else {
                    ros2::encode_pose_stamped(&m)
                };
                write_msg(&mut w, oc, log_time, &data, seq);
            }
            Msg::Command(t, a) => {
                let tw = Twist {
                    linear: [a.vx, a.vy, 0.0],
                    angular: [0.0, 0.0, a.vtheta],
                };
                let data = if spec.stamped_command {
                    ros2::encode_twist_stamped(&header(*t, "base_link"), &tw)
                } else {
                    ros2::encode_twist(&tw)
                };
                write_msg(&mut w, cc, log_time, &data, seq);
            }
        }
    }
    w.write_metadata(&mcap::records::Metadata {
        name: "rosbag2".into(),
        metadata: BTreeMap::from([(
            "serialized_metadata".to_owned(),
            "rosbag2_bagfile_information:\n  version: 8\n  storage_identifier: mcap\n".to_owned(),
        )]),
    })
    .unwrap();
    w.finish().unwrap();
}

fn write_msg<W: std::io::Write + std::io::Seek>(
    w: &mut mcap::Writer<W>,
    channel: u16,
    log_time: u64,
    data: &[u8],
    sequence: u32,
) {
    w.write_to_known_channel(
        &mcap::records::MessageHeader {
            channel_id: channel,
            sequence,
            log_time,
            publish_time: log_time,
        },
        data,
    )
    .unwrap();
}

/// Writes the scenario in the Foxglove JSON layout with the crate's log writer.
pub fn write_foxglove(path: &Path, s: &Scenario, spec: &LogSpec, topics: &LogTopics) {
    let msgs = sample(s, spec);
    let mut log = FoxgloveLogWriter::create(path, topics).unwrap();
    log.object_info(
        "tray-cart",
        &Footprint::rectangle(0.8, 0.5).unwrap(),
        &Footprint::circle(0.25).unwrap(),
    )
    .unwrap();
    let mut order: Vec<(u64, usize)> = msgs
        .iter()
        .enumerate()
        .map(|(i, m)| match m {
            Msg::Robot(t, ..) | Msg::Object(t, ..) | Msg::Command(t, _) => (*t, i),
        })
        .collect();
    order.sort_unstable();
    for (_, i) in order {
        match &msgs[i] {
            Msg::Robot(t, p, _) => log.robot_pose(*t, &Se2::from_array(*p).unwrap()).unwrap(),
            Msg::Object(t, p, _) => log.object_pose(*t, &Se2::from_array(*p).unwrap()).unwrap(),
            Msg::Command(t, a) => log.command(*t, a).unwrap(),
        }
    }
    log.finish().unwrap();
}

/// Three distinct pushes, each `repeats` times in a row with small outcome changes
/// (the caster wheels are never quite the same).
pub fn repeated_pushes(repeats: usize, seed: u64) -> Vec<PushSpec> {
    let mut rng = rng_from_seed(seed);
    let base = [
        PushSpec {
            robot_in_object: [-0.6, 0.0, 0.0],
            v: 0.25,
            w: 0.1,
            secs: 2.0,
        },
        PushSpec {
            robot_in_object: [-0.6, 0.2, 0.0],
            v: 0.2,
            w: -0.25,
            secs: 2.5,
        },
        PushSpec {
            robot_in_object: [-0.55, -0.25, 0.3],
            v: 0.3,
            w: 0.2,
            secs: 1.5,
        },
    ];
    let mut out = Vec::new();
    for b in base {
        for _ in 0..repeats {
            let mut p = b;
            p.w += rng.random_range(-0.01..0.01);
            out.push(p);
        }
    }
    out
}

/// Copies a library file through the mcap crate, changing its metadata and records.
pub fn rewrite(
    bytes: &[u8],
    meta: impl Fn(&mut BTreeMap<String, String>),
    record: impl Fn(Vec<u8>) -> Vec<u8>,
) -> Vec<u8> {
    rewrite_with(bytes, Some(mcap::Compression::Zstd), meta, record)
}

/// [`rewrite`] with a choice of chunk compression (`None`: uncompressed chunks).
pub fn rewrite_with(
    bytes: &[u8],
    compression: Option<mcap::Compression>,
    meta: impl Fn(&mut BTreeMap<String, String>),
    record: impl Fn(Vec<u8>) -> Vec<u8>,
) -> Vec<u8> {
    let summary = mcap::Summary::read(bytes).unwrap().unwrap();
    let mut m = mcap::read::metadata(bytes, &summary.metadata_indexes[0]).unwrap();
    meta(&mut m.metadata);
    let mut w = mcap::WriteOptions::new()
        .profile("exp-library")
        .compression(compression)
        .create(std::io::Cursor::new(Vec::new()))
        .unwrap();
    w.write_metadata(&m).unwrap();
    let mut channel = None;
    for msg in mcap::MessageStream::new(bytes).unwrap() {
        let msg = msg.unwrap();
        let ch = *channel.get_or_insert_with(|| {
            let s = msg.channel.schema.as_ref().unwrap();
            let sid = w.add_schema(&s.name, &s.encoding, &s.data).unwrap();
            w.add_channel(
                sid,
                &msg.channel.topic,
                &msg.channel.message_encoding,
                &msg.channel.metadata,
            )
            .unwrap()
        });
        let data = record(msg.data.into_owned());
        w.write_to_known_channel(
            &mcap::records::MessageHeader {
                channel_id: ch,
                sequence: msg.sequence,
                log_time: msg.log_time,
                publish_time: msg.publish_time,
            },
            &data,
        )
        .unwrap();
    }
    w.finish().unwrap();
    w.into_inner().into_inner()
}
