//! Simulation and decode settings.

use super::ConvertError;
use crate::v1;
use evaluation::{CpgOutput, Environment, GROUND_FRICTION, Ground, Settings};
use robot::{DecodeSettings, NeighbourRule, WeightMapping};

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
        cpg_output: match settings.cpg_output {
            CpgOutput::Clamp => v1::CpgOutput::Clamp,
            CpgOutput::FourTanh => v1::CpgOutput::FourTanh,
            CpgOutput::FourTanhPositionMotor => v1::CpgOutput::FourTanhPositionMotor,
        } as i32,
        servo_speed_limit: settings.servo_speed_limit,
        environment: (!settings.environment.is_default())
            .then(|| environment_to_proto(&settings.environment)),
    }
}

/// An environment as a message.
fn environment_to_proto(e: &Environment) -> v1::Environment {
    use v1::environment::Ground as G;
    let ground = match e.ground {
        Ground::Flat => None,
        Ground::Slope { angle, direction } => Some(G::Slope(v1::SlopeGround { angle, direction })),
        Ground::Rough {
            amplitude,
            wavelength,
            seed,
        } => Some(G::Rough(v1::RoughGround {
            amplitude,
            wavelength,
            seed,
        })),
        Ground::Steps { height, depth } => Some(G::Steps(v1::StepsGround { height, depth })),
    };
    v1::Environment {
        ground,
        friction: e.friction,
    }
}

/// An environment from a message (absent: flat; friction 0: the default); checked with the settings.
fn environment_from_proto(e: Option<&v1::Environment>) -> Environment {
    use v1::environment::Ground as G;
    let Some(e) = e else {
        return Environment::default();
    };
    let ground = match &e.ground {
        None => Ground::Flat,
        Some(G::Slope(s)) => Ground::Slope {
            angle: s.angle,
            direction: s.direction,
        },
        Some(G::Rough(r)) => Ground::Rough {
            amplitude: r.amplitude,
            wavelength: r.wavelength,
            seed: r.seed,
        },
        Some(G::Steps(s)) => Ground::Steps {
            height: s.height,
            depth: s.depth,
        },
    };
    Environment {
        ground,
        friction: if e.friction == 0.0 {
            GROUND_FRICTION
        } else {
            e.friction
        },
    }
}

/// Simulation settings from a message, checked with [`Settings::validate`]; zeros are rejected.
pub fn sim_settings_from_proto(settings: &v1::SimSettings) -> Result<Settings, ConvertError> {
    let cpg_output = match v1::CpgOutput::try_from(settings.cpg_output) {
        Ok(v1::CpgOutput::Clamp) => CpgOutput::Clamp,
        Ok(v1::CpgOutput::FourTanh) => CpgOutput::FourTanh,
        Ok(v1::CpgOutput::FourTanhPositionMotor) => CpgOutput::FourTanhPositionMotor,
        Err(_) => {
            return Err(ConvertError::UnknownEnum {
                field: "settings.cpg_output",
                value: settings.cpg_output,
            });
        }
    };
    let s = Settings {
        duration: settings.duration,
        timestep: settings.timestep,
        control_rate: settings.control_rate,
        sample_rate: settings.sample_rate,
        record_trajectory: settings.record_trajectory,
        cpg_output,
        // Zero is what an older master sends: the motor's own limit, as before the setting existed.
        servo_speed_limit: if settings.servo_speed_limit == 0.0 {
            evaluation::SERVO_SPEED_LIMIT
        } else {
            settings.servo_speed_limit
        },
        environment: environment_from_proto(settings.environment.as_ref()),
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
        allow_joint_on_joint: settings.allow_joint_on_joint,
        neighbour_rule: match settings.neighbour_rule {
            NeighbourRule::Manhattan => v1::NeighbourRule::Manhattan,
            NeighbourRule::EmptyCells => v1::NeighbourRule::EmptyCells,
            NeighbourRule::RevolvePlanar => v1::NeighbourRule::RevolvePlanar,
        } as i32,
        weight_mapping: match settings.weight_mapping {
            WeightMapping::Scaled => v1::WeightMapping::Scaled,
            WeightMapping::RevolveAffine => v1::WeightMapping::RevolveAffine,
        } as i32,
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
    let neighbour_rule = match v1::NeighbourRule::try_from(settings.neighbour_rule) {
        Ok(v1::NeighbourRule::Manhattan) => NeighbourRule::Manhattan,
        Ok(v1::NeighbourRule::EmptyCells) => NeighbourRule::EmptyCells,
        Ok(v1::NeighbourRule::RevolvePlanar) => NeighbourRule::RevolvePlanar,
        Err(_) => {
            return Err(ConvertError::UnknownEnum {
                field: "decode.neighbour_rule",
                value: settings.neighbour_rule,
            });
        }
    };
    let weight_mapping = match v1::WeightMapping::try_from(settings.weight_mapping) {
        Ok(v1::WeightMapping::Scaled) => WeightMapping::Scaled,
        Ok(v1::WeightMapping::RevolveAffine) => WeightMapping::RevolveAffine,
        Err(_) => {
            return Err(ConvertError::UnknownEnum {
                field: "decode.weight_mapping",
                value: settings.weight_mapping,
            });
        }
    };
    let s = DecodeSettings {
        max_modules,
        neighbour_distance: settings.neighbour_distance,
        weight_scale: settings.weight_scale,
        allow_joint_on_joint: settings.allow_joint_on_joint,
        neighbour_rule,
        weight_mapping,
    };
    s.validate()?;
    Ok(s)
}
