//! How much of a child each parent gave. The standard relationship matrix of quantitative genetics gives each
//! parent half of the child; these operators do not (a tree child is its first parent with one subtree of the
//! second grafted in), so crossover reports the shares it made and the run stores them with the child.

use serde::{Deserialize, Serialize};

/// The first parent's share of a child's genes, separately for the genes that build the body and those that
/// build the brain; the second parent gave the rest.
///
/// Measured at crossover, before mutation: mutation changes genes but not whose copies they are. A crossover
/// that falls back to a copy of the first parent gives it everything.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Shares {
    /// Of the body's genes (tree: modules; L-system: the symbols of the grammar's rules).
    pub body: f64,
    /// Of the brain's genes (tree: the joints' oscillators; CPPN: its links and hidden nodes).
    pub brain: f64,
}

impl Shares {
    /// A child that is a copy of its first parent.
    pub const FIRST: Shares = Shares {
        body: 1.0,
        brain: 1.0,
    };

    /// The first parent's share of a body or brain of which it gave `first` of `total` genes; half when there
    /// are no genes to share (nothing is inherited, so the standard model's half is as good as any).
    pub fn fraction(first: f64, total: f64) -> f64 {
        if total > 0.0 {
            (first / total).clamp(0.0, 1.0)
        } else {
            0.5
        }
    }
}

/// A child as crossover and mutation made it, with its parents' shares.
#[derive(Debug, Clone, PartialEq)]
pub struct Bred<G> {
    /// The child.
    pub genotype: G,
    /// The first parent's shares of it.
    pub shares: Shares,
}
