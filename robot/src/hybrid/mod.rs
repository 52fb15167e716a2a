//! The hybrid encoding: the tree encoding's body with the L-system encoding's HyperNEAT CPPN brain.
//!
//! It separates the effect of the body encoding from that of the brain encoding (the original Revolve had
//! such a hybrid). The body is a plain module tree: the tree encoding's per-joint oscillator genes are
//! stripped, because the CPPN gives the brain and genes nobody reads would only drift neutrally in the
//! stored genotypes. The tree operators still run on the body as the tree encoding runs them (with fixed
//! placeholder genes on the joints, stripped again afterwards), so a body grows, crosses and mutates with
//! exactly the tree encoding's draws. The brain is the L-system encoding's CPG, weighted by the CPPN
//! queried at the joints' cells ([`crate::lsystem::cpg_network`]).

mod json;

use crate::body::{Body, BodyError, BodyTree, ModuleKind};
use crate::brain::{Brain, Oscillator, Phenotype};
use crate::cppn::{CppnError, CppnGenome, CppnParams, Fitness, InnovationRegistry};
use crate::genotype::{DecodeSettings, NeighbourRule, WeightMapping};
use crate::lsystem::{cpg_network_with, is_default};
use crate::rng::StreamRng;
use crate::shares::{Bred, Shares};
use crate::tree::{Gene, TreeGenome, TreeParams, check_no_joint_on_joint};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// Variation and decoding parameters of the hybrid encoding: the `[hybrid]` config section, with the
/// body in `[hybrid.body]` and the CPPN in `[hybrid.cppn]`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct HybridParams {
    /// The body's growth, crossover and mutation, as the tree encoding has them (its oscillator settings,
    /// `p_perturb_oscillators`, `p_perturb_joint` and `oscillator_sigma`, change nothing here).
    pub body: TreeParams,
    /// Variation parameters of the CPPN, as the L-system encoding has them.
    pub cppn: CppnParams,
    /// Joints whose cells are at most this far apart (3-D Manhattan) are coupled in the CPG.
    pub neighbour_distance: u32,
    /// Maps the CPPN's output in [-1, 1] to a CPG weight in rad/s.
    pub weight_scale: f64,
    /// Which joints the CPG couples (with `neighbour_distance`).
    #[serde(skip_serializing_if = "is_default")]
    pub neighbour_rule: NeighbourRule,
    /// How the CPPN's output becomes a CPG weight.
    #[serde(skip_serializing_if = "is_default")]
    pub weight_mapping: WeightMapping,
}

impl Default for HybridParams {
    fn default() -> Self {
        let d = DecodeSettings::default();
        HybridParams {
            body: TreeParams::default(),
            cppn: CppnParams::default(),
            neighbour_distance: d.neighbour_distance,
            weight_scale: d.weight_scale,
            neighbour_rule: d.neighbour_rule,
            weight_mapping: d.weight_mapping,
        }
    }
}

impl HybridParams {
    /// The settings genotypes of this encoding are decoded with.
    pub fn decode_settings(&self) -> DecodeSettings {
        DecodeSettings {
            max_modules: self.body.max_modules,
            neighbour_distance: self.neighbour_distance,
            weight_scale: self.weight_scale,
            allow_joint_on_joint: self.body.allow_joint_on_joint,
            neighbour_rule: self.neighbour_rule,
            weight_mapping: self.weight_mapping,
        }
    }
}

/// Why a hybrid genome is not valid.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum HybridError {
    /// The body does not lay out (collision, too many modules, bad file).
    #[error("body: {0}")]
    Body(#[from] BodyError),
    /// The CPPN is not valid.
    #[error("cppn: {0}")]
    Cppn(#[from] CppnError),
    /// The genome file is not shaped as `{"body": ..., "cppn": ...}`.
    #[error("{0}")]
    Json(String),
}

/// A hybrid genotype: a plain module tree and the CPPN of its brain.
#[derive(Debug, Clone, PartialEq)]
pub struct HybridGenome {
    /// The body, rooted at the core, without genes.
    pub body: BodyTree,
    /// The CPPN genome.
    pub cppn: CppnGenome,
}

/// The genes the tree operators see on a hybrid's joints: any valid oscillator does, since no tree
/// operator's choices depend on gene values, and they are stripped again.
const PLACEHOLDER: Oscillator = Oscillator {
    period: 1.0,
    phase: 0.0,
    amplitude: 0.5,
};

/// The body as the tree operators take it.
fn with_genes(body: &BodyTree) -> TreeGenome {
    TreeGenome {
        root: body.map(&mut |n| -> Gene { (n.kind == ModuleKind::Joint).then_some(PLACEHOLDER) }),
    }
}

impl HybridGenome {
    /// A random individual: a random tree body, then the initial CPPN, from one stream in that order.
    pub fn random(params: &HybridParams, rng: &mut StreamRng) -> HybridGenome {
        HybridGenome {
            body: TreeGenome::random(&params.body, rng).root.shape(),
            cppn: CppnGenome::random(&params.cppn, rng),
        }
    }

    /// A mutated copy: the body as the tree encoding mutates it, then the CPPN (one operator), from one
    /// stream in that order; structural CPPN changes take their numbers from `registry`.
    pub fn mutate(
        &self,
        params: &HybridParams,
        registry: &mut InnovationRegistry,
        rng: &mut StreamRng,
    ) -> HybridGenome {
        let body = with_genes(&self.body)
            .mutate(&params.body, rng)
            .root
            .shape();
        let (cppn, _, _) = self.cppn.mutate(&params.cppn, registry, rng);
        HybridGenome { body, cppn }
    }

    /// A child of `self` (first parent, fitness `fa`) and `other` (fitness `fb`): tree crossover of the
    /// bodies, then NEAT crossover of the CPPNs, from one stream in that order.
    pub fn crossover(
        &self,
        fa: Fitness,
        other: &HybridGenome,
        fb: Fitness,
        params: &HybridParams,
        rng: &mut StreamRng,
    ) -> HybridGenome {
        self.crossover_with_shares(fa, other, fb, params, rng)
            .genotype
    }

    /// [`HybridGenome::crossover`], with `self`'s shares of the child: of its modules (body) and of its
    /// CPPN's genes (brain).
    pub fn crossover_with_shares(
        &self,
        fa: Fitness,
        other: &HybridGenome,
        fb: Fitness,
        params: &HybridParams,
        rng: &mut StreamRng,
    ) -> Bred<HybridGenome> {
        let body = with_genes(&self.body).crossover_with_shares(
            &with_genes(&other.body),
            &params.body,
            rng,
        );
        let (cppn, brain) = self.cppn.crossover_with_share(fa, &other.cppn, fb, rng);
        Bred {
            genotype: HybridGenome {
                body: body.genotype.root.shape(),
                cppn,
            },
            shares: Shares {
                body: body.shares.body,
                brain,
            },
        }
    }

    /// The robot: the body and the CPG brain the CPPN weights.
    pub fn decode(&self, settings: &DecodeSettings) -> Result<Phenotype, HybridError> {
        let body = Body::build_with_limit(&self.body, settings.max_modules)?;
        if !settings.allow_joint_on_joint {
            check_no_joint_on_joint(&self.body)?;
        }
        let net = cpg_network_with(&body, &self.cppn.compile(), settings);
        Ok(Phenotype {
            body,
            brain: Brain::Cpg(net),
        })
    }

    /// The genome file, pretty-printed: `{"body": <body file>, "cppn": {...}}`.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.to_value()).unwrap_or_default()
    }

    /// Reads a genome file.
    pub fn from_json(text: &str) -> Result<HybridGenome, HybridError> {
        let value: serde_json::Value =
            serde_json::from_str(text).map_err(|e| HybridError::Json(e.to_string()))?;
        Self::from_value(&value)
    }

    /// The genome file as a JSON value.
    pub fn to_value(&self) -> serde_json::Value {
        json::to_value(self)
    }

    /// Reads a genome from parsed JSON: exactly the keys `body` and `cppn`, both checked.
    pub fn from_value(value: &serde_json::Value) -> Result<HybridGenome, HybridError> {
        json::from_value(value)
    }
}
