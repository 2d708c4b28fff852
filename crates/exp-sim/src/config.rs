//! Simulator configuration: dynamics step, solver, contact, uncertainty and robot limits.

use exp_core::Footprint;
use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};

/// The pushing robot: an omnidirectional base, velocity-commanded in its own frame.
///
/// The robot is a dynamic body whose velocity servo tracks the acceleration-limited command
/// with bounded force and torque (like a real base's motor limits). That is what lets it stall
/// against an object pinned to a wall instead of pushing it through.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RobotConfig {
    /// Footprint in the robot frame (default: a 0.5 m square, flat bumper at +x).
    pub footprint: Footprint,
    /// Mass, kg.
    pub mass_kg: f64,
    /// Yaw inertia about its origin, kg m^2.
    pub yaw_inertia_kgm2: f64,
    /// Largest linear speed; faster commands are scaled down, m/s.
    pub max_speed_mps: f64,
    /// Largest yaw rate; faster commands are clamped, rad/s.
    pub max_yaw_rate_radps: f64,
    /// Linear acceleration limit of the velocity reference, m/s^2.
    pub max_accel_mps2: f64,
    /// Angular acceleration limit of the velocity reference, rad/s^2.
    pub max_yaw_accel_radps2: f64,
    /// Largest force the drive exerts to track the reference, N.
    pub max_force_n: f64,
    /// Largest torque the drive exerts to track the reference, N m.
    pub max_torque_nm: f64,
}

impl RobotConfig {
    /// The default robot with a round footprint of `radius_m` (CoBot is round). Pushing a
    /// flat face through a single point contact is yaw-unstable: the object pivots about the
    /// contact, so pushes spread far more than with the default flat bumper.
    #[must_use]
    pub fn round(radius_m: f64) -> Self {
        Self {
            footprint: Footprint {
                parts: vec![exp_core::ConvexPart::Circle {
                    center: [0.0, 0.0],
                    radius: radius_m,
                }],
            },
            ..Self::default()
        }
    }
}

impl Default for RobotConfig {
    fn default() -> Self {
        Self {
            // A square base with a flat bumper: a flat front pushes a flat face through two
            // contact points, which holds the object's yaw; a round bumper is a single point
            // the object pivots about (see [`RobotConfig::round`]).
            footprint: Footprint {
                parts: vec![exp_core::ConvexPart::Polygon {
                    points: vec![[-0.25, -0.25], [0.25, -0.25], [0.25, 0.25], [-0.25, 0.25]],
                }],
            },
            // CoBot-sized base: ~40 kg; uniform square plate inertia m (a^2 + b^2) / 12.
            mass_kg: 40.0,
            yaw_inertia_kgm2: 1.67,
            max_speed_mps: 1.0,
            max_yaw_rate_radps: 2.0,
            max_accel_mps2: 1.0,
            max_yaw_accel_radps2: 4.0,
            max_force_n: 300.0,
            max_torque_nm: 60.0,
        }
    }
}

/// Contact between the robot, the object and obstacles.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ContactConfig {
    /// Coulomb friction coefficient mu_c between robot and object.
    pub robot_object_friction: f64,
    /// Friction coefficient of the object and robot against obstacles and walls.
    pub obstacle_friction: f64,
    /// Shapes closer than this get speculative contact rows (no tunnelling), metres.
    pub speculative_margin_m: f64,
    /// Penetration recovery stiffness (soft contact, Box2D v3 style), Hz.
    pub contact_hertz: f64,
    /// Penetration recovery damping ratio.
    pub damping_ratio: f64,
    /// Largest penetration recovery speed, m/s.
    pub max_push_out_mps: f64,
    /// Closer than this to an obstacle counts as touching it (a collision event), metres.
    pub touch_tolerance_m: f64,
}

impl Default for ContactConfig {
    fn default() -> Self {
        Self {
            robot_object_friction: 0.5,
            obstacle_friction: 0.3,
            speculative_margin_m: 0.02,
            contact_hertz: 30.0,
            damping_ratio: 10.0,
            max_push_out_mps: 0.5,
            touch_tolerance_m: 1e-3,
        }
    }
}

/// Gaussian noise on observed poses (ground truth stays available).
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct ObservationNoise {
    /// Standard deviation of x and y, metres.
    pub position_std_m: f64,
    /// Standard deviation of yaw, radians.
    pub yaw_std_rad: f64,
}

/// When the world counts as at rest.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct RestThresholds {
    /// Speed of the centre of mass (object) and origin (robot) below this, m/s.
    pub linear_mps: f64,
    /// Yaw rate below this, rad/s.
    pub angular_radps: f64,
}

impl Default for RestThresholds {
    fn default() -> Self {
        Self {
            linear_mps: 1e-4,
            angular_radps: 1e-3,
        }
    }
}

/// Everything about a simulation except the object and the map.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SimConfig {
    /// The fixed dynamics step, seconds (1 ms by default; `advance` takes whole steps).
    pub dt_secs: f64,
    /// Gauss-Seidel passes per step over all constraint rows.
    pub solver_iterations: u32,
    /// Gravity, m/s^2 (wheel loads).
    pub gravity_mps2: f64,
    /// Per-run variation of each wheel's friction parameters: every c_rr, mu_lat and swivel
    /// torque is multiplied by its own factor exp(sigma z), z ~ N(0, 1). 0 turns it off.
    pub friction_variation: f64,
    /// Noise on observed poses.
    pub observation_noise: ObservationNoise,
    /// Contact parameters.
    pub contact: ContactConfig,
    /// The robot.
    pub robot: RobotConfig,
    /// Rest detection.
    pub rest: RestThresholds,
}

impl Default for SimConfig {
    fn default() -> Self {
        Self {
            dt_secs: 1e-3,
            solver_iterations: 8,
            gravity_mps2: 9.81,
            friction_variation: 0.1,
            observation_noise: ObservationNoise::default(),
            contact: ContactConfig::default(),
            robot: RobotConfig::default(),
            rest: RestThresholds::default(),
        }
    }
}

impl SimConfig {
    /// The default configuration with every random variation except the initial caster
    /// angles turned off (no friction variation, no observation noise): for tests that
    /// compare against formulas.
    #[must_use]
    pub fn deterministic() -> Self {
        Self {
            friction_variation: 0.0,
            ..Self::default()
        }
    }

    /// Checks every value.
    pub fn validate(&self) -> Result<()> {
        let pos = |field: &'static str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::InvalidConfig {
                    field,
                    reason: format!("must be a positive finite number, got {v}"),
                })
            }
        };
        let nonneg = |field: &'static str, v: f64| {
            if v.is_finite() && v >= 0.0 {
                Ok(())
            } else {
                Err(Error::InvalidConfig {
                    field,
                    reason: format!("must be a non-negative finite number, got {v}"),
                })
            }
        };
        pos("dt_secs", self.dt_secs)?;
        if self.dt_secs > 0.01 {
            return Err(Error::InvalidConfig {
                field: "dt_secs",
                reason: format!(
                    "the dynamics step must be 10 ms or finer, got {} s",
                    self.dt_secs
                ),
            });
        }
        if self.solver_iterations == 0 || self.solver_iterations > 1000 {
            return Err(Error::InvalidConfig {
                field: "solver_iterations",
                reason: format!("must be in 1..=1000, got {}", self.solver_iterations),
            });
        }
        pos("gravity_mps2", self.gravity_mps2)?;
        nonneg("friction_variation", self.friction_variation)?;
        nonneg(
            "observation_noise.position_std_m",
            self.observation_noise.position_std_m,
        )?;
        nonneg(
            "observation_noise.yaw_std_rad",
            self.observation_noise.yaw_std_rad,
        )?;
        let c = &self.contact;
        nonneg("contact.robot_object_friction", c.robot_object_friction)?;
        nonneg("contact.obstacle_friction", c.obstacle_friction)?;
        pos("contact.speculative_margin_m", c.speculative_margin_m)?;
        pos("contact.contact_hertz", c.contact_hertz)?;
        pos("contact.damping_ratio", c.damping_ratio)?;
        pos("contact.max_push_out_mps", c.max_push_out_mps)?;
        pos("contact.touch_tolerance_m", c.touch_tolerance_m)?;
        let r = &self.robot;
        r.footprint
            .validate("robot.footprint")
            .map_err(|e| Error::InvalidConfig {
                field: "robot.footprint",
                reason: e.to_string(),
            })?;
        pos("robot.mass_kg", r.mass_kg)?;
        pos("robot.yaw_inertia_kgm2", r.yaw_inertia_kgm2)?;
        pos("robot.max_speed_mps", r.max_speed_mps)?;
        pos("robot.max_yaw_rate_radps", r.max_yaw_rate_radps)?;
        pos("robot.max_accel_mps2", r.max_accel_mps2)?;
        pos("robot.max_yaw_accel_radps2", r.max_yaw_accel_radps2)?;
        pos("robot.max_force_n", r.max_force_n)?;
        pos("robot.max_torque_nm", r.max_torque_nm)?;
        pos("rest.linear_mps", self.rest.linear_mps)?;
        pos("rest.angular_radps", self.rest.angular_radps)?;
        Ok(())
    }
}
