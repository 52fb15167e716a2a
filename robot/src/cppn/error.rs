//! Why a CPPN genome or an innovation registry is not valid.

use thiserror::Error;

/// A CPPN genome that is not a valid feed-forward network; every variant names the node or link.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum CppnError {
    /// A link from or to a node the genome does not have.
    #[error("link {innovation} ({from} -> {to}) is dangling: node {missing} does not exist")]
    DanglingLink {
        /// The link's innovation number.
        innovation: u64,
        /// Its source.
        from: u64,
        /// Its target.
        to: u64,
        /// The endpoint that is missing.
        missing: u64,
    },
    /// A link into an input or the bias.
    #[error("link {innovation} ends in node {to}, an input or the bias, which take no links")]
    LinkIntoInput {
        /// The link's innovation number.
        innovation: u64,
        /// Its target.
        to: u64,
    },
    /// A link out of the output node.
    #[error("link {innovation} leaves the output node {from}, which feeds nothing")]
    LinkFromOutput {
        /// The link's innovation number.
        innovation: u64,
        /// Its source.
        from: u64,
    },
    /// Links that form a cycle.
    #[error("links form a cycle through nodes {}", fmt_cycle(.nodes))]
    Cycle {
        /// The nodes of one cycle, in link order (the first repeated at the end when printed).
        nodes: Vec<u64>,
    },
    /// Two links with one innovation number.
    #[error("two links have innovation number {innovation}")]
    DuplicateInnovation {
        /// The repeated number.
        innovation: u64,
    },
    /// Two links between the same pair of nodes.
    #[error("two links join node {from} to node {to}")]
    DuplicateLink {
        /// The source.
        from: u64,
        /// The target.
        to: u64,
    },
    /// Two hidden nodes with one id.
    #[error("two hidden nodes have id {id}")]
    DuplicateNode {
        /// The repeated id.
        id: u64,
    },
    /// A hidden node with the id of an input, the bias or the output.
    #[error("hidden node id {id} is reserved: ids 0-7 are inputs, 8 the bias, 9 the output")]
    ReservedNode {
        /// The id.
        id: u64,
    },
    /// A weight that is not finite or beyond the bound.
    #[error("link {innovation} has weight {weight}, outside [-{max}, {max}]")]
    BadWeight {
        /// The link's innovation number.
        innovation: u64,
        /// The weight.
        weight: f64,
        /// The bound.
        max: f64,
    },
    /// An activation name or value this version does not know.
    #[error(
        "hidden node {node} has unknown activation {name} (expected tanh, signed_step, gaussian, sine, linear)"
    )]
    UnknownActivation {
        /// The node id.
        node: u64,
        /// The activation as written.
        name: String,
    },
    /// More nodes or links than a genome may have.
    #[error("the genome has {count} {what}, more than the limit of {max}")]
    TooLarge {
        /// "hidden nodes" or "links".
        what: &'static str,
        /// How many.
        count: usize,
        /// The limit.
        max: usize,
    },
    /// The genome file is not well-formed JSON or has the wrong shape.
    #[error("CPPN JSON is malformed: {0}")]
    Json(String),
    /// An innovation registry state that cannot be restored.
    #[error("innovation registry state is invalid: {0}")]
    Registry(String),
}

fn fmt_cycle(nodes: &[u64]) -> String {
    let mut s: Vec<String> = nodes.iter().map(u64::to_string).collect();
    if let Some(first) = nodes.first() {
        s.push(first.to_string());
    }
    s.join(" -> ")
}
