//! The CDR decoders of the ROS 2 types the import reads never panic on any payload.
#![no_main]

use exp_store::ros2;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    let _ = ros2::decode_odometry(data);
    let _ = ros2::decode_pose_stamped(data);
    let _ = ros2::decode_pose_with_covariance_stamped(data);
    let _ = ros2::decode_twist(data);
    let _ = ros2::decode_twist_stamped(data);
});
