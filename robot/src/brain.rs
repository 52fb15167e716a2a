//! Robot brains: one oscillator per joint, either open-loop (tree encoding) or a coupled CPG network
//! (L-system encoding with CPPN weights). Joints are indexed in body order ([`crate::Body::joint_indices`]).

use serde::{Deserialize, Serialize};

/// Open-loop oscillator genes of one joint: target = max_angle * amplitude * sin(2 pi (t / period - phase)).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Oscillator {
    /// Period in seconds, in [0.25, 5].
    pub period: f64,
    /// Phase offset as a fraction of the period, in [0, 1).
    pub phase: f64,
    /// Share of the joint's range used, in [0, 1].
    pub amplitude: f64,
}

impl Oscillator {
    /// Target as a fraction of the joint's range at time `t` (seconds), in [-1, 1].
    pub fn output(&self, t: f64) -> f64 {
        self.amplitude * (std::f64::consts::TAU * (t / self.period - self.phase)).sin()
    }
}

/// A coupling between two CPG oscillators: dx_to/dt gets `weight * x_from`, and dx_from/dt gets `-weight * x_to`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct CpgConnection {
    /// Joint index of one end.
    pub from: usize,
    /// Joint index of the other end.
    pub to: usize,
    /// w_{to,from}; the reverse weight is its negative (w_ij = -w_ji).
    pub weight: f64,
}

/// A CPG network: per joint i, dx_i/dt = w_i y_i + sum_j w_ij x_j and dy_i/dt = -w_i x_i.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CpgNetwork {
    /// w_i of each joint's x-y pair (rad/s).
    pub oscillator_weights: Vec<f64>,
    /// Couplings between joints.
    pub connections: Vec<CpgConnection>,
}

/// The controller of a robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub enum Brain {
    /// One independent oscillator per joint.
    Oscillators(Vec<Oscillator>),
    /// A coupled CPG network.
    Cpg(CpgNetwork),
}

impl Brain {
    /// Number of joints this brain drives.
    pub fn joint_count(&self) -> usize {
        match self {
            Brain::Oscillators(o) => o.len(),
            Brain::Cpg(n) => n.oscillator_weights.len(),
        }
    }

    /// Number of configurable brain parameters (joints + connections for a CPG, three genes per oscillator).
    pub fn parameter_count(&self) -> usize {
        match self {
            Brain::Oscillators(o) => 3 * o.len(),
            Brain::Cpg(n) => n.oscillator_weights.len() + n.connections.len(),
        }
    }
}

/// A decoded robot: its body and the brain that drives its joints.
#[derive(Debug, Clone, PartialEq)]
pub struct Phenotype {
    /// The placed body.
    pub body: crate::Body,
    /// The controller; it drives exactly `body.joint_count()` joints.
    pub brain: Brain,
}

/// The fixed gait used to evaluate a plain body (benches, `worker eval --body`): a travelling wave with a
/// 1 s period, full amplitude and a quarter-period phase lag from each joint to the next in body order.
pub fn reference_gait(joints: usize) -> Vec<Oscillator> {
    (0..joints)
        .map(|i| Oscillator {
            period: 1.0,
            phase: (i as f64 * 0.25).fract(),
            amplitude: 1.0,
        })
        .collect()
}
