//! Object files: built-ins, paths, and clear errors for bad input.

use exp_sim::{Error, ObjectSpec, SimConfig, SimWorld};

#[test]
fn builtins_resolve_and_loads_balance() {
    // Normal loads sum to m g with zero moment about the centre of mass (statics), to
    // rounding.
    for name in ["chair", "tray-cart", "shopping-cart", "stool"] {
        let s = ObjectSpec::resolve(name).unwrap();
        assert_eq!(s.name, name);
        let loads = s.wheel_loads(9.81);
        let total: f64 = loads.iter().sum();
        assert!((total - s.mass_kg * 9.81).abs() < 1e-9, "{name}: {total}");
        let (mut mx, mut my) = (0.0, 0.0);
        for (w, n) in s.wheels.iter().zip(&loads) {
            assert!(*n > 0.0);
            mx += (w.mount[1] - s.com[1]) * n;
            my += (w.mount[0] - s.com[0]) * n;
        }
        assert!(
            mx.abs() < 1e-9 && my.abs() < 1e-9,
            "{name}: moment {mx}, {my}"
        );
    }
    assert_eq!(ObjectSpec::resolve("chair").unwrap().swivel_count(), 5);
    assert_eq!(
        ObjectSpec::resolve("shopping-cart").unwrap().swivel_count(),
        2
    );
}

#[test]
fn paths_resolve_like_names() {
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../../fixtures/objects/stool.toml"
    );
    assert_eq!(
        ObjectSpec::resolve(path).unwrap(),
        ObjectSpec::resolve("stool").unwrap()
    );
}

#[test]
fn unknown_names_list_the_builtins() {
    let e = ObjectSpec::resolve("sofa").unwrap_err();
    assert!(matches!(e, Error::UnknownObject { .. }));
    let msg = e.to_string();
    assert!(
        msg.contains("sofa") && msg.contains("chair") && msg.contains("shopping-cart"),
        "{msg}"
    );
}

/// The error and its sources, as the CLI prints them (`{:#}`).
fn chain(e: &dyn std::error::Error) -> String {
    let mut s = e.to_string();
    let mut cur = e.source();
    while let Some(c) = cur {
        s.push_str(": ");
        s.push_str(&c.to_string());
        cur = c.source();
    }
    s
}

fn with(find: &str, replace: &str) -> String {
    let text = include_str!("../../../../fixtures/objects/tray-cart.toml");
    assert!(text.contains(find), "{find}");
    text.replacen(find, replace, 1)
}

#[test]
fn malformed_files_name_the_field() {
    let cases = [
        (with("mass_kg = 25.0", "mass_kg = nan"), "mass_kg"),
        (with("mass_kg = 25.0", "mass_kg = -3.0"), "mass_kg"),
        (with("trail_m = 0.04 ", "trail_m = inf "), "trail_m"),
        (
            with("rolling_resistance = 0.008", "rolling_resistance = 1.5"),
            "rolling_resistance",
        ),
        (with("com = [0.0, 0.0]", "com = [2.0, 0.0]"), "com"),
        (
            with("mount = [0.37, 0.20]", "mount = [0.37, nan]"),
            "wheels[0].mount",
        ),
        (with("mass_kg = 25.0", "mass_kilos = 25.0"), "mass_kilos"),
        (
            with(
                "[[wheels]]\nmount = [0.37, 0.20]",
                "[[wheels]]\nmount = [0.37, 0.20]\nspin = 3",
            ),
            "spin",
        ),
        (with("kind = \"swivel\"", "kind = \"hover\""), "hover"),
        (
            "name = \"x\"\nmass_kg = 1.0\n".to_owned(),
            "yaw_inertia_kgm2",
        ),
    ];
    for (text, needle) in cases {
        let e = chain(&ObjectSpec::from_toml_str(&text, "bad.toml").unwrap_err());
        assert!(
            e.contains("bad.toml") && e.contains(needle),
            "{needle}: {e}"
        );
    }
    let e = ObjectSpec::resolve(concat!(env!("CARGO_MANIFEST_DIR"), "/Cargo.toml")).unwrap_err();
    assert!(chain(&e).contains("Cargo.toml"), "{e}");
}

#[test]
fn bad_world_arguments_are_errors() {
    let spec = ObjectSpec::resolve("chair").unwrap();
    let cfg = SimConfig {
        dt_secs: f64::NAN,
        ..SimConfig::default()
    };
    assert!(
        SimWorld::new(&spec, None, cfg, 0)
            .unwrap_err()
            .to_string()
            .contains("dt_secs")
    );
    let mut w = SimWorld::new(&spec, None, SimConfig::default(), 0).unwrap();
    assert!(w.advance_by(f64::NAN).is_err());
    assert!(w.advance_by(-1.0).is_err());
    assert!(matches!(
        w.set_caster_angles(&[0.0; 3]),
        Err(Error::CasterCount {
            expected: 5,
            got: 3
        })
    ));
    assert!(
        w.set_caster_angles(&[0.0, 0.0, f64::NAN, 0.0, 0.0])
            .is_err()
    );
    assert!(
        w.set_object_pose(&exp_core::Se2::new_unchecked(f64::NAN, 0.0, 0.0))
            .is_err()
    );
    assert!(
        w.set_external_force([f64::INFINITY, 0.0], [0.0, 0.0])
            .is_err()
    );
}
