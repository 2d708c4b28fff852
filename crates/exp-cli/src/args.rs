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

/// Parses the path of an SVG picture, which gets a PNG of the same name beside it: a
/// `.png` path would have the PNG overwrite the SVG, so it is refused.
pub fn parse_svg_path(s: &str) -> Result<std::path::PathBuf, String> {
    let path = std::path::PathBuf::from(s);
    if path
        .extension()
        .is_some_and(|e| e.eq_ignore_ascii_case("png"))
    {
        return Err(format!(
            "`{s}` ends in .png: give the SVG's path (for example picture.svg); the PNG is \
             written beside it"
        ));
    }
    Ok(path)
}

/// Parses a configuration of the method by the name the benchmark reports it under
/// (`full`, `no-sigma`, ...), with a message that lists the names.
pub fn parse_variant(s: &str) -> anyhow::Result<exp_lab::eval::Variant> {
    use anyhow::Context as _;
    use exp_lab::eval::Variant;
    Variant::ALL
        .into_iter()
        .find(|v| v.name() == s)
        .with_context(|| {
            let names: Vec<&str> = Variant::ALL.iter().map(|v| v.name()).collect();
            format!(
                "unknown variant `{s}` (expected one of {})",
                names.join(", ")
            )
        })
}

#[cfg(test)]
mod tests {
    use super::*;
    use exp_core::{Global, Object};

    #[test]
    fn an_svg_path_may_not_be_the_png_beside_it() {
        assert!(parse_svg_path("out/plan.svg").is_ok());
        assert!(parse_svg_path("plan").is_ok());
        assert!(parse_svg_path("plan.PNG").unwrap_err().contains(".png"));
    }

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
