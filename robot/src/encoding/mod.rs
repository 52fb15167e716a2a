//! What every genetic encoding supplies, in one place: its name, the validation of its config section, random
//! genomes, breeding (crossover then mutation), the run-wide state it must save and restore, and the
//! settings its genotypes are decoded with.
//!
//! Each encoding lives in its own module (`tree`, `lsystem`, `hybrid`); [`EncodingKind`] lists them and
//! builds the [`Encoding`] a run breeds with. Nothing outside these modules switches on the encoding or
//! spells an encoding's name.

mod hybrid;
mod lsystem;
mod tree;

pub use hybrid::HybridEncoding;
pub use lsystem::{LSystemEncoding, validate_cppn};
pub use tree::TreeEncoding;

use crate::cppn::{CppnError, Fitness, InnovationRegistry};
use crate::genotype::{DecodeSettings, DecodeSettingsError, Genotype};
use crate::hybrid::HybridParams;
use crate::lsystem::LSystemParams;
use crate::rng::{Purpose, StreamRng, stream};
use crate::shares::Bred;
use crate::tree::TreeParams;
use serde::{Deserialize, Serialize};
use std::fmt;
use std::str::FromStr;
use thiserror::Error;

/// Which genetic encoding an experiment evolves; serialised as its name.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord, Serialize, Deserialize)]
#[serde(try_from = "String", into = "&'static str")]
pub enum EncodingKind {
    /// The direct tree encoding: module tree with oscillator genes.
    Tree,
    /// The indirect encoding: L-system body grammar and HyperNEAT CPPN brain.
    LSystem,
    /// The tree encoding's body with the L-system encoding's CPPN brain.
    Hybrid,
}

impl EncodingKind {
    /// Every encoding, in the order reports list them.
    pub const ALL: [EncodingKind; 3] = [
        EncodingKind::Tree,
        EncodingKind::LSystem,
        EncodingKind::Hybrid,
    ];

    /// The name used in configs, databases, files and the worker's Info.
    pub fn name(self) -> &'static str {
        match self {
            EncodingKind::Tree => tree::NAME,
            EncodingKind::LSystem => lsystem::NAME,
            EncodingKind::Hybrid => hybrid::NAME,
        }
    }

    /// The encoding a run of this kind breeds with, on parameters checked by [`EncodingParams::validate`].
    pub fn build(self, params: &EncodingParams) -> Box<dyn Encoding> {
        match self {
            EncodingKind::Tree => Box::new(TreeEncoding::new(params.tree.clone())),
            EncodingKind::LSystem => Box::new(LSystemEncoding::new(params.lsystem.clone())),
            EncodingKind::Hybrid => Box::new(HybridEncoding::new(params.hybrid.clone())),
        }
    }
}

impl fmt::Display for EncodingKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A name that is no encoding's.
#[derive(Debug, Error, Clone, PartialEq)]
#[error("unknown encoding {0:?}: expected one of {names}", names = names())]
pub struct UnknownEncoding(pub String);

fn names() -> String {
    EncodingKind::ALL.map(EncodingKind::name).join(", ")
}

impl FromStr for EncodingKind {
    type Err = UnknownEncoding;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        EncodingKind::ALL
            .into_iter()
            .find(|k| k.name() == s)
            .ok_or_else(|| UnknownEncoding(s.to_string()))
    }
}

impl TryFrom<String> for EncodingKind {
    type Error = UnknownEncoding;

    fn try_from(s: String) -> Result<Self, Self::Error> {
        s.parse()
    }
}

impl From<EncodingKind> for &'static str {
    fn from(kind: EncodingKind) -> &'static str {
        kind.name()
    }
}

/// The config sections of every encoding (`[tree]`, `[lsystem]`, `[hybrid]`); each encoding reads its own.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct EncodingParams {
    /// Variation parameters of the tree encoding.
    pub tree: TreeParams,
    /// Variation and decoding parameters of the L-system encoding.
    pub lsystem: LSystemParams,
    /// Variation and decoding parameters of the hybrid encoding.
    pub hybrid: HybridParams,
}

impl EncodingParams {
    /// Checks every section, so that a bad value stops a run whichever encoding it evolves; the error
    /// names the key.
    pub fn validate(&self) -> Result<(), ParamsError> {
        tree::validate(&self.tree, tree::NAME)?;
        lsystem::validate(&self.lsystem)?;
        hybrid::validate(&self.hybrid)
    }
}

/// The encoding of an experiment and its parameters, read from an experiment config (other keys are
/// ignored): how tools other than the master (e.g. `worker eval --config`) learn the decode settings.
#[derive(Debug, Clone, PartialEq, Deserialize)]
pub struct ExperimentEncoding {
    /// The encoding.
    pub encoding: EncodingKind,
    /// The sections of every encoding.
    #[serde(flatten)]
    pub params: EncodingParams,
}

/// A config value an encoding cannot run with; the key is spelled as in the config file.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ParamsError {
    /// A value outside what the encoding accepts.
    #[error("{key} = {value}: {expected}")]
    OutOfRange {
        /// The key, e.g. `tree.p_add_module`.
        key: String,
        /// The value, as text.
        value: String,
        /// What is accepted.
        expected: String,
    },
    /// Values that are each fine but not together.
    #[error("{key}: {problem}")]
    Inconsistent {
        /// The key or section, e.g. `lsystem.cppn`.
        key: String,
        /// What is wrong.
        problem: String,
    },
}

impl ParamsError {
    /// The key at fault.
    pub fn key(&self) -> &str {
        match self {
            ParamsError::OutOfRange { key, .. } | ParamsError::Inconsistent { key, .. } => key,
        }
    }

    fn range(section: &str, name: &str, value: impl fmt::Display, expected: &str) -> ParamsError {
        ParamsError::OutOfRange {
            key: format!("{section}.{name}"),
            value: value.to_string(),
            expected: expected.to_string(),
        }
    }

    /// A decode setting out of range, named as a key of `section`.
    fn decode(section: &str, e: DecodeSettingsError) -> ParamsError {
        ParamsError::range(section, e.name, e.value, &format!("must be {}", e.expected))
    }
}

/// Why a run cannot breed or continue.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum EncodingError {
    /// A parent of another encoding than the run's.
    #[error("a {found} genotype cannot be bred by the {expected} encoding: a run has one encoding")]
    Mismatch {
        /// The run's encoding.
        expected: EncodingKind,
        /// The parent's.
        found: EncodingKind,
    },
    /// No saved state where the encoding needs one.
    #[error(
        "no saved {what} to continue from (the state of the last stored generation is missing)"
    )]
    MissingState {
        /// What is missing.
        what: &'static str,
    },
    /// A saved state that does not read back.
    #[error("the saved innovation registry cannot be restored: {0}")]
    BadState(#[from] CppnError),
}

/// A genetic encoding as a run uses it. Every random draw comes from the streams it is given, so a child
/// depends only on (seed, purpose, generation, position) and on the run-wide state, which is saved with
/// each generation ([`Encoding::encoding_state`]) and restored on resume ([`Encoding::restore`]).
pub trait Encoding: Send + Sync {
    /// Which encoding this is.
    fn kind(&self) -> EncodingKind;

    /// A random genome of generation 0.
    fn random(&self, rng: &mut StreamRng) -> Genotype;

    /// A child of `first` and `second` (each with its fitness), with `first`'s shares of it: crossover from
    /// `crossover`, then mutation from `mutation`. Children of a generation are bred in position order,
    /// since they may share run-wide state.
    fn breed(
        &mut self,
        first: (&Genotype, Fitness),
        second: (&Genotype, Fitness),
        crossover: &mut StreamRng,
        mutation: &mut StreamRng,
    ) -> Result<Bred<Genotype>, EncodingError>;

    /// Called before the children of a generation are bred.
    fn begin_generation(&mut self) {}

    /// The run-wide state, as JSON text, to save once a generation is bred; `None` if there is none.
    fn encoding_state(&self) -> Option<String> {
        None
    }

    /// Restores the state saved with the generation a resumed run continues from.
    fn restore(&mut self, state: Option<&str>) -> Result<(), EncodingError> {
        let _ = state;
        Ok(())
    }

    /// The settings this run's genotypes are decoded with.
    fn decode_settings(&self) -> DecodeSettings;
}

/// The child at `position` of `generation` (> 0) of a run with `seed`, bred by `encoding` from its two
/// parents (each with its fitness), with the first parent's shares of it. The crossover and mutation streams
/// are the run's (seed, purpose, generation, position), so the same parents give the same child wherever it
/// is bred: the master breeds it, and analysis breeds it again to learn the shares of runs that did not
/// store them.
pub fn breed_at(
    encoding: &mut dyn Encoding,
    seed: u64,
    (generation, position): (u32, u32),
    first: (&Genotype, Fitness),
    second: (&Genotype, Fitness),
) -> Result<Bred<Genotype>, EncodingError> {
    let (g, p) = (generation.into(), position.into());
    let mut crossover = stream(seed, Purpose::Crossover, g, p);
    let mut mutation = stream(seed, Purpose::Mutation, g, p);
    encoding.breed(first, second, &mut crossover, &mut mutation)
}

/// The innovation registry saved by an encoding with a CPPN.
fn restore_registry(state: Option<&str>) -> Result<InnovationRegistry, EncodingError> {
    let s = state.ok_or(EncodingError::MissingState {
        what: "innovation registry",
    })?;
    Ok(InnovationRegistry::from_json(s)?)
}

/// The error for parents of another encoding.
fn mismatch(expected: EncodingKind, first: &Genotype, second: &Genotype) -> EncodingError {
    let found = if first.encoding() == expected {
        second.encoding()
    } else {
        first.encoding()
    };
    EncodingError::Mismatch { expected, found }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn names_round_trip_and_unknown_names_list_the_known_ones() {
        for k in EncodingKind::ALL {
            assert_eq!(k.name().parse::<EncodingKind>(), Ok(k));
            assert_eq!(
                serde_json::to_string(&k).unwrap(),
                format!("\"{}\"", k.name())
            );
            assert_eq!(
                serde_json::from_str::<EncodingKind>(&format!("\"{k}\"")).unwrap(),
                k
            );
        }
        let e = "dna".parse::<EncodingKind>().unwrap_err().to_string();
        assert_eq!(
            e,
            "unknown encoding \"dna\": expected one of tree, lsystem, hybrid"
        );
    }

    #[test]
    fn every_kind_builds_its_encoding() {
        let p = EncodingParams::default();
        p.validate().unwrap();
        for k in EncodingKind::ALL {
            assert_eq!(k.build(&p).kind(), k);
        }
    }

    #[test]
    fn bad_values_name_their_key() {
        let mut p = EncodingParams::default();
        p.tree.p_add_module = 2.0;
        let e = p.validate().unwrap_err();
        assert_eq!(e.key(), "tree.p_add_module");
        assert_eq!(
            e.to_string(),
            "tree.p_add_module = 2: a probability must be in [0, 1]"
        );
        let mut p = EncodingParams::default();
        p.hybrid.body.min_modules = 60;
        assert_eq!(p.validate().unwrap_err().key(), "hybrid.body.min_modules");
        let mut p = EncodingParams::default();
        p.hybrid.cppn.max_weight = 9.0;
        assert_eq!(p.validate().unwrap_err().key(), "hybrid.cppn.max_weight");
        let mut p = EncodingParams::default();
        p.hybrid.weight_scale = 0.0;
        assert_eq!(p.validate().unwrap_err().key(), "hybrid.weight_scale");
        let mut p = EncodingParams::default();
        p.lsystem.neighbour_distance = 0;
        assert_eq!(
            p.validate().unwrap_err().key(),
            "lsystem.neighbour_distance"
        );
        let mut p = EncodingParams::default();
        p.lsystem.cppn.p_add_node = 0.0;
        p.lsystem.cppn.p_add_link = 0.0;
        p.lsystem.cppn.p_remove_link = 0.0;
        p.lsystem.cppn.p_perturb_weights = 0.0;
        p.lsystem.cppn.p_change_activation = 0.0;
        assert_eq!(p.validate().unwrap_err().key(), "lsystem.cppn");
    }
}
