//! Grammar crossover: each rule of the child is the rule of one parent, chosen by a fair coin.

use super::grammar::{Grammar, ModuleSymbol};
use crate::shares::Shares;
use crate::tree::choose::chance;
use rand::Rng;

/// A child grammar whose rule for each module symbol (in [`ModuleSymbol::ALL`] order, one draw each)
/// is copied from `a` or `b` with probability 1/2, and `a`'s share of it: of the symbols of the child's
/// rules, the fraction in rules copied from `a`. Valid, since every rule of a valid grammar is valid on its
/// own.
pub fn crossover(a: &Grammar, b: &Grammar, rng: &mut impl Rng) -> (Grammar, f64) {
    let mut child = a.clone();
    let mut from_a = 0usize;
    for m in ModuleSymbol::ALL {
        // A rule of a valid grammar passes the same checks in any other grammar.
        if chance(rng, 0.5) && child.set_rule(m, b.rule(m).to_vec()).is_ok() {
            continue;
        }
        from_a += a.rule(m).len();
    }
    let share = Shares::fraction(from_a as f64, child.len() as f64);
    (child, share)
}
