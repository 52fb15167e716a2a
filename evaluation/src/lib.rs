//! What an evaluation is, with no physics in it: the settings a robot is simulated with, the traits an
//! evaluation returns and the trait schema every table and column is made from, and the ways a simulation
//! fails. The wire (`proto`) and the database (`lineage`) speak this vocabulary without compiling the
//! engine; `sim` produces it.

mod environment;
pub mod environments;
pub mod schema;
mod settings;

pub use environment::{Environment, GROUND_FRICTION, Ground};
pub use environments::{EnvironmentFitness, NamedEnvironment};
pub use schema::{FitnessTrait, TRAITS, TraitDescriptor};
pub use settings::{CpgOutput, SERVO_SPEED_LIMIT, Settings, SettingsError};

use robot::Morphology;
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

/// Every trait of docs/conventions.md for one evaluated robot.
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
    #[error("physics went non-finite at t = {t:.3} s")]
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
    /// A brain gene or weight that cannot drive a servo (non-finite, a non-positive period, a bad index).
    #[error("invalid brain: {reason}")]
    InvalidBrain {
        /// What is wrong, naming the oscillator or connection.
        reason: String,
    },
    /// The physics engine could not build the body.
    #[error("invalid body: {reason}")]
    InvalidBody {
        /// What the engine refused.
        reason: String,
    },
    /// The physics engine gave up on the run (it panicked on a broken state).
    #[error("physics engine failure: {reason}")]
    Engine {
        /// The engine's message.
        reason: String,
    },
    /// A setting outside its sane range.
    #[error(transparent)]
    InvalidSettings(#[from] SettingsError),
    /// The caller asked the run to stop (its requester went away, or the worker is shutting down).
    #[error("stopped at t = {t:.3} s on request")]
    Stopped {
        /// Simulated time when it stopped.
        t: f64,
    },
}
