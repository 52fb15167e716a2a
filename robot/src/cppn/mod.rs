//! A CPPN genome evolved with NEAT (no speciation): 8 inputs (x1, y1, z1, w1, x2, y2, z2, w2) plus a
//! bias, hidden nodes with tanh / signed step / gaussian / sine / linear activations, one tanh output.
//!
//! A [`CppnGenome`] is always a valid feed-forward network (no cycle, no dangling link, weights in
//! bounds): constructors check, and every operator keeps it so. [`CppnGenome::compile`] orders the
//! nodes once; the compiled [`Cppn`] is then queried with a full pass in topological order.

mod crossover;
mod error;
mod genes;
mod innovation;
mod json;
mod mutation;
mod network;

pub use crossover::{Fitness, fitter};
pub use error::CppnError;
pub use genes::{
    Activation, BIAS, FIRST_HIDDEN, HiddenNode, INPUTS, LINEAR_LIMIT, Link, MAX_WEIGHT, OUTPUT,
};
pub use innovation::{INITIAL_LINKS, InnovationRegistry, Split};
pub use mutation::CppnMutation;
pub use network::{Cppn, MAX_HIDDEN, MAX_LINKS};

use crate::rng::StreamRng;
use rand::{Rng, RngExt};
use serde::{Deserialize, Serialize};

/// Variation parameters of the CPPN, with the defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct CppnParams {
    /// Roulette weight of splitting a link with a new node.
    pub p_add_node: f64,
    /// Roulette weight of adding a link.
    pub p_add_link: f64,
    /// Roulette weight of removing a link.
    pub p_remove_link: f64,
    /// Roulette weight of perturbing every weight.
    pub p_perturb_weights: f64,
    /// Roulette weight of changing one hidden node's activation.
    pub p_change_activation: f64,
    /// Standard deviation of the Gaussian added to each weight.
    pub weight_sigma: f64,
    /// Weights are clamped to [-max_weight, max_weight] (at most [`MAX_WEIGHT`]).
    pub max_weight: f64,
    /// Initial and new link weights are drawn from U(-initial_weight, initial_weight).
    pub initial_weight: f64,
    /// The weights of generation 0's CPPNs.
    // Left out of the stored config at its default, so that configs from before it was a setting still
    // match their databases on resume; likewise `weight_perturbation`.
    #[serde(skip_serializing_if = "crate::lsystem::is_default")]
    pub initial_weights: InitialWeights,
    /// How the perturb-weights operator changes the weights.
    #[serde(skip_serializing_if = "crate::lsystem::is_default")]
    pub weight_perturbation: WeightPerturbation,
}

/// The weights of generation 0's CPPNs.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum InitialWeights {
    /// Each from U(-initial_weight, initial_weight).
    #[default]
    Uniform,
    /// All zero, drawing nothing (the original code's MultiNEAT seed genome): every gen-0 CPPN outputs 0.
    Zero,
}

/// How the perturb-weights operator changes the weights.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WeightPerturbation {
    /// N(0, weight_sigma) added to every weight.
    #[default]
    Gaussian,
    /// The original code's MultiNEAT (`Mutate_LinkWeights` with its parameters): with probability
    /// [`MULTINEAT_SEVERE_PROB`] nothing changes (that MultiNEAT's severe branch never stores its
    /// weight); otherwise each weight is replaced, with probability [`MULTINEAT_REPLACEMENT_RATE`], by
    /// U(-[`MULTINEAT_REPLACEMENT_POWER`], ..), or else gets U(-[`MULTINEAT_MAX_POWER`], ..) added.
    /// `weight_sigma` is not used.
    MultiNeat,
}

/// MultiNEAT's `MutateWeightsSevereProb` (its default, left in place by the original code).
pub const MULTINEAT_SEVERE_PROB: f64 = 0.25;
/// MultiNEAT's `WeightReplacementRate` (its default).
pub const MULTINEAT_REPLACEMENT_RATE: f64 = 0.2;
/// The original code's `WeightReplacementMaxPower`.
pub const MULTINEAT_REPLACEMENT_POWER: f64 = 1.0;
/// The original code's `WeightMutationMaxPower`.
pub const MULTINEAT_MAX_POWER: f64 = 0.2;

impl Default for CppnParams {
    fn default() -> Self {
        CppnParams {
            p_add_node: 0.01,
            p_add_link: 0.08,
            p_remove_link: 0.02,
            p_perturb_weights: 0.90,
            p_change_activation: 0.03,
            weight_sigma: 0.5,
            max_weight: MAX_WEIGHT,
            initial_weight: 1.0,
            initial_weights: InitialWeights::Uniform,
            weight_perturbation: WeightPerturbation::Gaussian,
        }
    }
}

/// A CPPN genome: hidden nodes sorted by id and links sorted by innovation number.
#[derive(Debug, Clone, PartialEq)]
pub struct CppnGenome {
    hidden: Vec<HiddenNode>,
    links: Vec<Link>,
}

impl CppnGenome {
    /// A genome from its genes in any order (they are sorted), checked: see [`CppnError`].
    pub fn new(mut hidden: Vec<HiddenNode>, mut links: Vec<Link>) -> Result<CppnGenome, CppnError> {
        hidden.sort_by_key(|n| n.id);
        links.sort_by_key(|l| l.innovation);
        network::check(&hidden, &links)?;
        Ok(CppnGenome { hidden, links })
    }

    /// The initial genome of generation 0: every input and the bias linked straight to the output, input
    /// `i` (bias: 8) with innovation number `i` and a weight from U(-initial_weight, initial_weight),
    /// drawn in that order (all zero, drawing nothing, with [`InitialWeights::Zero`]).
    pub fn random(params: &CppnParams, rng: &mut impl Rng) -> CppnGenome {
        let init = match params.initial_weights {
            InitialWeights::Uniform => params.initial_weight.clamp(0.0, MAX_WEIGHT),
            InitialWeights::Zero => 0.0,
        };
        let links = (0..=BIAS)
            .map(|i| Link {
                innovation: i,
                from: i,
                to: OUTPUT,
                weight: if init > 0.0 {
                    rng.random_range(-init..=init)
                } else {
                    0.0
                },
            })
            .collect();
        CppnGenome {
            hidden: Vec::new(),
            links,
        }
    }

    /// Hidden nodes, by id.
    pub fn hidden(&self) -> &[HiddenNode] {
        &self.hidden
    }

    /// Links, by innovation number.
    pub fn links(&self) -> &[Link] {
        &self.links
    }

    /// The network, ready to query.
    pub fn compile(&self) -> Cppn {
        // A genome is checked when built, so the order always exists; an empty order would only leave
        // hidden nodes out, never panic.
        let order = network::check(&self.hidden, &self.links).unwrap_or_default();
        Cppn::compile(&self.hidden, &self.links, &order)
    }

    /// A mutated copy: one operator drawn by roulette over the `p_*` weights. Returns the operator and
    /// whether it changed anything.
    pub fn mutate(
        &self,
        params: &CppnParams,
        registry: &mut InnovationRegistry,
        rng: &mut StreamRng,
    ) -> (CppnGenome, Option<CppnMutation>, bool) {
        mutation::mutate(self, params, registry, rng)
    }

    /// A child of `self` (fitness `fa`) and `other` (fitness `fb`): the fitter parent's topology, shared
    /// weights averaged; ties go to `self`.
    pub fn crossover(
        &self,
        fa: Fitness,
        other: &CppnGenome,
        fb: Fitness,
        rng: &mut StreamRng,
    ) -> CppnGenome {
        crossover::crossover(self, fa, other, fb, rng).0
    }

    /// [`CppnGenome::crossover`], with `self`'s share of the child's links and hidden nodes.
    pub fn crossover_with_share(
        &self,
        fa: Fitness,
        other: &CppnGenome,
        fb: Fitness,
        rng: &mut StreamRng,
    ) -> (CppnGenome, f64) {
        crossover::crossover(self, fa, other, fb, rng)
    }

    /// The genome as a JSON value: `{"nodes": [{"id", "activation"}], "links": [{"innovation", "from",
    /// "to", "weight"}]}`.
    pub fn to_value(&self) -> serde_json::Value {
        json::to_value(self)
    }

    /// Reads a genome from parsed JSON, checked.
    pub fn from_value(value: &serde_json::Value) -> Result<CppnGenome, CppnError> {
        json::from_value(value)
    }
}
