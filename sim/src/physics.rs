//! Engine choices behind every evaluation: joint formulation, solver effort and rapier tolerances.
//!
//! They are fixed per build by [`Physics::default`], chosen in the fidelity and throughput studies
//! (docs/performance-simulation.md), so that the traits stay a function of phenotype and
//! [`crate::Settings`] alone. Benches vary them through [`crate::evaluate_with`].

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
    /// rapier's `num_internal_stabilization_iterations`: sweeps per substep without bias or contact
    /// softness (rigid constraints), after the positions are integrated. 0 leaves every sweep soft.
    pub stabilization_iterations: usize,
    /// rapier's `friction_in_bias_pass`: whether friction also acts while penetrations are pushed out.
    pub friction_in_bias_pass: bool,
    /// rapier's `length_unit` (m): scales its slop and contact-recycling distances.
    pub length_unit: f64,
    /// How far ahead contacts are predicted for slow parts (m).
    pub prediction_distance: f64,
    /// Cap (m) on rapier's soft CCD: a moving part predicts contacts as far ahead as it travels in one
    /// step, up to this; without it a falling part sinks into the ground by one step's travel before its
    /// contact exists. 0 turns it off.
    pub soft_ccd: f64,
    /// Servo rotor inertia at each hinge (kg m^2, multibody hinges only): a physical constant,
    /// [`crate::servo::ARMATURE`], kept here so that the fidelity study can show what it does.
    pub armature: f64,
    /// How hard each servo's motor holds its speed target (N m s/rad): [`crate::servo::DAMPING`], kept here
    /// so that the fidelity study can show what it does.
    pub motor_damping: f64,
    /// Whether each substep assembles the multibody's mass matrix anew (rapier's default), or the substeps
    /// of a step reuse the one of its first substep.
    pub mass_matrix_every_substep: bool,
    /// Whether each substep computes the multibody's free acceleration (gravity, coriolis and the
    /// joints' damping before any constraint) anew (rapier's default), or the substeps of a step reuse
    /// the one of its first substep; the contacts and motors are still solved at every substep.
    pub free_acceleration_every_substep: bool,
    /// Whether the multibody's coriolis and gyroscopic forces are linearised implicitly (rapier's
    /// default, a second, non-symmetric mass matrix), or explicit, as in MuJoCo's Euler integrator.
    pub implicit_coriolis: bool,
    /// Whether every other sweep of a substep visits the robot's contact and motor constraints backwards
    /// (a symmetric Gauss-Seidel), so that the answer does not lean towards the order they are listed in.
    pub symmetric_sweeps: bool,
    /// Whether rapier may keep a contact pair's points while the pair moved less than a tenth of
    /// [`Physics::length_unit`] since they were computed, instead of computing them again.
    pub contact_recycling: bool,
    /// Natural frequency (Hz) of the springs that push parts out of the ground (rapier's static contact
    /// softness, damping ratio 10).
    pub ground_stiffness_hz: f64,
    /// Whether parts of the robot collide with each other (those joined by a hinge never do).
    pub self_collisions: bool,
    /// Whether resting parts may fall asleep.
    pub sleeping: bool,
}

impl Default for Physics {
    fn default() -> Self {
        Physics {
            joints: JointModel::Multibody,
            solver_iterations: 4,
            pgs_iterations: 2,
            stabilization_iterations: 1,
            friction_in_bias_pass: false,
            length_unit: 0.1,
            prediction_distance: 0.002,
            soft_ccd: 0.05,
            armature: crate::servo::ARMATURE,
            motor_damping: crate::servo::DAMPING,
            mass_matrix_every_substep: false,
            free_acceleration_every_substep: false,
            implicit_coriolis: false,
            symmetric_sweeps: false,
            contact_recycling: false,
            ground_stiffness_hz: 60.0,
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
        if self.stabilization_iterations > 64 {
            return Err(SettingsError {
                name: "physics.stabilization_iterations",
                value: self.stabilization_iterations as f64,
                expected: "0 to 64",
            });
        }
        if !(self.soft_ccd.is_finite() && self.soft_ccd >= 0.0) {
            return Err(SettingsError {
                name: "physics.soft_ccd",
                value: self.soft_ccd,
                expected: "0 (off) or a positive length in metres",
            });
        }
        if !(self.armature.is_finite() && self.armature >= 0.0) {
            return Err(SettingsError {
                name: "physics.armature",
                value: self.armature,
                expected: "a non-negative inertia in kg m^2",
            });
        }
        for (name, value) in [
            ("physics.motor_damping", self.motor_damping),
            ("physics.ground_stiffness_hz", self.ground_stiffness_hz),
            ("physics.length_unit", self.length_unit),
            ("physics.prediction_distance", self.prediction_distance),
        ] {
            if !(value.is_finite() && value > 0.0) {
                return Err(SettingsError {
                    name,
                    value,
                    expected: "a positive length in metres",
                });
            }
        }
        Ok(())
    }
}
