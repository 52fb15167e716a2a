//! Simulation settings, their defaults, and the bounds a request must respect.

use crate::environment::Environment;
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The servo motor's no-load speed (rad/s), 60 degrees in 0.2 s: the default and the highest
/// `servo_speed_limit` (`sim::servo` models the motor).
pub const SERVO_SPEED_LIMIT: f64 = 5.24;

/// How one evaluation is simulated.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Settings {
    /// Simulated seconds.
    pub duration: f64,
    /// Physics step (s).
    pub timestep: f64,
    /// Controller updates per second.
    pub control_rate: f64,
    /// Pose samples per second (balance and trajectory).
    pub sample_rate: f64,
    /// Whether to return the sampled trajectory.
    pub record_trajectory: bool,
    /// How a CPG's y neuron becomes its joint's target.
    // Left out of the stored config at its default, so that configs from before it was a setting still
    // match their databases on resume; likewise `servo_speed_limit`.
    #[serde(skip_serializing_if = "CpgOutput::is_default")]
    pub cpg_output: CpgOutput,
    /// Fastest speed a servo asks of its motor (rad/s), at most the motor's no-load speed
    /// ([`SERVO_SPEED_LIMIT`], the default); the original code's PID clamp made it 1 rad/s.
    #[serde(skip_serializing_if = "is_motor_speed")]
    pub servo_speed_limit: f64,
    /// The ground and its friction (`[sim.environment]`); left out of the stored config when flat at the
    /// default friction, as configs from before environments were.
    #[serde(skip_serializing_if = "Environment::is_default")]
    pub environment: Environment,
}

/// How a CPG's y neuron becomes its joint's target, a fraction of the range in [-1, 1].
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum CpgOutput {
    /// clamp(y, -1, 1).
    #[default]
    Clamp,
    /// clamp(4 tanh(y), -1, 1): the original code's output law (`signal_factor_all` 4 times a tanh) on
    /// this code's symmetric target range.
    FourTanh,
    /// 2 clamp(4 tanh(y), 0, 1) - 1: the original code's output law through its Gazebo position motor,
    /// which maps [0, 1] onto the joint's range, so that y <= 0 aims at -45 degrees.
    FourTanhPositionMotor,
}

impl CpgOutput {
    /// The target for y neuron value `y`.
    pub fn target(self, y: f64) -> f64 {
        match self {
            CpgOutput::Clamp => y.clamp(-1.0, 1.0),
            CpgOutput::FourTanh => (4.0 * y.tanh()).clamp(-1.0, 1.0),
            CpgOutput::FourTanhPositionMotor => 2.0 * (4.0 * y.tanh()).clamp(0.0, 1.0) - 1.0,
        }
    }

    fn is_default(&self) -> bool {
        *self == CpgOutput::default()
    }
}

fn is_motor_speed(v: &f64) -> bool {
    *v == SERVO_SPEED_LIMIT
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            duration: 30.0,
            // Chosen in the fidelity study against a converged reference (docs/performance-simulation.md).
            timestep: 1.0 / 120.0,
            control_rate: 8.0,
            sample_rate: 5.0,
            record_trajectory: false,
            cpg_output: CpgOutput::Clamp,
            servo_speed_limit: SERVO_SPEED_LIMIT,
            environment: Environment::default(),
        }
    }
}

/// `Ok` when `ok` holds of a finite `value`, else the error naming the setting and what it allows.
pub(crate) fn check(
    name: &'static str,
    value: f64,
    ok: bool,
    expected: &'static str,
) -> Result<(), SettingsError> {
    if ok && value.is_finite() {
        Ok(())
    } else {
        Err(SettingsError {
            name,
            value,
            expected,
        })
    }
}

/// A setting outside its sane range.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("setting {name} = {value} is out of range: {expected}")]
pub struct SettingsError {
    /// The setting's name.
    pub name: &'static str,
    /// The offending value.
    pub value: f64,
    /// What is allowed.
    pub expected: &'static str,
}

impl Settings {
    /// Longest evaluation a request may ask for (s).
    pub const MAX_DURATION: f64 = 600.0;

    /// Checks every setting against its sane range.
    pub fn validate(&self) -> Result<(), SettingsError> {
        check(
            "duration",
            self.duration,
            self.duration > 0.0 && self.duration <= Self::MAX_DURATION,
            "0 < duration <= 600 s",
        )?;
        check(
            "timestep",
            self.timestep,
            (1e-4..=0.05).contains(&self.timestep),
            "1e-4 s <= timestep <= 0.05 s",
        )?;
        check(
            "control_rate",
            self.control_rate,
            self.control_rate > 0.0 && self.control_rate <= 1.0 / self.timestep,
            "0 < control_rate <= 1 / timestep",
        )?;
        check(
            "sample_rate",
            self.sample_rate,
            self.sample_rate > 0.0 && self.sample_rate <= 1.0 / self.timestep,
            "0 < sample_rate <= 1 / timestep",
        )?;
        check(
            "servo_speed_limit",
            self.servo_speed_limit,
            self.servo_speed_limit > 0.0 && self.servo_speed_limit <= SERVO_SPEED_LIMIT,
            "0 < servo_speed_limit <= 5.24 rad/s (the motor's no-load speed)",
        )?;
        self.environment.validate()
    }
}
