//! The body model: module trees, their placement on the grid, and the body file format.

mod error;
mod json;
mod placed;
mod tree;

pub use error::BodyError;
pub use json::{from_json, from_value, read_tree, to_json, to_value, write_tree};
pub use placed::{Body, MAX_MODULES, PlacedModule};
pub use tree::{BodyTree, ModuleKind, Node, path_name};
