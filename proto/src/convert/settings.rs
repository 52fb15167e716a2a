//! Simulation and decode settings.

use super::ConvertError;
use crate::v1;
use sim::Settings;

/// The largest `max_modules` a request may ask for: twenty times the paper's 50, far beyond any
/// experiment, but small enough that no request can make a worker lay out or simulate an absurd body.
pub const MAX_DECODE_MODULES: usize = 1000;

/// Simulation settings as a message.
pub fn sim_settings_to_proto(settings: &Settings) -> v1::SimSettings {
    v1::SimSettings {
        duration: settings.duration,
        timestep: settings.timestep,
        control_rate: settings.control_rate,
        sample_rate: settings.sample_rate,
        record_trajectory: settings.record_trajectory,
    }
}

/// Simulation settings from a message, checked with [`Settings::validate`]; zeros are rejected.
pub fn sim_settings_from_proto(settings: &v1::SimSettings) -> Result<Settings, ConvertError> {
    let s = Settings {
        duration: settings.duration,
        timestep: settings.timestep,
        control_rate: settings.control_rate,
        sample_rate: settings.sample_rate,
        record_trajectory: settings.record_trajectory,
    };
    s.validate()?;
    Ok(s)
}

/// The decode settings for a module limit.
pub fn decode_settings_to_proto(max_modules: usize) -> v1::DecodeSettings {
    v1::DecodeSettings {
        // Saturate: a limit beyond u32 is rejected on the way back in anyway.
        max_modules: u32::try_from(max_modules).unwrap_or(u32::MAX),
    }
}

/// The module limit from decode settings, in `1..=MAX_DECODE_MODULES`.
pub fn decode_settings_from_proto(settings: &v1::DecodeSettings) -> Result<usize, ConvertError> {
    let value = settings.max_modules;
    match usize::try_from(value) {
        Ok(n) if (1..=MAX_DECODE_MODULES).contains(&n) => Ok(n),
        _ => Err(ConvertError::MaxModules {
            value,
            max: MAX_DECODE_MODULES,
        }),
    }
}
