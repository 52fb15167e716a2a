//! The one place where domain types (`robot`, `sim`) and `heredity.v1` messages meet.
//!
//! Domain to proto is infallible. Proto to domain is fallible: a message from the wire may be anything, so
//! every field is checked and each [`ConvertError`] names the problem and, for modules, the path of the
//! module (`core.back.front`). Zero values are invalid, never defaults: proto3 cannot tell a zero from a
//! missing field, and a zero duration or step is never what a sender meant.

mod error;
mod evaluation;
mod hybrid;
mod lsystem;
mod settings;
mod tree;

pub use error::ConvertError;
pub use evaluation::{
    EvaluateJob, Outcome, evaluate_request, evaluate_response, job_from_proto, outcome_from_proto,
    pose_from_proto, pose_to_proto, traits_from_proto, traits_to_proto,
};
pub use hybrid::{hybrid_genome_from_proto, hybrid_genome_to_proto};
pub use lsystem::{
    cppn_from_proto, cppn_to_proto, grammar_from_proto, grammar_to_proto,
    lsystem_genome_from_proto, lsystem_genome_to_proto,
};
pub use settings::{
    MAX_DECODE_MODULES, decode_settings_from_proto, decode_settings_to_proto,
    sim_settings_from_proto, sim_settings_to_proto,
};
pub use tree::{
    body_from_proto, body_to_proto, genotype_from_proto, genotype_to_proto, tree_genome_from_proto,
    tree_genome_to_proto,
};
