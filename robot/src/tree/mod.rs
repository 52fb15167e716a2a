//! The direct tree encoding: the genotype is the module tree itself, each joint carrying its oscillator genes.
//!
//! Every operator takes valid parents (bodies within `max_modules`, no two modules in one cell) to valid
//! children: changes are checked against the parent's layout before they are made, and a change that
//! does not fit is retried a bounded number of times, then skipped. Parents that are not valid bodies get
//! no structural change. Choices the paper leaves open are listed in `docs/deviations-encodings.md`.

pub(crate) mod choose;
mod crossover;
mod decode;
mod error;
mod genes;
mod json;
mod layout;
mod mutation;
mod random;

pub(crate) use decode::check_no_joint_on_joint;
pub use error::TreeError;
pub use genes::{PERIOD_MAX, PERIOD_MIN};
pub use mutation::STRUCTURAL_TRIES;

use crate::body::{BodyTree, Node};
use crate::brain::{Oscillator, Phenotype};
use crate::rng::StreamRng;
use crate::shares::Bred;
use serde::{Deserialize, Serialize};

/// The genes a module carries: oscillator genes on joints, nothing elsewhere.
pub type Gene = Option<Oscillator>;

/// A tree genotype.
#[derive(Debug, Clone, PartialEq)]
pub struct TreeGenome {
    /// The module tree, rooted at the core.
    pub root: Node<Gene>,
}

/// Variation parameters of the tree encoding, with the paper's defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TreeParams {
    /// Mean of the target size of random individuals.
    pub random_size_mean: f64,
    /// Standard deviation of that size.
    pub random_size_sd: f64,
    /// Fewest modules mutation may leave (deletion never goes below it).
    pub min_modules: usize,
    /// Most modules a body may have.
    pub max_modules: usize,
    /// Weights of none / brick / joint when growing a free slot.
    pub slot_weights: [f64; 3],
    /// Probability of deleting a random non-core subtree.
    pub p_delete_subtree: f64,
    /// Probability of adding one random module in a free slot.
    pub p_add_module: f64,
    /// Probability of duplicating a subtree into a free slot.
    pub p_duplicate_subtree: f64,
    /// Probability of swapping two disjoint subtrees.
    pub p_swap_subtrees: f64,
    /// Probability of perturbing oscillators at all.
    pub p_perturb_oscillators: f64,
    /// Probability, per joint, of perturbing its genes when oscillators are perturbed.
    pub p_perturb_joint: f64,
    /// Standard deviation of the Gaussian added to each oscillator gene.
    pub oscillator_sigma: f64,
    /// Attempts crossover makes before returning a copy of the first parent.
    pub crossover_tries: u32,
    /// Whether a joint may carry a joint: off (the paper's rule for both encodings) keeps every operator
    /// from making one and decoding rejects one; on is the original tree code's behaviour.
    // Left out of the stored config when off, so that configs from before it was a setting still match
    // their databases on resume.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub allow_joint_on_joint: bool,
}

impl Default for TreeParams {
    fn default() -> Self {
        TreeParams {
            random_size_mean: 10.0,
            random_size_sd: 4.0,
            min_modules: 10,
            max_modules: crate::body::MAX_MODULES,
            slot_weights: [0.1, 0.4, 0.5],
            p_delete_subtree: 0.2,
            p_add_module: 0.2,
            p_duplicate_subtree: 0.2,
            p_swap_subtrees: 0.2,
            p_perturb_oscillators: 0.5,
            p_perturb_joint: 0.5,
            oscillator_sigma: 0.3,
            crossover_tries: 100,
            allow_joint_on_joint: false,
        }
    }
}

impl TreeGenome {
    /// A random individual: a target size from N(mean, sd), grown breadth-first from the core.
    pub fn random(params: &TreeParams, rng: &mut StreamRng) -> TreeGenome {
        TreeGenome {
            root: random::random_tree(params, rng),
        }
    }

    /// A mutated copy: delete, add, duplicate, swap (each with its probability), then oscillator noise.
    pub fn mutate(&self, params: &TreeParams, rng: &mut StreamRng) -> TreeGenome {
        TreeGenome {
            root: mutation::mutate(&self.root, params, rng),
        }
    }

    /// A child of `self` (first parent) with one slot's content replaced by a subtree of `other`.
    pub fn crossover(
        &self,
        other: &TreeGenome,
        params: &TreeParams,
        rng: &mut StreamRng,
    ) -> TreeGenome {
        self.crossover_with_shares(other, params, rng).genotype
    }

    /// [`TreeGenome::crossover`], with `self`'s shares of the child.
    pub fn crossover_with_shares(
        &self,
        other: &TreeGenome,
        params: &TreeParams,
        rng: &mut StreamRng,
    ) -> Bred<TreeGenome> {
        let (root, shares) = crossover::crossover(&self.root, &other.root, params, rng);
        Bred {
            genotype: TreeGenome { root },
            shares,
        }
    }

    /// The robot this genotype grows into under the paper's rule (no joint on a joint): the placed body
    /// and one oscillator per joint in body order.
    pub fn decode(&self, max_modules: usize) -> Result<Phenotype, TreeError> {
        decode::decode(self, max_modules, false)
    }

    /// The robot this genotype grows into with `settings` (`max_modules`, `allow_joint_on_joint`).
    pub fn decode_with(&self, settings: &crate::DecodeSettings) -> Result<Phenotype, TreeError> {
        decode::decode(self, settings.max_modules, settings.allow_joint_on_joint)
    }

    /// A plain body whose joints, in body order, carry `oscillators` (e.g. [`crate::brain::reference_gait`]).
    pub fn from_body(body: &BodyTree, oscillators: &[Oscillator]) -> Result<TreeGenome, TreeError> {
        decode::from_body(body, oscillators)
    }

    /// Reads a genome file: the body file format with an `oscillator` object on every joint.
    pub fn from_json(text: &str) -> Result<TreeGenome, TreeError> {
        json::from_json(text)
    }

    /// Reads a genome from parsed JSON.
    pub fn from_value(value: &serde_json::Value) -> Result<TreeGenome, TreeError> {
        json::from_value(value)
    }

    /// Writes the genome file, pretty-printed.
    pub fn to_json(&self) -> String {
        json::to_json(self)
    }

    /// The genome file as a JSON value.
    pub fn to_value(&self) -> serde_json::Value {
        json::to_value(self)
    }
}
