//! Modular robot bodies on an integer grid, genetic encodings (tree, L-system, hybrid) and their variation
//! operators, and morphological traits. [`encoding`] is where an encoding is defined as a whole.
//!
//! `robot` knows nothing of gRPC, SQL or physics: it turns genotypes into bodies and brains and measures bodies.

pub mod body;
pub mod brain;
pub mod cppn;
pub mod encoding;
pub mod genotype;
pub mod grid;
pub mod hybrid;
pub mod lsystem;
pub mod rng;
pub mod shares;
pub mod traits;
pub mod tree;

pub use body::{Body, BodyError, BodyTree, ModuleKind, Node};
pub use brain::{Brain, Phenotype};
pub use cppn::{CppnError, CppnGenome, CppnParams, InnovationRegistry};
pub use encoding::{Encoding, EncodingError, EncodingKind, EncodingParams, ParamsError};
pub use genotype::{
    DecodeError, DecodeSettings, DecodeSettingsError, Genotype, NeighbourRule, WeightMapping,
};
pub use grid::{Cell, Frame, Rotation, Slot};
pub use hybrid::{HybridError, HybridGenome, HybridParams};
pub use lsystem::{Grammar, LSystemError, LSystemGenome, LSystemParams};
pub use shares::{Bred, Shares};
pub use traits::Morphology;
pub use tree::{TreeError, TreeGenome, TreeParams};
