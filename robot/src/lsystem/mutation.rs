//! Grammar mutation: with some probability, exactly one of delete / swap / add a symbol in one rule.

use super::grammar::{Grammar, MAX_RULE_LENGTH, ModuleSymbol, Mount, Move, Symbol};
use crate::tree::choose::chance;
use rand::{Rng, RngExt};

/// What a grammar mutation did.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum GrammarMutation {
    /// Removed the symbol at `position` of `rule`.
    Delete {
        /// The rule.
        rule: ModuleSymbol,
        /// Where the symbol was.
        position: usize,
    },
    /// Exchanged the symbols at two positions of `rule`.
    Swap {
        /// The rule.
        rule: ModuleSymbol,
        /// One position.
        a: usize,
        /// The other, different from `a`.
        b: usize,
    },
    /// Inserted `symbol` at `position` of `rule`.
    Add {
        /// The rule.
        rule: ModuleSymbol,
        /// Where the symbol now sits.
        position: usize,
        /// The new symbol.
        symbol: Symbol,
    },
}

/// A mutated copy of `grammar` and what changed (`None`: no mutation, or the chosen one could not apply).
///
/// With probability `p`, one operator (uniform among delete, swap, add) is applied to one rule (uniform
/// among the five). The leading C of C's rule is never deleted, moved or preceded. Delete removes a
/// uniform symbol from a rule that has more than one (so no rule is ever emptied); swap exchanges two
/// distinct uniform positions of a rule that has at least two movable symbols; add inserts at a uniform
/// gap (after the leading C in C's rule) a symbol drawn by uniform category (module symbol other than
/// C, mounting command, moving command) then uniformly within it, unless the rule is at
/// [`MAX_RULE_LENGTH`].
pub fn mutate(grammar: &Grammar, p: f64, rng: &mut impl Rng) -> (Grammar, Option<GrammarMutation>) {
    let mut g = grammar.clone();
    if !chance(rng, p) {
        return (g, None);
    }
    let op = rng.random_range(0..3);
    let rule = ModuleSymbol::ALL[rng.random_range(0..ModuleSymbol::ALL.len())];
    let mut symbols = g.rule(rule).to_vec();
    // The leading C of C's rule is fixed.
    let first = usize::from(rule == ModuleSymbol::Core);
    let done = match op {
        0 if symbols.len() > 1 && symbols.len() > first => {
            let position = rng.random_range(first..symbols.len());
            symbols.remove(position);
            Some(GrammarMutation::Delete { rule, position })
        }
        1 if symbols.len() >= first + 2 => {
            let a = rng.random_range(first..symbols.len());
            // A uniform position other than `a`.
            let mut b = rng.random_range(first..symbols.len() - 1);
            if b >= a {
                b += 1;
            }
            symbols.swap(a, b);
            Some(GrammarMutation::Swap { rule, a, b })
        }
        2 if symbols.len() < MAX_RULE_LENGTH => {
            let position = rng.random_range(first..=symbols.len());
            let symbol = random_symbol(rng);
            symbols.insert(position, symbol);
            Some(GrammarMutation::Add {
                rule,
                position,
                symbol,
            })
        }
        _ => None,
    };
    // Every change above keeps the rule valid; should one not, the grammar stays as it was.
    match done {
        Some(m) if g.set_rule(rule, symbols).is_ok() => (g, Some(m)),
        _ => (g, None),
    }
}

/// A symbol for insertion: a uniform category, then a uniform member; never C.
pub fn random_symbol(rng: &mut impl Rng) -> Symbol {
    match rng.random_range(0..3) {
        0 => Symbol::Module(ModuleSymbol::ATTACHABLE[rng.random_range(0..4)]),
        1 => Symbol::Mount(Mount::ALL[rng.random_range(0..3)]),
        _ => Symbol::Move(Move::ALL[rng.random_range(0..4)]),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lsystem::random::random_grammar;
    use crate::rng::{Purpose, stream};

    #[test]
    fn about_the_given_share_of_children_mutate_and_every_operator_occurs() {
        let mut counts = [0usize; 4];
        let n = 20_000;
        for id in 0..n {
            let mut rng = stream(3, Purpose::Mutation, 1, id);
            let g = random_grammar(3, &mut rng);
            let (child, what) = mutate(&g, 0.59, &mut rng);
            let k = match what {
                None => {
                    assert_eq!(child, g);
                    0
                }
                Some(GrammarMutation::Delete { rule, .. }) => {
                    assert_eq!(child.rule(rule).len() + 1, g.rule(rule).len());
                    1
                }
                Some(GrammarMutation::Swap { rule, a, b }) => {
                    assert_ne!(a, b);
                    assert_eq!(child.rule(rule)[a], g.rule(rule)[b]);
                    2
                }
                Some(GrammarMutation::Add {
                    rule,
                    position,
                    symbol,
                }) => {
                    assert_eq!(child.rule(rule)[position], symbol);
                    3
                }
            };
            counts[k] += 1;
            assert_eq!(child.rule(ModuleSymbol::Core)[0], Symbol::CORE);
        }
        // Random rules have at least three symbols, so every chosen operator applies.
        let mutated = (n as usize - counts[0]) as f64 / n as f64;
        assert!((mutated - 0.59).abs() < 0.015, "{counts:?}");
        for c in &counts[1..] {
            assert!(
                (*c as f64 / n as f64 - 0.59 / 3.0).abs() < 0.015,
                "{counts:?}"
            );
        }
    }

    #[test]
    fn the_core_rule_alone_is_never_shortened_or_reordered() {
        let g = Grammar::minimal();
        for id in 0..2000 {
            let mut rng = stream(4, Purpose::Mutation, 0, id);
            let (child, what) = mutate(&g, 1.0, &mut rng);
            assert!(child.rule(ModuleSymbol::Core).starts_with(&[Symbol::CORE]));
            match what {
                Some(GrammarMutation::Add { rule, position, .. }) => {
                    assert!(rule != ModuleSymbol::Core || position >= 1)
                }
                Some(other) => panic!("{other:?} on a grammar with nothing to delete or swap"),
                None => {}
            }
        }
    }
}
