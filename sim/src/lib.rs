//! Physics evaluation of a robot phenotype in rapier3d: world building, servos, controllers, behavioural traits.
//!
//! `sim` knows nothing of gRPC or SQL. [`evaluate`] is the whole public contract: a phenotype and settings in,
//! traits (or the reason the run failed) out, bit-identical for the same inputs and binary.

mod settings;

pub use settings::{Settings, SettingsError};

use robot::{Morphology, Phenotype};
use serde::{Deserialize, Serialize};

/// Pose of the core at one sample time.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Pose {
    /// Seconds since the start.
    pub t: f64,
    /// Core position (m).
    pub position: [f64; 3],
    /// Core roll, pitch, yaw (rad).
    pub rpy: [f64; 3],
}

/// Every trait of DESIGN.md for one evaluated robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Traits {
    /// Traits of the body.
    pub morphology: Morphology,
    /// Straight-line x-y displacement of the core over the evaluation time, cm/s: the fitness.
    pub speed: f64,
    /// 1 - mean(|roll| + |pitch|) / 360 over samples, angles folded into [0, 180] degrees.
    pub balance: f64,
}

/// A finished evaluation.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// The robot's traits.
    pub traits: Traits,
    /// Sampled core poses, when the settings ask for them.
    pub trajectory: Vec<Pose>,
}

/// Why a simulation was stopped without a result.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SimFailure {
    /// A position or velocity became NaN or infinite.
    #[error("non-finite state at t = {t:.3} s")]
    NonFinite {
        /// Simulated time of detection.
        t: f64,
    },
    /// A part went far below the ground.
    #[error("a part fell through the ground (z = {z:.3} m) at t = {t:.3} s")]
    FellThrough {
        /// Simulated time of detection.
        t: f64,
        /// Lowest part height.
        z: f64,
    },
    /// A part moved implausibly fast.
    #[error("runaway velocity {speed:.1} m/s at t = {t:.3} s")]
    Runaway {
        /// Simulated time of detection.
        t: f64,
        /// Speed of the fastest part.
        speed: f64,
    },
    /// The brain does not drive the body's joints.
    #[error("brain drives {brain} joints but the body has {body}")]
    BrainMismatch {
        /// Joints in the brain.
        brain: usize,
        /// Joints in the body.
        body: usize,
    },
}

/// Simulates `phenotype` on flat ground for `settings.duration` and measures its traits.
pub fn evaluate(phenotype: &Phenotype, settings: &Settings) -> Result<Evaluation, SimFailure> {
    let _ = (phenotype, settings);
    todo!("issue 3")
}
