//! Random grammars: s segments of [mounting command, module symbol, moving command] per rule.

use super::grammar::{Grammar, MAX_RULE_LENGTH, ModuleSymbol, Mount, Move, Symbol};
use rand::{Rng, RngExt};

/// A random grammar: one s, uniform in `1..=max_segments`, for the whole genome; each rule is s
/// segments [mount, module symbol other than C, move], each part drawn uniformly in that order; the
/// rule for C starts with C. `max_segments` is clamped to [1, 333], the most a rule can hold.
pub fn random_grammar(max_segments: usize, rng: &mut impl Rng) -> Grammar {
    let s = rng.random_range(1..=max_segments.clamp(1, (MAX_RULE_LENGTH - 1) / 3));
    let mut rules: [Vec<Symbol>; 5] = Default::default();
    for m in ModuleSymbol::ALL {
        let rule = &mut rules[m.index()];
        if m == ModuleSymbol::Core {
            rule.push(Symbol::CORE);
        }
        for _ in 0..s {
            rule.push(Symbol::Mount(pick(rng, &Mount::ALL)));
            rule.push(Symbol::Module(pick(rng, &ModuleSymbol::ATTACHABLE)));
            rule.push(Symbol::Move(pick(rng, &Move::ALL)));
        }
    }
    // One leading C and at most 3 * s + 1 <= MAX_RULE_LENGTH symbols per rule: always valid.
    Grammar::new(rules).unwrap_or_else(|_| Grammar::minimal())
}

fn pick<T: Copy>(rng: &mut impl Rng, items: &[T]) -> T {
    items[rng.random_range(0..items.len())]
}
