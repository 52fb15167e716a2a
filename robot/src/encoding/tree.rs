//! The tree encoding as a run uses it.

use super::{Encoding, EncodingError, EncodingKind, ParamsError, mismatch};
use crate::cppn::Fitness;
use crate::genotype::{DecodeSettings, Genotype, MAX_DECODE_MODULES};
use crate::rng::StreamRng;
use crate::shares::Bred;
use crate::tree::{TreeGenome, TreeParams};

/// The tree encoding's name.
pub const NAME: &str = "tree";

/// The direct tree encoding: no run-wide state, decoded with its module limit only.
#[derive(Debug, Clone)]
pub struct TreeEncoding {
    params: TreeParams,
}

impl TreeEncoding {
    /// The encoding with these (validated) parameters.
    pub fn new(params: TreeParams) -> TreeEncoding {
        TreeEncoding { params }
    }
}

impl Encoding for TreeEncoding {
    fn kind(&self) -> EncodingKind {
        EncodingKind::Tree
    }

    fn random(&self, rng: &mut StreamRng) -> Genotype {
        Genotype::Tree(TreeGenome::random(&self.params, rng))
    }

    fn breed(
        &mut self,
        (a, _): (&Genotype, Fitness),
        (b, _): (&Genotype, Fitness),
        crossover: &mut StreamRng,
        mutation: &mut StreamRng,
    ) -> Result<Bred<Genotype>, EncodingError> {
        let (Genotype::Tree(x), Genotype::Tree(y)) = (a, b) else {
            return Err(mismatch(self.kind(), a, b));
        };
        let crossed = x.crossover_with_shares(y, &self.params, crossover);
        Ok(Bred {
            genotype: Genotype::Tree(crossed.genotype.mutate(&self.params, mutation)),
            shares: crossed.shares,
        })
    }

    fn decode_settings(&self) -> DecodeSettings {
        DecodeSettings {
            allow_joint_on_joint: self.params.allow_joint_on_joint,
            ..DecodeSettings::default().with_max_modules(self.params.max_modules)
        }
    }
}

/// Checks a tree section (`[tree]`, or the hybrid's `[hybrid.body]`), naming keys under `section`.
pub fn validate(p: &TreeParams, section: &str) -> Result<(), ParamsError> {
    let range = |name: &str, v: &dyn std::fmt::Display, expected: &str| {
        Err(ParamsError::range(section, name, v, expected))
    };
    let probabilities = [
        ("p_delete_subtree", p.p_delete_subtree),
        ("p_add_module", p.p_add_module),
        ("p_duplicate_subtree", p.p_duplicate_subtree),
        ("p_swap_subtrees", p.p_swap_subtrees),
        ("p_perturb_oscillators", p.p_perturb_oscillators),
        ("p_perturb_joint", p.p_perturb_joint),
    ];
    for (name, v) in probabilities {
        if !(0.0..=1.0).contains(&v) {
            return range(name, &v, "a probability must be in [0, 1]");
        }
    }
    if !(1..=MAX_DECODE_MODULES).contains(&p.max_modules) {
        let expected = format!("must be in [1, {MAX_DECODE_MODULES}]");
        return range("max_modules", &p.max_modules, &expected);
    }
    if p.min_modules > p.max_modules {
        return range(
            "min_modules",
            &p.min_modules,
            &format!("must not exceed {section}.max_modules = {}", p.max_modules),
        );
    }
    if !(p.oscillator_sigma.is_finite() && p.oscillator_sigma >= 0.0) {
        return range("oscillator_sigma", &p.oscillator_sigma, "must be >= 0");
    }
    if !p.random_size_mean.is_finite() {
        return range("random_size_mean", &p.random_size_mean, "must be finite");
    }
    if !(p.random_size_sd.is_finite() && p.random_size_sd >= 0.0) {
        return range(
            "random_size_sd",
            &p.random_size_sd,
            "must be finite and >= 0",
        );
    }
    if p.slot_weights.iter().any(|w| !(w.is_finite() && *w >= 0.0))
        || p.slot_weights.iter().sum::<f64>() <= 0.0
    {
        return range(
            "slot_weights",
            &format!("{:?}", p.slot_weights),
            "need non-negative weights with a positive sum",
        );
    }
    Ok(())
}
