//! The hybrid encoding as a run uses it: the tree body with the CPPN brain.

use super::{Encoding, EncodingError, EncodingKind, ParamsError, mismatch, restore_registry};
use crate::cppn::{Fitness, InnovationRegistry};
use crate::genotype::{DecodeSettings, Genotype};
use crate::hybrid::{HybridGenome, HybridParams};
use crate::rng::StreamRng;
use crate::shares::Bred;

/// The hybrid encoding's name.
pub const NAME: &str = "hybrid";

/// The hybrid encoding: like the L-system encoding, one innovation registry per run for the CPPNs.
///
/// Each purpose's stream is shared by the body and the brain, the body drawing first: genesis grows the
/// tree body and then the initial CPPN, crossover crosses the bodies and then the CPPNs, mutation mutates
/// the body and then the CPPN (`docs/deviations-encodings.md`).
#[derive(Debug, Clone)]
pub struct HybridEncoding {
    params: HybridParams,
    registry: InnovationRegistry,
}

impl HybridEncoding {
    /// The encoding with these (validated) parameters and a fresh registry.
    pub fn new(params: HybridParams) -> HybridEncoding {
        HybridEncoding {
            params,
            registry: InnovationRegistry::new(),
        }
    }
}

impl Encoding for HybridEncoding {
    fn kind(&self) -> EncodingKind {
        EncodingKind::Hybrid
    }

    fn random(&self, rng: &mut StreamRng) -> Genotype {
        Genotype::Hybrid(HybridGenome::random(&self.params, rng))
    }

    fn breed(
        &mut self,
        (a, fa): (&Genotype, Fitness),
        (b, fb): (&Genotype, Fitness),
        crossover: &mut StreamRng,
        mutation: &mut StreamRng,
    ) -> Result<Bred<Genotype>, EncodingError> {
        let (Genotype::Hybrid(x), Genotype::Hybrid(y)) = (a, b) else {
            return Err(mismatch(self.kind(), a, b));
        };
        let crossed = x.crossover_with_shares(fa, y, fb, &self.params, crossover);
        let child = crossed
            .genotype
            .mutate(&self.params, &mut self.registry, mutation);
        Ok(Bred {
            genotype: Genotype::Hybrid(child),
            shares: crossed.shares,
        })
    }

    fn begin_generation(&mut self) {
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

/// Checks the `[hybrid]` section: the body as a tree section, the CPPN as the L-system's, then the CPG
/// decode settings.
pub fn validate(p: &HybridParams) -> Result<(), ParamsError> {
    super::tree::validate(&p.body, &format!("{NAME}.body"))?;
    super::validate_cppn(&p.cppn, &format!("{NAME}.cppn"))?;
    p.decode_settings()
        .validate()
        .map_err(|e| ParamsError::decode(NAME, e))
}
