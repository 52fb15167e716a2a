//! Simulation and decode settings.

use super::ConvertError;
use crate::v1;
use robot::DecodeSettings;
use sim::Settings;

pub use robot::genotype::MAX_DECODE_MODULES;

/// The most trajectory samples a response may carry: about 3.3 MB of poses, inside the 4 MiB message
/// limit that gRPC clients apply by default.
const MAX_TRAJECTORY_SAMPLES: f64 = 50_000.0;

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
    // A recorded trajectory travels back in the response: bound it so that the answer can be delivered.
    let samples = s.duration * s.sample_rate;
    if s.record_trajectory && samples > MAX_TRAJECTORY_SAMPLES {
        return Err(ConvertError::BadValue {
            field: "settings.sample_rate",
            value: s.sample_rate,
            expected: "with record_trajectory, duration * sample_rate is at most 50000 samples, so that the response fits a gRPC message",
        });
    }
    Ok(s)
}

/// Decode settings as a message.
pub fn decode_settings_to_proto(settings: &DecodeSettings) -> v1::DecodeSettings {
    v1::DecodeSettings {
        // Saturate: a limit beyond u32 is rejected on the way back in anyway.
        max_modules: u32::try_from(settings.max_modules).unwrap_or(u32::MAX),
        neighbour_distance: settings.neighbour_distance,
        weight_scale: settings.weight_scale,
    }
}

/// Decode settings from a message: a module limit in `1..=MAX_DECODE_MODULES`, and the rest checked
/// with [`DecodeSettings::validate`]; zeros are rejected.
pub fn decode_settings_from_proto(
    settings: &v1::DecodeSettings,
) -> Result<DecodeSettings, ConvertError> {
    let value = settings.max_modules;
    let max_modules = match usize::try_from(value) {
        Ok(n) if (1..=MAX_DECODE_MODULES).contains(&n) => n,
        _ => {
            return Err(ConvertError::MaxModules {
                value,
                max: MAX_DECODE_MODULES,
            });
        }
    };
    let s = DecodeSettings {
        max_modules,
        neighbour_distance: settings.neighbour_distance,
        weight_scale: settings.weight_scale,
    };
    s.validate()?;
    Ok(s)
}
