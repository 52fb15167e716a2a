//! A genotype of any encoding, and what every encoding offers: decoding into a phenotype.

use crate::brain::Phenotype;
use crate::tree::{TreeError, TreeGenome};

/// A genotype of one of heredity's encodings.
#[derive(Debug, Clone, PartialEq)]
pub enum Genotype {
    /// The direct tree encoding.
    Tree(TreeGenome),
}

impl Genotype {
    /// The robot this genotype grows into, with bodies capped at `max_modules`.
    pub fn decode(&self, max_modules: usize) -> Result<Phenotype, TreeError> {
        match self {
            Genotype::Tree(g) => g.decode(max_modules),
        }
    }

    /// The genotype as JSON, for people and other tools (the tree encoding writes its module tree with genes).
    pub fn to_json(&self) -> String {
        match self {
            Genotype::Tree(g) => g.to_json(),
        }
    }

    /// Name of the encoding.
    pub fn encoding(&self) -> &'static str {
        match self {
            Genotype::Tree(_) => "tree",
        }
    }
}
