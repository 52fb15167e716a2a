//! The indirect encoding: an L-system grammar grows the body, a CPPN (HyperNEAT) gives the weights of
//! its CPG brain.
//!
//! Development rewrites the axiom C three times in parallel, then a turtle reads the sentence and
//! attaches modules; every attachment is checked on the grid, so any grammar develops into a valid
//! body of at most `max_modules` modules. The brain has one CPG oscillator per joint and a coupling
//! between joints whose cells are close; the CPPN is queried at the joints' cells. Choices the paper
//! leaves open are listed in `docs/deviations-encodings.md` under "L-system encoding".

mod brain;
mod crossover;
mod develop;
mod error;
mod grammar;
mod json;
mod mutation;
mod random;

pub use brain::{cpg_network, cpg_network_with, joint_cells, neighbours, neighbours_by};
pub use develop::{
    Dropped, JointRule, MAX_SENTENCE_LENGTH, MountRule, REWRITE_PASSES, ReadRules, Reader, Reading,
    SensorRule, develop, read, read_with, rewrite, rotation,
};
pub use error::LSystemError;
pub use grammar::{Grammar, MAX_RULE_LENGTH, ModuleSymbol, Mount, Move, Symbol};
pub use json::{grammar_from_value, grammar_to_value};
pub use mutation::GrammarMutation;

use crate::body::{Body, Node};
use crate::brain::{Brain, Phenotype};
use crate::cppn::{CppnGenome, CppnParams, Fitness, InnovationRegistry};
use crate::genotype::{DecodeSettings, NeighbourRule, WeightMapping};
use crate::rng::StreamRng;
use crate::shares::{Bred, Shares};
use serde::{Deserialize, Serialize};

/// Variation and decoding parameters of the L-system encoding, with the paper's defaults.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LSystemParams {
    /// Random rules have s segments, s uniform in 1..=max_segments (one s per genome).
    pub max_segments: usize,
    /// Probability that a child's grammar is mutated (one delete, swap or add).
    pub p_mutation: f64,
    /// Most modules a body may have.
    pub max_modules: usize,
    /// Joints whose cells are at most this far apart (3-D Manhattan) are coupled in the CPG.
    pub neighbour_distance: u32,
    /// Maps the CPPN's output in [-1, 1] to a CPG weight in rad/s.
    pub weight_scale: f64,
    /// Which joints the CPG couples (with `neighbour_distance`).
    // Left out of the stored config at its default, so that configs from before it was a setting still
    // match their databases on resume; likewise `weight_mapping`.
    #[serde(skip_serializing_if = "is_default")]
    pub neighbour_rule: NeighbourRule,
    /// How the CPPN's output becomes a CPG weight.
    #[serde(skip_serializing_if = "is_default")]
    pub weight_mapping: WeightMapping,
    /// Variation parameters of the CPPN.
    pub cppn: CppnParams,
}

/// Whether a setting has its default value (for `skip_serializing_if`).
pub(crate) fn is_default<T: Default + PartialEq>(v: &T) -> bool {
    *v == T::default()
}

impl Default for LSystemParams {
    fn default() -> Self {
        let d = DecodeSettings::default();
        LSystemParams {
            max_segments: 3,
            p_mutation: 0.59,
            max_modules: d.max_modules,
            neighbour_distance: d.neighbour_distance,
            weight_scale: d.weight_scale,
            neighbour_rule: d.neighbour_rule,
            weight_mapping: d.weight_mapping,
            cppn: CppnParams::default(),
        }
    }
}

impl LSystemParams {
    /// The settings genotypes of this encoding are decoded with.
    pub fn decode_settings(&self) -> DecodeSettings {
        DecodeSettings {
            max_modules: self.max_modules,
            neighbour_distance: self.neighbour_distance,
            weight_scale: self.weight_scale,
            // Development never puts a joint on a joint: nothing to allow.
            allow_joint_on_joint: false,
            neighbour_rule: self.neighbour_rule,
            weight_mapping: self.weight_mapping,
        }
    }
}

/// An L-system genotype: the body grammar and the CPPN of the brain.
#[derive(Debug, Clone, PartialEq)]
pub struct LSystemGenome {
    /// The grammar.
    pub grammar: Grammar,
    /// The CPPN genome.
    pub cppn: CppnGenome,
}

impl LSystemGenome {
    /// A random individual: a random grammar, then the initial CPPN, from one stream in that order.
    pub fn random(params: &LSystemParams, rng: &mut StreamRng) -> LSystemGenome {
        LSystemGenome {
            grammar: random::random_grammar(params.max_segments, rng),
            cppn: CppnGenome::random(&params.cppn, rng),
        }
    }

    /// A mutated copy: the grammar (with `p_mutation`), then the CPPN (always one operator), from one
    /// stream in that order; structural CPPN changes take their numbers from `registry`.
    pub fn mutate(
        &self,
        params: &LSystemParams,
        registry: &mut InnovationRegistry,
        rng: &mut StreamRng,
    ) -> LSystemGenome {
        let (grammar, _) = mutation::mutate(&self.grammar, params.p_mutation, rng);
        let (cppn, _, _) = self.cppn.mutate(&params.cppn, registry, rng);
        LSystemGenome { grammar, cppn }
    }

    /// A child of `self` (fitness `fa`) and `other` (fitness `fb`): each rule from either parent with a
    /// fair coin, then NEAT crossover of the CPPNs, from one stream in that order.
    pub fn crossover(
        &self,
        fa: Fitness,
        other: &LSystemGenome,
        fb: Fitness,
        rng: &mut StreamRng,
    ) -> LSystemGenome {
        self.crossover_with_shares(fa, other, fb, rng).genotype
    }

    /// [`LSystemGenome::crossover`], with `self`'s shares of the child: of its rules' symbols (body) and
    /// of its CPPN's genes (brain).
    pub fn crossover_with_shares(
        &self,
        fa: Fitness,
        other: &LSystemGenome,
        fb: Fitness,
        rng: &mut StreamRng,
    ) -> Bred<LSystemGenome> {
        let (grammar, body) = crossover::crossover(&self.grammar, &other.grammar, rng);
        let (cppn, brain) = self.cppn.crossover_with_share(fa, &other.cppn, fb, rng);
        Bred {
            genotype: LSystemGenome { grammar, cppn },
            shares: Shares { body, brain },
        }
    }

    /// The module tree the grammar develops into, each module with its symbol.
    pub fn develop(&self, max_modules: usize) -> Node<ModuleSymbol> {
        develop::develop(&self.grammar, max_modules)
    }

    /// The robot: the developed body and its CPG brain.
    pub fn decode(&self, settings: &DecodeSettings) -> Result<Phenotype, LSystemError> {
        let tree = self.develop(settings.max_modules);
        let body = Body::build_with_limit(&tree, settings.max_modules)?;
        let net = cpg_network_with(&body, &self.cppn.compile(), settings);
        Ok(Phenotype {
            body,
            brain: Brain::Cpg(net),
        })
    }

    /// The genome file, pretty-printed.
    pub fn to_json(&self) -> String {
        json::to_json(self)
    }

    /// Reads a genome file.
    pub fn from_json(text: &str) -> Result<LSystemGenome, LSystemError> {
        json::from_json(text)
    }

    /// The genome file as a JSON value.
    pub fn to_value(&self) -> serde_json::Value {
        json::to_value(self)
    }

    /// Reads a genome from parsed JSON.
    pub fn from_value(value: &serde_json::Value) -> Result<LSystemGenome, LSystemError> {
        json::from_value(value)
    }
}

/// Grammar-level operators, exposed for tests and studies of the encoding.
pub mod operators {
    pub use super::crossover::crossover as crossover_grammar;
    pub use super::mutation::{mutate as mutate_grammar, random_symbol};
    pub use super::random::random_grammar;
}
