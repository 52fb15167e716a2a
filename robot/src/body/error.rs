//! Why a body is not valid.

use super::tree::ModuleKind;
use crate::grid::Cell;
use thiserror::Error;

/// A body that cannot be built, read or written; every variant names the offending module or value.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum BodyError {
    /// The body file is not well-formed JSON, or has the wrong shape.
    #[error("body JSON is malformed: {0}")]
    Json(String),
    /// A `module` value other than core, brick or joint.
    #[error("unknown module kind {kind:?} at {path} (expected core, brick or joint)")]
    UnknownModule {
        /// The kind as written.
        kind: String,
        /// Where it was found.
        path: String,
    },
    /// A child slot the parent module does not have.
    #[error(
        "{kind} at {path} has no slot {slot:?} (a core has front/left/right/back, a brick front/left/right, a joint front)"
    )]
    NoSuchSlot {
        /// The parent's kind.
        kind: ModuleKind,
        /// The slot as written.
        slot: String,
        /// The parent's path.
        path: String,
    },
    /// A rotation other than 0, 90, 180 or 270 degrees.
    #[error("rotation {value} at {path} is not one of 0, 90, 180, 270")]
    BadRotation {
        /// The value as written.
        value: String,
        /// Where it was found.
        path: String,
    },
    /// A non-core module without a rotation, or a core with one.
    #[error("{problem} at {path}")]
    RotationField {
        /// What is wrong.
        problem: &'static str,
        /// Where.
        path: String,
    },
    /// The root is not the core.
    #[error("the root module must be the core, found {found}")]
    RootNotCore {
        /// What the root was.
        found: ModuleKind,
    },
    /// A second core below the root.
    #[error("a body has exactly one core, found another at {path}")]
    NestedCore {
        /// Where the extra core sits.
        path: String,
    },
    /// A joint attached to a joint, which the paper forbids in both encodings (unless a setting allows it).
    #[error(
        "joint at {path} hangs on a joint: a joint may not carry a joint (decode.allow_joint_on_joint is off)"
    )]
    JointOnJoint {
        /// Where the child joint sits.
        path: String,
    },
    /// Two modules in one cell.
    #[error("modules at {first} and {second} both occupy cell {cell}")]
    Collision {
        /// The shared cell.
        cell: Cell,
        /// The module placed first.
        first: String,
        /// The module that ran into it.
        second: String,
    },
    /// More modules than the limit.
    #[error("body has {count} modules, more than the limit of {max}")]
    TooManyModules {
        /// Modules in the body.
        count: usize,
        /// The limit.
        max: usize,
    },
}
