//! CPPN genes: the fixed input, bias and output nodes, hidden nodes with activations, and links.

use serde::{Deserialize, Serialize};
use std::fmt;

/// Inputs of the CPPN: x1, y1, z1, w1, x2, y2, z2, w2 (node ids 0 to 7).
pub const INPUTS: usize = 8;
/// Node id of the bias, whose value is always 1.
pub const BIAS: u64 = 8;
/// Node id of the single output (tanh).
pub const OUTPUT: u64 = 9;
/// The first node id a hidden node may have.
pub const FIRST_HIDDEN: u64 = 10;
/// Largest absolute link weight; mutation clamps to it and readers reject anything beyond.
pub const MAX_WEIGHT: f64 = 8.0;
/// The linear activation saturates here, so that no chain of nodes can overflow to infinity.
pub const LINEAR_LIMIT: f64 = 1e6;

/// The activation function of a hidden node.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Activation {
    /// tanh(x).
    Tanh,
    /// 1 for x > 0, else -1.
    SignedStep,
    /// exp(-x^2).
    Gaussian,
    /// sin(x).
    Sine,
    /// x, clamped to +-[`LINEAR_LIMIT`].
    Linear,
}

impl Activation {
    /// Every hidden activation.
    pub const ALL: [Activation; 5] = [
        Activation::Tanh,
        Activation::SignedStep,
        Activation::Gaussian,
        Activation::Sine,
        Activation::Linear,
    ];

    /// The name used in genome files.
    pub const fn name(self) -> &'static str {
        match self {
            Activation::Tanh => "tanh",
            Activation::SignedStep => "signed_step",
            Activation::Gaussian => "gaussian",
            Activation::Sine => "sine",
            Activation::Linear => "linear",
        }
    }

    /// The activation for a genome-file name.
    pub fn from_name(name: &str) -> Option<Activation> {
        Activation::ALL.into_iter().find(|a| a.name() == name)
    }

    /// The function's value at `x`; finite for every finite `x`.
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Activation::Tanh => x.tanh(),
            Activation::SignedStep => {
                if x > 0.0 {
                    1.0
                } else {
                    -1.0
                }
            }
            Activation::Gaussian => (-x * x).exp(),
            Activation::Sine => x.sin(),
            Activation::Linear => x.clamp(-LINEAR_LIMIT, LINEAR_LIMIT),
        }
    }
}

impl fmt::Display for Activation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A hidden node.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HiddenNode {
    /// Node id, at least [`FIRST_HIDDEN`], from the run's innovation registry.
    pub id: u64,
    /// Its activation.
    pub activation: Activation,
}

/// A link gene.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Link {
    /// Innovation number: the same structural change in one generation of a run gets the same number.
    pub innovation: u64,
    /// Source node id (an input, the bias or a hidden node).
    pub from: u64,
    /// Target node id (a hidden node or the output).
    pub to: u64,
    /// Weight, in [-MAX_WEIGHT, MAX_WEIGHT].
    pub weight: f64,
}

/// Whether `id` is an input or the bias: a node links may leave but never enter.
pub const fn is_source_only(id: u64) -> bool {
    id <= BIAS
}
