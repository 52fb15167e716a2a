//! Simulation settings, their defaults, and the bounds a request must respect.

use serde::{Deserialize, Serialize};
use thiserror::Error;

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
}

impl Default for Settings {
    fn default() -> Self {
        Settings {
            duration: 30.0,
            // Chosen in the fidelity study against a converged reference (docs/performance.md, "Simulation").
            timestep: 1.0 / 120.0,
            control_rate: 8.0,
            sample_rate: 5.0,
            record_trajectory: false,
        }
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
        let check = |name, value: f64, ok: bool, expected| {
            if ok && value.is_finite() {
                Ok(())
            } else {
                Err(SettingsError {
                    name,
                    value,
                    expected,
                })
            }
        };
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
        Ok(())
    }
}
