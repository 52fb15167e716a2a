//! Why an L-system genome cannot be read or decoded.

use super::grammar::{ModuleSymbol, Symbol};
use crate::body::BodyError;
use crate::cppn::CppnError;
use thiserror::Error;

/// An L-system genome that is not valid; every variant names the rule, symbol or gene at fault.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum LSystemError {
    /// A symbol outside the alphabet (C, B, BV, AJ1, AJ2, add_*, move_*).
    #[error("rule {rule}: symbol {position} is {symbol}, which is not in the alphabet")]
    UnknownSymbol {
        /// The rule it was found in, as written.
        rule: String,
        /// Its position in the rule.
        position: usize,
        /// The symbol as written (a name, or the raw enum value of a message).
        symbol: String,
    },
    /// A rule whose left-hand side is not a module symbol.
    #[error("a rule for {symbol}: only module symbols (C, B, BV, AJ1, AJ2) have rules")]
    RuleForNonModule {
        /// The left-hand side as written.
        symbol: String,
    },
    /// A module symbol without a rule.
    #[error("the grammar has no rule for {symbol}: every module symbol needs one")]
    MissingRule {
        /// The symbol.
        symbol: ModuleSymbol,
    },
    /// Two rules for one module symbol.
    #[error("the grammar has two rules for {symbol}")]
    DuplicateRule {
        /// The symbol.
        symbol: ModuleSymbol,
    },
    /// The rule of the axiom C is empty.
    #[error("the rule for the axiom C is empty: it must start with C")]
    EmptyCoreRule,
    /// The rule of C starts with something else.
    #[error("the rule for the axiom C starts with {found}: it must start with C")]
    CoreRuleStart {
        /// The first symbol found.
        found: Symbol,
    },
    /// A C anywhere but at the start of its own rule.
    #[error("rule {rule}: symbol {position} is C, but C may only start its own rule")]
    MisplacedCore {
        /// The rule.
        rule: ModuleSymbol,
        /// Position of the extra C.
        position: usize,
    },
    /// A rule longer than the limit.
    #[error("rule {symbol} has {length} symbols, more than the limit of {max}")]
    RuleTooLong {
        /// The rule.
        symbol: ModuleSymbol,
        /// Its length.
        length: usize,
        /// The limit.
        max: usize,
    },
    /// The CPPN genome is not valid.
    #[error("cppn: {0}")]
    Cppn(#[from] CppnError),
    /// The genome file is not well-formed JSON or has the wrong shape.
    #[error("L-system genome JSON is malformed: {0}")]
    Json(String),
    /// The developed body failed to lay out (development never produces one; kept so nothing panics).
    #[error("developed body is invalid: {0}")]
    Body(#[from] BodyError),
}
