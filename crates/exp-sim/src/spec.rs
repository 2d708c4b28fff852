//! Object descriptions: the data files in `fixtures/objects/*.toml` and the built-in objects.
//!
//! # File format
//!
//! SI units throughout (metres, kilograms, newtons, seconds); positions are in the object
//! frame, whose origin is the footprint's reference point (the pose that
//! [`Observation::object`](exp_core::Observation) reports). Wheel parameters can be given once
//! in `[wheel_defaults]` and overridden per wheel.
//!
//! ```toml
//! name = "tiny-cart"                # short name for reports
//! description = "a test cart"       # optional
//! mass_kg = 10.0                    # total mass
//! yaw_inertia_kgm2 = 0.5            # about the vertical axis through the centre of mass
//! com = [0.0, 0.0]                  # centre of mass, object frame
//!
//! [footprint]                       # exp_core::Footprint: union of convex parts
//! parts = [{ kind = "polygon", points = [[-0.3, -0.2], [0.3, -0.2], [0.3, 0.2], [-0.3, 0.2]] }]
//!
//! [wheel_defaults]
//! kind = "swivel"                   # swivel | fixed
//! trail_m = 0.03                    # kingpin -> contact offset (swivel only)
//! radius_m = 0.03                   # wheel radius (informational, drawings)
//! rolling_resistance = 0.01         # c_rr: rolling force / normal load
//! lateral_friction = 0.6            # mu_lat: sideways skid friction coefficient
//! swivel_friction_nm = 0.03         # kingpin bearing friction torque (swivel only)
//! scrub_radius_m = 0.003            # scrub torque = mu_lat * N * scrub_radius (swivel only)
//!
//! [[wheels]]
//! mount = [0.25, 0.15]              # kingpin (swivel) or contact point (fixed), object frame
//! [[wheels]]
//! mount = [0.25, -0.15]
//! [[wheels]]
//! mount = [-0.25, 0.15]
//! kind = "fixed"
//! heading_deg = 0.0                 # rolling direction of a fixed wheel, object frame
//! [[wheels]]
//! mount = [-0.25, -0.15]
//! kind = "fixed"
//! ```
//!
//! Loading checks every number (finite, in range), the footprint (convex counter-clockwise
//! parts) and that the centre of mass lies strictly inside the wheel base (every wheel
//! carries a positive load); errors name the object and the field.

use std::path::Path;

use exp_core::Footprint;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The built-in objects: name and file text (the fixture files, embedded at compile time).
const BUILTINS: [(&str, &str); 4] = [
    (
        "chair",
        include_str!("../../../fixtures/objects/chair.toml"),
    ),
    (
        "tray-cart",
        include_str!("../../../fixtures/objects/tray-cart.toml"),
    ),
    (
        "shopping-cart",
        include_str!("../../../fixtures/objects/shopping-cart.toml"),
    ),
    (
        "stool",
        include_str!("../../../fixtures/objects/stool.toml"),
    ),
];

/// How a wheel is mounted.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum WheelKind {
    /// A caster on a vertical kingpin with a trail: it swivels to follow its mount's velocity.
    Swivel,
    /// A wheel on a fixed axle: it rolls along `heading` and resists sideways motion.
    Fixed,
}

/// One wheel of an object, validated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WheelSpec {
    /// Kingpin (swivel) or contact point (fixed) in the object frame, metres.
    pub mount: [f64; 2],
    /// Swivel caster or fixed wheel.
    pub kind: WheelKind,
    /// Horizontal offset kingpin -> contact point, metres (swivel; 0 for fixed wheels).
    pub trail_m: f64,
    /// Wheel radius, metres. The planar model needs no wheel spin; kept for drawings and
    /// plausibility (a trail much larger than the radius is unusual).
    pub radius_m: f64,
    /// Rolling-resistance coefficient c_rr: the rolling force is at most c_rr * N.
    pub rolling_resistance: f64,
    /// Sideways (skid) friction coefficient mu_lat.
    pub lateral_friction: f64,
    /// Kingpin bearing friction torque, N m (swivel only).
    pub swivel_friction_nm: f64,
    /// Effective scrub radius of the tyre patch, metres: scrub torque = mu_lat * N * this.
    pub scrub_radius_m: f64,
    /// Rolling direction of a fixed wheel in the object frame, radians (0 = along +x).
    pub heading: f64,
}

/// An object: mass properties, footprint and wheels, validated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ObjectSpec {
    /// Short name (`chair`).
    pub name: String,
    /// One line about it.
    pub description: String,
    /// Total mass, kg.
    pub mass_kg: f64,
    /// Moment of inertia about the vertical axis through the centre of mass, kg m^2.
    pub yaw_inertia_kgm2: f64,
    /// Centre of mass in the object frame, metres.
    pub com: [f64; 2],
    /// The footprint used for contact with the robot and obstacles.
    pub footprint: Footprint,
    /// The wheels.
    pub wheels: Vec<WheelSpec>,
}

#[derive(Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObject {
    name: String,
    #[serde(default)]
    description: String,
    mass_kg: f64,
    yaw_inertia_kgm2: f64,
    #[serde(default)]
    com: [f64; 2],
    footprint: Footprint,
    #[serde(default)]
    wheel_defaults: RawWheel,
    wheels: Vec<RawWheel>,
}

#[derive(Debug, Default, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
struct RawWheel {
    mount: Option<[f64; 2]>,
    kind: Option<WheelKind>,
    trail_m: Option<f64>,
    radius_m: Option<f64>,
    rolling_resistance: Option<f64>,
    lateral_friction: Option<f64>,
    swivel_friction_nm: Option<f64>,
    scrub_radius_m: Option<f64>,
    heading_deg: Option<f64>,
}

impl ObjectSpec {
    /// The names of the built-in objects.
    #[must_use]
    pub fn builtin_names() -> Vec<&'static str> {
        BUILTINS.iter().map(|(n, _)| *n).collect()
    }

    /// A built-in object by name (`chair`, `tray-cart`, `shopping-cart`, `stool`).
    pub fn builtin(name: &str) -> Result<Self> {
        match BUILTINS.iter().find(|(n, _)| *n == name) {
            Some((n, text)) => Self::from_toml_str(text, n),
            None => Err(Error::UnknownObject {
                name: name.to_owned(),
                builtins: Self::builtin_names().join(", "),
            }),
        }
    }

    /// What `--object` accepts everywhere in the CLI: a built-in name, or a path to an object
    /// file. Built-in names win over files of the same name in the working directory.
    pub fn resolve(name_or_path: &str) -> Result<Self> {
        if BUILTINS.iter().any(|(n, _)| *n == name_or_path) {
            return Self::builtin(name_or_path);
        }
        let path = Path::new(name_or_path);
        if path.is_file() {
            return Self::load(path);
        }
        Err(Error::UnknownObject {
            name: name_or_path.to_owned(),
            builtins: Self::builtin_names().join(", "),
        })
    }

    /// Reads and validates an object file. Errors name the file.
    pub fn load(path: impl AsRef<Path>) -> Result<Self> {
        let path = path.as_ref();
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io {
            path: path.to_owned(),
            source,
        })?;
        Self::from_toml_str(&text, &path.display().to_string())
    }

    /// Parses and validates an object description; `source` names it in errors (a file
    /// name or the built-in name).
    pub fn from_toml_str(text: &str, source: &str) -> Result<Self> {
        let raw: RawObject = toml::from_str(text).map_err(|e| Error::Toml {
            object: source.to_owned(),
            source: e,
        })?;
        let wheels = raw
            .wheels
            .iter()
            .enumerate()
            .map(|(i, w)| merge_wheel(source, i, w, &raw.wheel_defaults))
            .collect::<Result<Vec<_>>>()?;
        let spec = Self {
            name: raw.name,
            description: raw.description,
            mass_kg: raw.mass_kg,
            yaw_inertia_kgm2: raw.yaw_inertia_kgm2,
            com: raw.com,
            footprint: raw.footprint,
            wheels,
        };
        spec.validate_as(source)?;
        Ok(spec)
    }

    /// Checks every value; `source` names the object in errors.
    pub fn validate_as(&self, source: &str) -> Result<()> {
        let bad = |field: &str, reason: String| Error::InvalidObject {
            object: source.to_owned(),
            field: field.to_owned(),
            reason,
        };
        positive(source, "mass_kg", self.mass_kg)?;
        positive(source, "yaw_inertia_kgm2", self.yaw_inertia_kgm2)?;
        if !self.com.iter().all(|v| v.is_finite()) {
            return Err(bad("com", format!("must be finite, got {:?}", self.com)));
        }
        self.footprint
            .validate("footprint")
            .map_err(|e| bad("footprint", e.to_string()))?;
        if self.wheels.len() < 3 {
            return Err(bad(
                "wheels",
                format!(
                    "an object needs at least 3 wheels to stand, got {}",
                    self.wheels.len()
                ),
            ));
        }
        for (i, w) in self.wheels.iter().enumerate() {
            let f = |name: &str| format!("wheels[{i}].{name}");
            if !w.mount.iter().all(|v| v.is_finite()) {
                return Err(bad(
                    &f("mount"),
                    format!("must be finite, got {:?}", w.mount),
                ));
            }
            positive(source, &f("radius_m"), w.radius_m)?;
            in_range(
                source,
                &f("rolling_resistance"),
                w.rolling_resistance,
                0.0,
                1.0,
            )?;
            positive(source, &f("lateral_friction"), w.lateral_friction)?;
            in_range(source, &f("lateral_friction"), w.lateral_friction, 0.0, 5.0)?;
            in_range(
                source,
                &f("swivel_friction_nm"),
                w.swivel_friction_nm,
                0.0,
                100.0,
            )?;
            in_range(source, &f("scrub_radius_m"), w.scrub_radius_m, 0.0, 1.0)?;
            if !w.heading.is_finite() {
                return Err(bad(
                    &f("heading_deg"),
                    format!("must be finite, got {}", w.heading),
                ));
            }
            match w.kind {
                WheelKind::Swivel => positive(source, &f("trail_m"), w.trail_m)?,
                WheelKind::Fixed => in_range(source, &f("trail_m"), w.trail_m, 0.0, 0.0)?,
            }
        }
        let loads = self.loads_unchecked(1.0);
        match loads {
            Some(l) if l.iter().all(|&n| n > 1e-6) => Ok(()),
            Some(l) => Err(bad(
                "com",
                format!(
                    "centre of mass {:?} is not strictly inside the wheel base (relative wheel loads {:?})",
                    self.com,
                    l.iter()
                        .map(|n| (n * 1e3).round() / 1e3)
                        .collect::<Vec<_>>()
                ),
            )),
            None => Err(bad(
                "wheels",
                "wheel mounts are collinear; the object would tip over".into(),
            )),
        }
    }

    /// The object's footprint (body frame), as the planner and the experience library use it.
    #[must_use]
    pub fn footprint(&self) -> Footprint {
        self.footprint.clone()
    }

    /// Number of swivel casters.
    #[must_use]
    pub fn swivel_count(&self) -> usize {
        self.wheels
            .iter()
            .filter(|w| w.kind == WheelKind::Swivel)
            .count()
    }

    /// Static normal load on each wheel, newtons, for gravity `g_mps2`: the rigid plate on
    /// equal springs, N_i = m g [1/n - (r_i - rbar)^T S^-1 rbar] with r_i the wheel's contact
    /// point from the centre of mass and S = sum (r_i - rbar)(r_i - rbar)^T. The loads sum to
    /// m g with zero net moment about the centre of mass.
    #[must_use]
    pub fn wheel_loads(&self, g_mps2: f64) -> Vec<f64> {
        self.loads_unchecked(self.mass_kg * g_mps2)
            .unwrap_or_else(|| vec![0.0; self.wheels.len()])
    }

    /// Loads for total weight `weight`; `None` for a singular (collinear) wheel layout.
    fn loads_unchecked(&self, weight: f64) -> Option<Vec<f64>> {
        let n = self.wheels.len() as f64;
        // Contact points for swivel casters are taken at the kingpin: the contact circles it
        // at the trail, a few centimetres, and the average over caster angles is the kingpin.
        let r: Vec<[f64; 2]> = self
            .wheels
            .iter()
            .map(|w| [w.mount[0] - self.com[0], w.mount[1] - self.com[1]])
            .collect();
        let rbar = [
            r.iter().map(|p| p[0]).sum::<f64>() / n,
            r.iter().map(|p| p[1]).sum::<f64>() / n,
        ];
        let (mut sxx, mut sxy, mut syy) = (0.0, 0.0, 0.0);
        for p in &r {
            let (dx, dy) = (p[0] - rbar[0], p[1] - rbar[1]);
            sxx += dx * dx;
            sxy += dx * dy;
            syy += dy * dy;
        }
        let det = sxx * syy - sxy * sxy;
        let scale = sxx.max(syy).max(1e-12);
        if det.abs() <= 1e-9 * scale * scale {
            return None;
        }
        // S^-1 rbar
        let sx = (syy * rbar[0] - sxy * rbar[1]) / det;
        let sy = (-sxy * rbar[0] + sxx * rbar[1]) / det;
        Some(
            r.iter()
                .map(|p| weight * (1.0 / n - ((p[0] - rbar[0]) * sx + (p[1] - rbar[1]) * sy)))
                .collect(),
        )
    }
}

fn merge_wheel(source: &str, i: usize, w: &RawWheel, d: &RawWheel) -> Result<WheelSpec> {
    let missing = |name: &str| Error::InvalidObject {
        object: source.to_owned(),
        field: format!("wheels[{i}].{name}"),
        reason: "missing (give it per wheel or in [wheel_defaults])".into(),
    };
    let kind = w.kind.or(d.kind).ok_or_else(|| missing("kind"))?;
    let get = |v: Option<f64>, dv: Option<f64>, name: &str| v.or(dv).ok_or_else(|| missing(name));
    let swivel_only = |v: Option<f64>, dv: Option<f64>, name: &str| match kind {
        WheelKind::Swivel => get(v, dv, name),
        WheelKind::Fixed => Ok(v.unwrap_or(0.0)),
    };
    Ok(WheelSpec {
        mount: w.mount.ok_or_else(|| missing("mount"))?,
        kind,
        trail_m: swivel_only(w.trail_m, d.trail_m, "trail_m")?,
        radius_m: get(w.radius_m, d.radius_m, "radius_m")?,
        rolling_resistance: get(
            w.rolling_resistance,
            d.rolling_resistance,
            "rolling_resistance",
        )?,
        lateral_friction: get(w.lateral_friction, d.lateral_friction, "lateral_friction")?,
        swivel_friction_nm: swivel_only(
            w.swivel_friction_nm,
            d.swivel_friction_nm,
            "swivel_friction_nm",
        )?,
        scrub_radius_m: swivel_only(w.scrub_radius_m, d.scrub_radius_m, "scrub_radius_m")?,
        heading: w.heading_deg.unwrap_or(0.0).to_radians(),
    })
}

fn positive(source: &str, field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::InvalidObject {
            object: source.to_owned(),
            field: field.to_owned(),
            reason: format!("must be a positive finite number, got {v}"),
        })
    }
}

fn in_range(source: &str, field: &str, v: f64, lo: f64, hi: f64) -> Result<()> {
    if v.is_finite() && v >= lo && v <= hi {
        Ok(())
    } else {
        Err(Error::InvalidObject {
            object: source.to_owned(),
            field: field.to_owned(),
            reason: format!("must be in [{lo}, {hi}], got {v}"),
        })
    }
}
