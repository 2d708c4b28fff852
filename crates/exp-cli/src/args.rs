//! Value parsers shared by the subcommands.
#![allow(dead_code)] // used by the subcommands that plan and run; kept with its tests.

use exp_core::Se2;

/// Parses `x,y,yaw` (metres, metres, radians) into a pose, rejecting malformed numbers,
/// NaN and infinities with a message that names the value.
pub fn parse_pose<A, B>(s: &str) -> Result<Se2<A, B>, String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!(
            "expected x,y,yaw (three comma-separated numbers), got `{s}`"
        ));
    }
    let mut v = [0.0; 3];
    for (slot, (name, text)) in v.iter_mut().zip(["x", "y", "yaw"].iter().zip(&parts)) {
        let x: f64 = text
            .parse()
            .map_err(|_| format!("{name} `{text}` is not a number"))?;
        if !x.is_finite() {
            return Err(format!("{name} must be finite, got `{text}`"));
        }
        *slot = x;
    }
    Se2::from_array(v).map_err(|e| e.to_string())
}

#[cfg(test)]
mod tests {
    use super::*;
    use exp_core::{Global, Object};

    #[test]
    fn poses_parse_and_bad_ones_are_named() {
        let p: Se2<Global, Object> = parse_pose("1, 2.5,-0.5").unwrap();
        assert_eq!(p.to_array(), [1.0, 2.5, -0.5]);
        assert!(
            parse_pose::<Global, Object>("1,2")
                .unwrap_err()
                .contains("three")
        );
        assert!(
            parse_pose::<Global, Object>("1,nan,0")
                .unwrap_err()
                .contains("y must be finite")
        );
        assert!(
            parse_pose::<Global, Object>("1,x,0")
                .unwrap_err()
                .contains("`x` is not a number")
        );
    }
}
