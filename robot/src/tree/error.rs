//! Why a tree genome cannot be read or decoded.

use crate::body::{BodyError, ModuleKind};
use thiserror::Error;

/// A tree genome that is not valid; every variant names the offending module or value.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum TreeError {
    /// The module tree itself is not a valid body (shape, collision, size, body-file syntax).
    #[error(transparent)]
    Body(#[from] BodyError),
    /// A joint without oscillator genes.
    #[error("joint at {path} has no oscillator genes")]
    MissingOscillator {
        /// Where the joint sits.
        path: String,
    },
    /// A core or brick carrying oscillator genes.
    #[error("{kind} at {path} carries oscillator genes, but only joints do")]
    UnexpectedOscillator {
        /// The module's kind.
        kind: ModuleKind,
        /// Where it sits.
        path: String,
    },
    /// An oscillator gene that is not finite or outside its range.
    #[error("oscillator {gene} of the joint at {path} is {value}, outside {range}")]
    BadGene {
        /// period, phase or amplitude.
        gene: &'static str,
        /// The value found.
        value: f64,
        /// The allowed range, as text.
        range: &'static str,
        /// Where the joint sits.
        path: String,
    },
    /// An `oscillator` entry in a genome file with the wrong shape.
    #[error("oscillator of the module at {path} is malformed: {problem}")]
    MalformedOscillator {
        /// What is wrong.
        problem: String,
        /// Where the module sits.
        path: String,
    },
    /// A number of oscillators that does not match the number of joints.
    #[error("the body has {joints} joints but {given} oscillators were given")]
    OscillatorCount {
        /// Joints in the body.
        joints: usize,
        /// Oscillators supplied.
        given: usize,
    },
}
