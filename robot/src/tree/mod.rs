//! The direct tree encoding: the genotype is the module tree itself, each joint carrying its oscillator genes.

use crate::body::{Body, BodyError, Node};
use crate::brain::{Brain, Oscillator, Phenotype};
use crate::rng::StreamRng;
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
        }
    }
}

impl TreeGenome {
    /// A random individual grown breadth-first from the core.
    pub fn random(params: &TreeParams, rng: &mut StreamRng) -> TreeGenome {
        let _ = (params, rng);
        todo!("issue 2")
    }

    /// A mutated copy.
    pub fn mutate(&self, params: &TreeParams, rng: &mut StreamRng) -> TreeGenome {
        let _ = (params, rng);
        todo!("issue 2")
    }

    /// A child of `self` (first parent) and `other`.
    pub fn crossover(
        &self,
        other: &TreeGenome,
        params: &TreeParams,
        rng: &mut StreamRng,
    ) -> TreeGenome {
        let _ = (other, params, rng);
        todo!("issue 2")
    }

    /// The robot this genotype grows into.
    pub fn decode(&self, max_modules: usize) -> Result<Phenotype, BodyError> {
        let body = Body::build_with_limit(&self.root, max_modules)?;
        let _ = (body, Brain::Oscillators(Vec::new()));
        todo!("issue 2")
    }
}
