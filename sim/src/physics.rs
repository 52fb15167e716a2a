//! Engine choices behind every evaluation: joint formulation, solver effort and rapier tolerances.
//!
//! They are fixed per build by [`Physics::default`], chosen in the fidelity and throughput studies
//! (docs/performance.md), so that the traits stay a function of phenotype and [`crate::Settings`] alone.
//! Benches vary them through [`crate::evaluate_with`].

use crate::SettingsError;
use serde::{Deserialize, Serialize};

/// How hinges are simulated.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum JointModel {
    /// Maximal coordinates: one rigid body per part, hinges as solver constraints (may stretch a little).
    Impulse,
    /// Reduced coordinates: hinges are exact, at a higher cost per step.
    Multibody,
}

/// Physics-engine parameters of an evaluation.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Physics {
    /// Hinge formulation.
    pub joints: JointModel,
    /// rapier's `num_solver_iterations` (substeps of its TGS-soft solver).
    pub solver_iterations: usize,
    /// rapier's `num_internal_pgs_iterations`: Gauss-Seidel sweeps over the constraints in each substep.
    pub pgs_iterations: usize,
    /// rapier's `friction_in_bias_pass`: whether friction also acts while penetrations are pushed out.
    pub friction_in_bias_pass: bool,
    /// rapier's `length_unit` (m): scales its slop, prediction and contact-recycling distances.
    pub length_unit: f64,
    /// Whether parts of the robot collide with each other (those joined by a hinge never do).
    pub self_collisions: bool,
    /// Whether resting parts may fall asleep.
    pub sleeping: bool,
}

impl Default for Physics {
    fn default() -> Self {
        Physics {
            joints: JointModel::Multibody,
            solver_iterations: 2,
            pgs_iterations: 4,
            friction_in_bias_pass: false,
            length_unit: 0.1,
            self_collisions: true,
            sleeping: false,
        }
    }
}

impl Physics {
    /// Checks that rapier can run with these parameters.
    pub fn validate(&self) -> Result<(), SettingsError> {
        let count = |name, n: usize| {
            if (1..=64).contains(&n) {
                Ok(())
            } else {
                Err(SettingsError {
                    name,
                    value: n as f64,
                    expected: "1 to 64",
                })
            }
        };
        count("physics.solver_iterations", self.solver_iterations)?;
        count("physics.pgs_iterations", self.pgs_iterations)?;
        if !(self.length_unit.is_finite() && self.length_unit > 0.0) {
            return Err(SettingsError {
                name: "physics.length_unit",
                value: self.length_unit,
                expected: "a positive length in metres",
            });
        }
        Ok(())
    }
}
