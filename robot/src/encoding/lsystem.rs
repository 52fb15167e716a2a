//! The L-system encoding as a run uses it.

use super::{Encoding, EncodingError, EncodingKind, ParamsError, mismatch, restore_registry};
use crate::cppn::{CppnParams, Fitness, InnovationRegistry, MAX_WEIGHT};
use crate::genotype::{DecodeSettings, Genotype, MAX_DECODE_MODULES};
use crate::lsystem::{LSystemGenome, LSystemParams, MAX_RULE_LENGTH};
use crate::rng::StreamRng;
use crate::shares::Bred;

/// The L-system encoding's name.
pub const NAME: &str = "lsystem";

/// The L-system encoding: one innovation registry per run, numbering the CPPNs' structural changes.
#[derive(Debug, Clone)]
pub struct LSystemEncoding {
    params: LSystemParams,
    registry: InnovationRegistry,
}

impl LSystemEncoding {
    /// The encoding with these (validated) parameters and a fresh registry.
    pub fn new(params: LSystemParams) -> LSystemEncoding {
        LSystemEncoding {
            params,
            registry: InnovationRegistry::new(),
        }
    }
}

impl Encoding for LSystemEncoding {
    fn kind(&self) -> EncodingKind {
        EncodingKind::LSystem
    }

    fn random(&self, rng: &mut StreamRng) -> Genotype {
        Genotype::LSystem(LSystemGenome::random(&self.params, rng))
    }

    fn breed(
        &mut self,
        (a, fa): (&Genotype, Fitness),
        (b, fb): (&Genotype, Fitness),
        crossover: &mut StreamRng,
        mutation: &mut StreamRng,
    ) -> Result<Bred<Genotype>, EncodingError> {
        let (Genotype::LSystem(x), Genotype::LSystem(y)) = (a, b) else {
            return Err(mismatch(self.kind(), a, b));
        };
        let crossed = x.crossover_with_shares(fa, y, fb, crossover);
        let child = crossed
            .genotype
            .mutate(&self.params, &mut self.registry, mutation);
        Ok(Bred {
            genotype: Genotype::LSystem(child),
            shares: crossed.shares,
        })
    }

    fn begin_generation(&mut self) {
        // The same structural CPPN change gets the same numbers within one generation only.
        self.registry.begin_generation();
    }

    fn encoding_state(&self) -> Option<String> {
        Some(self.registry.to_json())
    }

    fn restore(&mut self, state: Option<&str>) -> Result<(), EncodingError> {
        self.registry = restore_registry(state)?;
        Ok(())
    }

    fn decode_settings(&self) -> DecodeSettings {
        self.params.decode_settings()
    }
}

/// Checks the `[lsystem]` section.
pub fn validate(p: &LSystemParams) -> Result<(), ParamsError> {
    if !(0.0..=1.0).contains(&p.p_mutation) {
        return Err(ParamsError::range(
            NAME,
            "p_mutation",
            p.p_mutation,
            "a probability must be in [0, 1]",
        ));
    }
    // Three symbols per segment, plus the leading C of the C rule, must fit in a rule.
    let max_segments = (MAX_RULE_LENGTH - 1) / 3;
    if !(1..=max_segments).contains(&p.max_segments) {
        return Err(ParamsError::range(
            NAME,
            "max_segments",
            p.max_segments,
            &format!(
                "must be in [1, {max_segments}] (a rule holds at most {MAX_RULE_LENGTH} symbols)"
            ),
        ));
    }
    if !(1..=MAX_DECODE_MODULES).contains(&p.max_modules) {
        return Err(ParamsError::range(
            NAME,
            "max_modules",
            p.max_modules,
            &format!("must be in [1, {MAX_DECODE_MODULES}]"),
        ));
    }
    p.decode_settings()
        .validate()
        .map_err(|e| ParamsError::decode(NAME, e))?;
    validate_cppn(&p.cppn, &format!("{NAME}.cppn"))
}

/// Checks a CPPN section (`[lsystem.cppn]`, or the hybrid's `[hybrid.cppn]`), naming keys under `section`.
pub fn validate_cppn(c: &CppnParams, section: &str) -> Result<(), ParamsError> {
    let weights = [
        ("p_add_node", c.p_add_node),
        ("p_add_link", c.p_add_link),
        ("p_remove_link", c.p_remove_link),
        ("p_perturb_weights", c.p_perturb_weights),
        ("p_change_activation", c.p_change_activation),
    ];
    for (name, w) in weights {
        if !(w.is_finite() && w >= 0.0) {
            return Err(ParamsError::range(
                section,
                name,
                w,
                "a roulette weight must be finite and >= 0",
            ));
        }
    }
    if weights.iter().map(|(_, w)| w).sum::<f64>() <= 0.0 {
        return Err(ParamsError::Inconsistent {
            key: section.to_string(),
            problem: "the p_* roulette weights must have a positive sum".into(),
        });
    }
    if !(c.weight_sigma.is_finite() && c.weight_sigma >= 0.0) {
        return Err(ParamsError::range(
            section,
            "weight_sigma",
            c.weight_sigma,
            "must be >= 0",
        ));
    }
    if !(c.max_weight > 0.0 && c.max_weight <= MAX_WEIGHT) {
        return Err(ParamsError::range(
            section,
            "max_weight",
            c.max_weight,
            "must be in (0, 8]",
        ));
    }
    if !(c.initial_weight >= 0.0 && c.initial_weight <= c.max_weight) {
        return Err(ParamsError::range(
            section,
            "initial_weight",
            c.initial_weight,
            "must be in [0, max_weight]",
        ));
    }
    Ok(())
}
