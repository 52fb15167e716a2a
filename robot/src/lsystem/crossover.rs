//! Grammar crossover: each rule of the child is the rule of one parent, chosen by a fair coin.

use super::grammar::{Grammar, ModuleSymbol};
use crate::tree::choose::chance;
use rand::Rng;

/// A child grammar whose rule for each module symbol (in [`ModuleSymbol::ALL`] order, one draw each)
/// is copied from `a` or `b` with probability 1/2. Valid, since every rule of a valid grammar is valid
/// on its own.
pub fn crossover(a: &Grammar, b: &Grammar, rng: &mut impl Rng) -> Grammar {
    let mut child = a.clone();
    for m in ModuleSymbol::ALL {
        if chance(rng, 0.5) {
            // A rule of a valid grammar passes the same checks in any other grammar.
            let _ = child.set_rule(m, b.rule(m).to_vec());
        }
    }
    child
}
