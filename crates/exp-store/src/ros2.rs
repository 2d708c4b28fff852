//! The ROS 2 message types the import reads, with a small CDR decoder (and the matching
//! encoder, which the tests and benchmarks use to write rosbag2-style logs).
//!
//! CDR as ROS 2 writes it (XCDR1, "plain CDR"): a 4-byte encapsulation header
//! (`00 01 00 00` little-endian, `00 00 00 00` big-endian), then the fields in order, each
//! primitive aligned to its size counted from the end of the header; strings are a `u32`
//! length including the NUL terminator, the bytes, and the NUL.
//!
//! ```
//! use exp_store::ros2::{self, Pose, PoseStamped, Header};
//! let msg = PoseStamped {
//!     header: Header { sec: 12, nanosec: 5, frame_id: "map".into() },
//!     pose: Pose { position: [1.0, 2.0, 0.0], orientation: [0.0, 0.0, 0.0, 1.0] },
//! };
//! let bytes = ros2::encode_pose_stamped(&msg);
//! assert_eq!(&bytes[..4], &[0, 1, 0, 0]);
//! assert_eq!(ros2::decode_pose_stamped(&bytes)?, msg);
//! # Ok::<(), exp_store::MessageError>(())
//! ```

use crate::error::MessageError;

/// `std_msgs/msg/Header`: the stamp (`builtin_interfaces/Time`) and the frame id.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Header {
    /// Seconds.
    pub sec: i32,
    /// Nanoseconds.
    pub nanosec: u32,
    /// Frame id.
    pub frame_id: String,
}

impl Header {
    /// The stamp in nanoseconds, or `None` before 1970.
    #[must_use]
    pub fn stamp_ns(&self) -> Option<u64> {
        let sec = u64::try_from(self.sec).ok()?;
        Some(sec * 1_000_000_000 + u64::from(self.nanosec))
    }
}

/// `geometry_msgs/msg/Pose`: position `[x, y, z]` and orientation `[x, y, z, w]`.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Pose {
    /// Position, metres.
    pub position: [f64; 3],
    /// Unit quaternion `[x, y, z, w]`.
    pub orientation: [f64; 4],
}

/// `geometry_msgs/msg/PoseStamped`.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct PoseStamped {
    /// Header.
    pub header: Header,
    /// Pose.
    pub pose: Pose,
}

/// `geometry_msgs/msg/Twist`: `linear` m/s and `angular` rad/s.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Twist {
    /// Linear velocity `[x, y, z]`.
    pub linear: [f64; 3],
    /// Angular velocity `[x, y, z]`.
    pub angular: [f64; 3],
}

/// Type names (as in rosbag2 schema records) and their `.msg` text with dependencies, in
/// the layout rosbag2 writes (`ros2msg`: the message, then each dependency after a line of
/// 80 `=` and `MSG: pkg/Name`).
pub mod schema {
    const SEP: &str =
        "================================================================================\n";
    /// `nav_msgs/msg/Odometry`.
    pub const ODOMETRY: &str = "nav_msgs/msg/Odometry";
    /// `geometry_msgs/msg/PoseStamped`.
    pub const POSE_STAMPED: &str = "geometry_msgs/msg/PoseStamped";
    /// `geometry_msgs/msg/PoseWithCovarianceStamped`.
    pub const POSE_WITH_COVARIANCE_STAMPED: &str = "geometry_msgs/msg/PoseWithCovarianceStamped";
    /// `geometry_msgs/msg/Twist`.
    pub const TWIST: &str = "geometry_msgs/msg/Twist";
    /// `geometry_msgs/msg/TwistStamped`.
    pub const TWIST_STAMPED: &str = "geometry_msgs/msg/TwistStamped";

    const HEADER: &str = "MSG: std_msgs/Header\nbuiltin_interfaces/Time stamp\nstring frame_id\n";
    const TIME: &str = "MSG: builtin_interfaces/Time\nint32 sec\nuint32 nanosec\n";
    const POSE: &str = "MSG: geometry_msgs/Pose\ngeometry_msgs/Point position\ngeometry_msgs/Quaternion orientation\n";
    const POINT: &str = "MSG: geometry_msgs/Point\nfloat64 x\nfloat64 y\nfloat64 z\n";
    const QUATERNION: &str =
        "MSG: geometry_msgs/Quaternion\nfloat64 x\nfloat64 y\nfloat64 z\nfloat64 w\n";
    const POSE_COV: &str =
        "MSG: geometry_msgs/PoseWithCovariance\ngeometry_msgs/Pose pose\nfloat64[36] covariance\n";
    const TWIST_COV: &str = "MSG: geometry_msgs/TwistWithCovariance\ngeometry_msgs/Twist twist\nfloat64[36] covariance\n";
    const TWIST_DEP: &str =
        "MSG: geometry_msgs/Twist\ngeometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n";
    const VECTOR3: &str = "MSG: geometry_msgs/Vector3\nfloat64 x\nfloat64 y\nfloat64 z\n";

    fn join(main: &str, deps: &[&str]) -> String {
        let mut s = main.to_owned();
        for d in deps {
            s.push_str(SEP);
            s.push_str(d);
        }
        s
    }

    /// The `ros2msg` schema text of a supported type, or `None`.
    #[must_use]
    pub fn text(type_name: &str) -> Option<String> {
        Some(match type_name {
            ODOMETRY => join(
                "std_msgs/Header header\nstring child_frame_id\ngeometry_msgs/PoseWithCovariance pose\ngeometry_msgs/TwistWithCovariance twist\n",
                &[
                    HEADER, TIME, POSE_COV, POSE, POINT, QUATERNION, TWIST_COV, TWIST_DEP, VECTOR3,
                ],
            ),
            POSE_STAMPED => join(
                "std_msgs/Header header\ngeometry_msgs/Pose pose\n",
                &[HEADER, TIME, POSE, POINT, QUATERNION],
            ),
            POSE_WITH_COVARIANCE_STAMPED => join(
                "std_msgs/Header header\ngeometry_msgs/PoseWithCovariance pose\n",
                &[HEADER, TIME, POSE_COV, POSE, POINT, QUATERNION],
            ),
            TWIST => join(
                "geometry_msgs/Vector3 linear\ngeometry_msgs/Vector3 angular\n",
                &[VECTOR3],
            ),
            TWIST_STAMPED => join(
                "std_msgs/Header header\ngeometry_msgs/Twist twist\n",
                &[HEADER, TIME, TWIST_DEP, VECTOR3],
            ),
            _ => return None,
        })
    }
}

/// A CDR reader over one payload.
struct Reader<'a> {
    buf: &'a [u8],
    pos: usize,
    little: bool,
}

impl<'a> Reader<'a> {
    fn new(buf: &'a [u8]) -> Result<Self, MessageError> {
        if buf.len() < 4 {
            return Err(MessageError::CdrEof {
                need: 4,
                at: 0,
                len: buf.len(),
            });
        }
        let little = match [buf[0], buf[1]] {
            [0, 0] => false,
            [0, 1] => true,
            other => return Err(MessageError::CdrEncapsulation(other)),
        };
        Ok(Self {
            buf,
            pos: 4,
            little,
        })
    }

    fn take(&mut self, n: usize) -> Result<&'a [u8], MessageError> {
        // Alignment counts from the end of the 4-byte header.
        let rel = self.pos - 4;
        let pad = (n - rel % n) % n;
        let start = self.pos + pad;
        let end = start + n;
        if end > self.buf.len() {
            return Err(MessageError::CdrEof {
                need: n,
                at: start,
                len: self.buf.len(),
            });
        }
        self.pos = end;
        Ok(&self.buf[start..end])
    }

    fn u32(&mut self) -> Result<u32, MessageError> {
        let b: [u8; 4] = self.take(4)?.try_into().unwrap_or([0; 4]);
        Ok(if self.little {
            u32::from_le_bytes(b)
        } else {
            u32::from_be_bytes(b)
        })
    }

    fn i32(&mut self) -> Result<i32, MessageError> {
        Ok(self.u32()?.cast_signed())
    }

    fn f64(&mut self) -> Result<f64, MessageError> {
        let b: [u8; 8] = self.take(8)?.try_into().unwrap_or([0; 8]);
        Ok(if self.little {
            f64::from_le_bytes(b)
        } else {
            f64::from_be_bytes(b)
        })
    }

    fn string(&mut self) -> Result<String, MessageError> {
        let at = self.pos;
        let len = self.u32()? as usize;
        if len == 0 {
            // Some writers encode the empty string without its terminator.
            return Ok(String::new());
        }
        if self.buf.len() - self.pos < len {
            return Err(MessageError::CdrEof {
                need: len,
                at: self.pos,
                len: self.buf.len(),
            });
        }
        let bytes = &self.buf[self.pos..self.pos + len];
        self.pos += len;
        match bytes.split_last() {
            Some((0, text)) => std::str::from_utf8(text)
                .map(str::to_owned)
                .map_err(|_| MessageError::CdrString { at }),
            _ => Err(MessageError::CdrString { at }),
        }
    }

    /// Skips a string without allocating (the import does not need frame ids).
    fn skip_string(&mut self) -> Result<(), MessageError> {
        let len = self.u32()? as usize;
        if self.buf.len() - self.pos < len {
            return Err(MessageError::CdrEof {
                need: len,
                at: self.pos,
                len: self.buf.len(),
            });
        }
        self.pos += len;
        Ok(())
    }

    /// The header's stamp in nanoseconds (`None` for a zero or pre-1970 stamp), skipping
    /// the frame id.
    fn stamp(&mut self) -> Result<Option<u64>, MessageError> {
        let sec = self.i32()?;
        let nanosec = self.u32()?;
        self.skip_string()?;
        let sec = u64::try_from(sec).ok();
        Ok(sec
            .map(|s| s * 1_000_000_000 + u64::from(nanosec))
            .filter(|&t| t > 0))
    }

    fn skip_f64s(&mut self, n: usize) -> Result<(), MessageError> {
        // Aligned once; the array is contiguous.
        if n > 0 {
            self.take(8)?;
            let rest = (n - 1) * 8;
            if self.buf.len() - self.pos < rest {
                return Err(MessageError::CdrEof {
                    need: rest,
                    at: self.pos,
                    len: self.buf.len(),
                });
            }
            self.pos += rest;
        }
        Ok(())
    }

    fn header(&mut self) -> Result<Header, MessageError> {
        Ok(Header {
            sec: self.i32()?,
            nanosec: self.u32()?,
            frame_id: self.string()?,
        })
    }

    fn vec3(&mut self) -> Result<[f64; 3], MessageError> {
        Ok([self.f64()?, self.f64()?, self.f64()?])
    }

    fn pose(&mut self) -> Result<Pose, MessageError> {
        Ok(Pose {
            position: self.vec3()?,
            orientation: [self.f64()?, self.f64()?, self.f64()?, self.f64()?],
        })
    }

    fn twist(&mut self) -> Result<Twist, MessageError> {
        Ok(Twist {
            linear: self.vec3()?,
            angular: self.vec3()?,
        })
    }
}

/// The pose message types the import reads.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum PoseKind {
    Odometry,
    PoseStamped,
    PoseWithCovarianceStamped,
}

/// The stamp (ns, `None` when zero) and pose of a pose message, without allocating.
pub(crate) fn decode_stamped_pose(
    kind: PoseKind,
    buf: &[u8],
) -> Result<(Option<u64>, Pose), MessageError> {
    let mut r = Reader::new(buf)?;
    let stamp = r.stamp()?;
    if kind == PoseKind::Odometry {
        r.skip_string()?;
    }
    Ok((stamp, r.pose()?))
}

/// The stamp (ns, `None` when zero) and twist of a `TwistStamped`, without allocating.
pub(crate) fn decode_stamped_twist(buf: &[u8]) -> Result<(Option<u64>, Twist), MessageError> {
    let mut r = Reader::new(buf)?;
    Ok((r.stamp()?, r.twist()?))
}

/// Decodes `geometry_msgs/msg/PoseStamped`.
pub fn decode_pose_stamped(buf: &[u8]) -> Result<PoseStamped, MessageError> {
    let mut r = Reader::new(buf)?;
    Ok(PoseStamped {
        header: r.header()?,
        pose: r.pose()?,
    })
}

/// Decodes `geometry_msgs/msg/PoseWithCovarianceStamped` (the covariance is skipped).
pub fn decode_pose_with_covariance_stamped(buf: &[u8]) -> Result<PoseStamped, MessageError> {
    let mut r = Reader::new(buf)?;
    let header = r.header()?;
    let pose = r.pose()?;
    r.skip_f64s(36)?;
    Ok(PoseStamped { header, pose })
}

/// Decodes the header and `pose.pose` of `nav_msgs/msg/Odometry` (the rest is not read).
pub fn decode_odometry(buf: &[u8]) -> Result<PoseStamped, MessageError> {
    let mut r = Reader::new(buf)?;
    let header = r.header()?;
    let _child_frame_id = r.string()?;
    let pose = r.pose()?;
    Ok(PoseStamped { header, pose })
}

/// Decodes `geometry_msgs/msg/Twist`.
pub fn decode_twist(buf: &[u8]) -> Result<Twist, MessageError> {
    Reader::new(buf)?.twist()
}

/// Decodes `geometry_msgs/msg/TwistStamped`.
pub fn decode_twist_stamped(buf: &[u8]) -> Result<(Header, Twist), MessageError> {
    let mut r = Reader::new(buf)?;
    Ok((r.header()?, r.twist()?))
}

/// A CDR writer (little-endian unless asked otherwise).
struct Writer {
    buf: Vec<u8>,
    little: bool,
}

impl Writer {
    fn new(little: bool) -> Self {
        let mut buf = Vec::with_capacity(128);
        buf.extend_from_slice(if little { &[0, 1, 0, 0] } else { &[0, 0, 0, 0] });
        Self { buf, little }
    }
    fn align(&mut self, n: usize) {
        while !(self.buf.len() - 4).is_multiple_of(n) {
            self.buf.push(0);
        }
    }
    fn u32(&mut self, v: u32) {
        self.align(4);
        let b = if self.little {
            v.to_le_bytes()
        } else {
            v.to_be_bytes()
        };
        self.buf.extend_from_slice(&b);
    }
    fn f64(&mut self, v: f64) {
        self.align(8);
        let b = if self.little {
            v.to_le_bytes()
        } else {
            v.to_be_bytes()
        };
        self.buf.extend_from_slice(&b);
    }
    fn string(&mut self, s: &str) {
        self.u32(u32::try_from(s.len() + 1).unwrap_or(u32::MAX));
        self.buf.extend_from_slice(s.as_bytes());
        self.buf.push(0);
    }
    fn header(&mut self, h: &Header) {
        self.u32(h.sec.cast_unsigned());
        self.u32(h.nanosec);
        self.string(&h.frame_id);
    }
    fn pose(&mut self, p: &Pose) {
        for v in p.position.iter().chain(&p.orientation) {
            self.f64(*v);
        }
    }
    fn twist(&mut self, t: &Twist) {
        for v in t.linear.iter().chain(&t.angular) {
            self.f64(*v);
        }
    }
}

/// Encodes `geometry_msgs/msg/PoseStamped` (little-endian CDR).
#[must_use]
pub fn encode_pose_stamped(m: &PoseStamped) -> Vec<u8> {
    encode_pose_stamped_endian(m, true)
}

/// Encodes `geometry_msgs/msg/PoseStamped` with the chosen byte order.
#[must_use]
pub fn encode_pose_stamped_endian(m: &PoseStamped, little: bool) -> Vec<u8> {
    let mut w = Writer::new(little);
    w.header(&m.header);
    w.pose(&m.pose);
    w.buf
}

/// Encodes `geometry_msgs/msg/PoseWithCovarianceStamped` with the given covariance.
#[must_use]
pub fn encode_pose_with_covariance_stamped(m: &PoseStamped, covariance: &[f64; 36]) -> Vec<u8> {
    let mut w = Writer::new(true);
    w.header(&m.header);
    w.pose(&m.pose);
    for v in covariance {
        w.f64(*v);
    }
    w.buf
}

/// Encodes `nav_msgs/msg/Odometry` with the given pose, child frame and twist (covariances
/// zero).
#[must_use]
pub fn encode_odometry(m: &PoseStamped, child_frame_id: &str, twist: &Twist) -> Vec<u8> {
    let mut w = Writer::new(true);
    w.header(&m.header);
    w.string(child_frame_id);
    w.pose(&m.pose);
    for _ in 0..36 {
        w.f64(0.0);
    }
    w.twist(twist);
    for _ in 0..36 {
        w.f64(0.0);
    }
    w.buf
}

/// Encodes `geometry_msgs/msg/Twist`.
#[must_use]
pub fn encode_twist(t: &Twist) -> Vec<u8> {
    let mut w = Writer::new(true);
    w.twist(t);
    w.buf
}

/// Encodes `geometry_msgs/msg/TwistStamped`.
#[must_use]
pub fn encode_twist_stamped(h: &Header, t: &Twist) -> Vec<u8> {
    let mut w = Writer::new(true);
    w.header(h);
    w.twist(t);
    w.buf
}

/// Yaw (rotation about z) of a quaternion `[x, y, z, w]`: `atan2(2(wz + xy), w^2 + x^2 -
/// y^2 - z^2)`. Invariant under `q -> -q` and under scaling, so unnormalised and
/// sign-flipped quaternions (as motion capture streams send) give the same yaw.
pub fn quaternion_yaw(q: [f64; 4]) -> Result<f64, MessageError> {
    let [x, y, z, w] = q;
    for (field, v) in [
        ("orientation.x", x),
        ("orientation.y", y),
        ("orientation.z", z),
        ("orientation.w", w),
    ] {
        if !v.is_finite() {
            return Err(MessageError::BadNumber { field, value: v });
        }
    }
    let n2 = x * x + y * y + z * z + w * w;
    if n2 < 1e-12 {
        return Err(MessageError::BadNumber {
            field: "orientation (norm)",
            value: n2.sqrt(),
        });
    }
    Ok((2.0 * (w * z + x * y)).atan2(w * w + x * x - y * y - z * z))
}

/// The quaternion `[x, y, z, w]` of a rotation by `yaw` about z.
#[must_use]
pub fn yaw_quaternion(yaw: f64) -> [f64; 4] {
    let (s, c) = (yaw / 2.0).sin_cos();
    [0.0, 0.0, s, c]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> PoseStamped {
        PoseStamped {
            header: Header {
                sec: 1_700_000_000,
                nanosec: 123_456_789,
                frame_id: "odom".into(),
            },
            pose: Pose {
                position: [1.5, -2.25, 0.0],
                orientation: yaw_quaternion(0.7),
            },
        }
    }

    #[test]
    fn pose_stamped_layout_is_plain_cdr() {
        let b = encode_pose_stamped(&sample());
        // header 4 + sec 4 + nanosec 4 + len 4 + "odom\0" 5 = 21, pad to 8-aligned (rel. 24)
        // then 7 doubles.
        assert_eq!(b.len(), 4 + 24 + 56);
        assert_eq!(&b[12..16], &5u32.to_le_bytes());
        assert_eq!(&b[16..21], b"odom\0");
        assert_eq!(&b[28..36], &1.5f64.to_le_bytes());
    }

    #[test]
    fn round_trips_in_both_byte_orders() {
        let m = sample();
        for little in [true, false] {
            let b = encode_pose_stamped_endian(&m, little);
            assert_eq!(decode_pose_stamped(&b).unwrap(), m);
        }
        let t = Twist {
            linear: [0.3, -0.1, 0.0],
            angular: [0.0, 0.0, 0.5],
        };
        assert_eq!(decode_twist(&encode_twist(&t)).unwrap(), t);
        assert_eq!(
            decode_twist_stamped(&encode_twist_stamped(&m.header, &t)).unwrap(),
            (m.header.clone(), t)
        );
        assert_eq!(
            decode_odometry(&encode_odometry(&m, "base_link", &t)).unwrap(),
            m
        );
        let cov = [0.5; 36];
        assert_eq!(
            decode_pose_with_covariance_stamped(&encode_pose_with_covariance_stamped(&m, &cov))
                .unwrap(),
            m
        );
    }

    #[test]
    fn fast_decoders_agree_with_the_full_ones() {
        let m = sample();
        let t = Twist {
            linear: [0.1, 0.2, 0.3],
            angular: [0.4, 0.5, 0.6],
        };
        let stamp = m.header.stamp_ns();
        for (kind, bytes) in [
            (PoseKind::PoseStamped, encode_pose_stamped(&m)),
            (PoseKind::Odometry, encode_odometry(&m, "base_link", &t)),
            (
                PoseKind::PoseWithCovarianceStamped,
                encode_pose_with_covariance_stamped(&m, &[0.0; 36]),
            ),
        ] {
            assert_eq!(decode_stamped_pose(kind, &bytes).unwrap(), (stamp, m.pose));
        }
        let b = encode_twist_stamped(&m.header, &t);
        assert_eq!(decode_stamped_twist(&b).unwrap(), (stamp, t));
        let zero = PoseStamped::default();
        assert_eq!(
            decode_stamped_pose(PoseKind::PoseStamped, &encode_pose_stamped(&zero))
                .unwrap()
                .0,
            None
        );
    }

    #[test]
    fn bad_payloads_are_errors() {
        let b = encode_pose_stamped(&sample());
        for cut in 0..b.len() {
            assert!(decode_pose_stamped(&b[..cut]).is_err(), "cut at {cut}");
        }
        let mut bad = b.clone();
        bad[1] = 3;
        assert!(matches!(
            decode_pose_stamped(&bad),
            Err(MessageError::CdrEncapsulation([0, 3]))
        ));
        let mut no_nul = b;
        no_nul[20] = b'x';
        assert!(matches!(
            decode_pose_stamped(&no_nul),
            Err(MessageError::CdrString { .. })
        ));
    }

    #[test]
    fn yaw_ignores_quaternion_sign_and_scale() {
        for yaw in [-3.1, -1.0, 0.0, 0.4, 3.0, std::f64::consts::PI] {
            let q = yaw_quaternion(yaw);
            let neg = q.map(|v| -v);
            let scaled = q.map(|v| 2.5 * v);
            for qq in [q, neg, scaled] {
                let got = quaternion_yaw(qq).unwrap();
                assert!(exp_core::wrap_angle(got - yaw).abs() < 1e-12, "{yaw} {got}");
            }
        }
        assert!(quaternion_yaw([0.0; 4]).is_err());
        assert!(quaternion_yaw([0.0, 0.0, f64::NAN, 1.0]).is_err());
    }
}
