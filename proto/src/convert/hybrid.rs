//! Hybrid genomes: the tree body and the CPPN.

use super::ConvertError;
use super::lsystem::{cppn_from_proto, cppn_to_proto};
use super::tree::{body_from_proto, body_to_proto};
use crate::v1;
use robot::{HybridError, HybridGenome};

/// A hybrid genome as a message.
pub fn hybrid_genome_to_proto(genome: &HybridGenome) -> v1::HybridGenome {
    v1::HybridGenome {
        body: Some(body_to_proto(&genome.body)),
        cppn: Some(cppn_to_proto(&genome.cppn)),
    }
}

/// A hybrid genome from a message: a plain body that lays out within `max_modules` modules (no oscillator
/// genes) and a valid CPPN (acyclic, no dangling link, weights in bounds).
pub fn hybrid_genome_from_proto(
    genome: &v1::HybridGenome,
    max_modules: usize,
) -> Result<HybridGenome, ConvertError> {
    let body = genome
        .body
        .as_ref()
        .ok_or(ConvertError::Missing("hybrid.body"))?;
    let cppn = genome
        .cppn
        .as_ref()
        .ok_or(ConvertError::Missing("hybrid.cppn"))?;
    Ok(HybridGenome {
        body: body_from_proto(body, max_modules)?,
        cppn: cppn_from_proto(cppn).map_err(HybridError::from)?,
    })
}
