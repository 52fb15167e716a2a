//! Controllers: what each joint's servo should aim for, updated at the control rate.
//!
//! A controller outputs, per joint, a fraction of the joint's range in [-1, 1]; the servo target is that
//! fraction times the hinge range ([`crate::geometry::JOINT_RANGE`]).

mod cpg;
mod oscillator;

pub use cpg::Cpg;
pub use oscillator::Oscillators;

use crate::CpgOutput;
use robot::Brain;

/// Why a brain cannot drive a body.
#[derive(Debug, Clone, PartialEq)]
pub enum BrainError {
    /// The brain drives another number of joints.
    Mismatch {
        /// Joints in the brain.
        brain: usize,
        /// Joints in the body.
        body: usize,
    },
    /// A gene or weight that would make targets meaningless.
    Invalid(String),
}

/// A running controller.
#[derive(Debug, Clone)]
pub enum Controller {
    /// Independent open-loop oscillators.
    Oscillators(Oscillators),
    /// A coupled CPG network, integrated at the control rate.
    Cpg(Cpg),
}

impl Controller {
    /// The controller of `brain` for a body with `joints` joints, updated every `period` seconds; a CPG's
    /// targets follow `output`.
    pub fn new(
        brain: &Brain,
        joints: usize,
        period: f64,
        output: CpgOutput,
    ) -> Result<Controller, BrainError> {
        if brain.joint_count() != joints {
            return Err(BrainError::Mismatch {
                brain: brain.joint_count(),
                body: joints,
            });
        }
        match brain {
            Brain::Oscillators(o) => Ok(Controller::Oscillators(Oscillators::new(o)?)),
            Brain::Cpg(n) => Ok(Controller::Cpg(Cpg::new(n, period)?.with_output(output))),
        }
    }

    /// The controller of `brain` for a body with `joints` joints, run with `settings` (its control rate and
    /// CPG output law).
    pub fn for_run(
        brain: &Brain,
        joints: usize,
        settings: &crate::Settings,
    ) -> Result<Controller, BrainError> {
        Controller::new(
            brain,
            joints,
            1.0 / settings.control_rate,
            settings.cpg_output,
        )
    }

    /// Writes each joint's target, as a fraction of its range, for the control tick at time `t`.
    pub fn targets(&self, t: f64, out: &mut [f64]) {
        match self {
            Controller::Oscillators(o) => o.targets(t, out),
            Controller::Cpg(c) => c.targets(out),
        }
    }

    /// Moves on to the next control tick.
    pub fn advance(&mut self) {
        if let Controller::Cpg(c) = self {
            c.advance();
        }
    }
}
