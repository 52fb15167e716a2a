//! The L-system alphabet (module symbols, mounting and moving commands) and grammars with one
//! replacement rule per module symbol, always valid once built.

use super::error::LSystemError;
use crate::body::ModuleKind;
use crate::grid::Slot;
use std::fmt;

/// The most symbols one rule may hold. Random rules have at most 10 and mutation adds one symbol at a
/// time, so evolution stays far below it; it bounds what a genotype from a file or the wire can ask for.
pub const MAX_RULE_LENGTH: usize = 1000;

/// A module symbol: both a terminal (a module to attach) and a non-terminal (it has a rule).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ModuleSymbol {
    /// C: the core; the axiom, and the first symbol of its own rule.
    Core,
    /// B: a brick attached level.
    Brick,
    /// BV: a brick attached rotated (vertical).
    BrickVertical,
    /// AJ1: a joint attached level (it bends up and down).
    JointHorizontal,
    /// AJ2: a joint attached rotated (vertical; it swings sideways).
    JointVertical,
}

impl ModuleSymbol {
    /// Every module symbol, in the order rules are listed.
    pub const ALL: [ModuleSymbol; 5] = [
        ModuleSymbol::Core,
        ModuleSymbol::Brick,
        ModuleSymbol::BrickVertical,
        ModuleSymbol::JointHorizontal,
        ModuleSymbol::JointVertical,
    ];

    /// The module symbols that may appear in a rule's segments (every one but the core).
    pub const ATTACHABLE: [ModuleSymbol; 4] = [
        ModuleSymbol::Brick,
        ModuleSymbol::BrickVertical,
        ModuleSymbol::JointHorizontal,
        ModuleSymbol::JointVertical,
    ];

    /// The symbol as written in genome files: C, B, BV, AJ1, AJ2.
    pub const fn name(self) -> &'static str {
        match self {
            ModuleSymbol::Core => "C",
            ModuleSymbol::Brick => "B",
            ModuleSymbol::BrickVertical => "BV",
            ModuleSymbol::JointHorizontal => "AJ1",
            ModuleSymbol::JointVertical => "AJ2",
        }
    }

    /// Index into per-rule arrays.
    pub const fn index(self) -> usize {
        match self {
            ModuleSymbol::Core => 0,
            ModuleSymbol::Brick => 1,
            ModuleSymbol::BrickVertical => 2,
            ModuleSymbol::JointHorizontal => 3,
            ModuleSymbol::JointVertical => 4,
        }
    }

    /// The module this symbol attaches.
    pub const fn kind(self) -> ModuleKind {
        match self {
            ModuleSymbol::Core => ModuleKind::Core,
            ModuleSymbol::Brick | ModuleSymbol::BrickVertical => ModuleKind::Brick,
            ModuleSymbol::JointHorizontal | ModuleSymbol::JointVertical => ModuleKind::Joint,
        }
    }

    /// Whether the symbol is attached rotated a quarter turn (BV and AJ2); see `develop::rotation`.
    pub const fn is_vertical(self) -> bool {
        matches!(
            self,
            ModuleSymbol::BrickVertical | ModuleSymbol::JointVertical
        )
    }
}

/// A mounting command: where the next module symbol goes, relative to the module under the cursor.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Mount {
    /// add_left.
    Left,
    /// add_front.
    Front,
    /// add_right.
    Right,
}

impl Mount {
    /// Every mounting command.
    pub const ALL: [Mount; 3] = [Mount::Left, Mount::Front, Mount::Right];

    /// The slot of the cursor's module the command mounts on.
    pub const fn slot(self) -> Slot {
        match self {
            Mount::Left => Slot::Left,
            Mount::Front => Slot::Front,
            Mount::Right => Slot::Right,
        }
    }
}

/// A moving command: where the cursor goes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Move {
    /// move_back: to the parent of the cursor's module.
    Back,
    /// move_right: into the child in the right slot.
    Right,
    /// move_front: into the child in the front slot.
    Front,
    /// move_left: into the child in the left slot.
    Left,
}

impl Move {
    /// Every moving command.
    pub const ALL: [Move; 4] = [Move::Back, Move::Right, Move::Front, Move::Left];
}

/// One symbol of the alphabet.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Symbol {
    /// A module symbol.
    Module(ModuleSymbol),
    /// A mounting command.
    Mount(Mount),
    /// A moving command.
    Move(Move),
}

impl Symbol {
    /// The whole alphabet: module symbols, then mounting, then moving commands.
    pub const ALL: [Symbol; 12] = [
        Symbol::Module(ModuleSymbol::Core),
        Symbol::Module(ModuleSymbol::Brick),
        Symbol::Module(ModuleSymbol::BrickVertical),
        Symbol::Module(ModuleSymbol::JointHorizontal),
        Symbol::Module(ModuleSymbol::JointVertical),
        Symbol::Mount(Mount::Left),
        Symbol::Mount(Mount::Front),
        Symbol::Mount(Mount::Right),
        Symbol::Move(Move::Back),
        Symbol::Move(Move::Right),
        Symbol::Move(Move::Front),
        Symbol::Move(Move::Left),
    ];

    /// The core symbol, C.
    pub const CORE: Symbol = Symbol::Module(ModuleSymbol::Core);

    /// The symbol as written in genome files (`C`, `add_left`, `move_back`, ...).
    pub const fn name(self) -> &'static str {
        match self {
            Symbol::Module(m) => m.name(),
            Symbol::Mount(Mount::Left) => "add_left",
            Symbol::Mount(Mount::Front) => "add_front",
            Symbol::Mount(Mount::Right) => "add_right",
            Symbol::Move(Move::Back) => "move_back",
            Symbol::Move(Move::Right) => "move_right",
            Symbol::Move(Move::Front) => "move_front",
            Symbol::Move(Move::Left) => "move_left",
        }
    }

    /// The symbol for a genome-file name.
    pub fn from_name(name: &str) -> Option<Symbol> {
        Symbol::ALL.into_iter().find(|s| s.name() == name)
    }

    /// The module symbol, if this is one.
    pub const fn module(self) -> Option<ModuleSymbol> {
        match self {
            Symbol::Module(m) => Some(m),
            _ => None,
        }
    }
}

impl fmt::Display for Symbol {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl fmt::Display for ModuleSymbol {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A grammar: one replacement rule per module symbol, with the axiom C.
///
/// Always valid: the rule for C starts with C, C appears nowhere else, and no rule is longer than
/// [`MAX_RULE_LENGTH`]. Those rules keep exactly one C in every sentence, at its start, so the core is
/// never replaced away nor duplicated. Other rules may be empty (their symbol then vanishes).
#[derive(Debug, Clone, PartialEq, Eq, Hash)]
pub struct Grammar {
    rules: [Vec<Symbol>; 5],
}

impl Grammar {
    /// A grammar from its rules, indexed by [`ModuleSymbol::index`]; checked.
    pub fn new(rules: [Vec<Symbol>; 5]) -> Result<Grammar, LSystemError> {
        let g = Grammar { rules };
        g.check()?;
        Ok(g)
    }

    /// The grammar whose body is the core alone: C -> C, every other rule empty.
    pub fn minimal() -> Grammar {
        let mut rules: [Vec<Symbol>; 5] = Default::default();
        rules[ModuleSymbol::Core.index()].push(Symbol::CORE);
        Grammar { rules }
    }

    /// A grammar from (symbol, rule) pairs in any order: each module symbol needs exactly one rule.
    pub fn from_rules(
        pairs: impl IntoIterator<Item = (ModuleSymbol, Vec<Symbol>)>,
    ) -> Result<Grammar, LSystemError> {
        let mut rules: [Option<Vec<Symbol>>; 5] = Default::default();
        for (symbol, rule) in pairs {
            let slot = &mut rules[symbol.index()];
            if slot.is_some() {
                return Err(LSystemError::DuplicateRule { symbol });
            }
            *slot = Some(rule);
        }
        let mut out: [Vec<Symbol>; 5] = Default::default();
        for m in ModuleSymbol::ALL {
            out[m.index()] = rules[m.index()]
                .take()
                .ok_or(LSystemError::MissingRule { symbol: m })?;
        }
        Grammar::new(out)
    }

    /// The rule of `symbol`.
    pub fn rule(&self, symbol: ModuleSymbol) -> &[Symbol] {
        &self.rules[symbol.index()]
    }

    /// Every rule with its symbol, in [`ModuleSymbol::ALL`] order.
    pub fn rules(&self) -> impl Iterator<Item = (ModuleSymbol, &[Symbol])> {
        ModuleSymbol::ALL
            .into_iter()
            .map(|m| (m, self.rules[m.index()].as_slice()))
    }

    /// Total number of symbols over all rules.
    pub fn len(&self) -> usize {
        self.rules.iter().map(Vec::len).sum()
    }

    /// Whether every rule is empty (never: the rule for C holds at least C).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Replaces one rule by `rule`, checked like a whole grammar; on error the grammar is unchanged.
    pub fn set_rule(
        &mut self,
        symbol: ModuleSymbol,
        rule: Vec<Symbol>,
    ) -> Result<(), LSystemError> {
        check_rule(symbol, &rule)?;
        self.rules[symbol.index()] = rule;
        Ok(())
    }

    fn check(&self) -> Result<(), LSystemError> {
        self.rules().try_for_each(|(m, r)| check_rule(m, r))
    }
}

/// The rules every rule obeys; see [`Grammar`].
fn check_rule(symbol: ModuleSymbol, rule: &[Symbol]) -> Result<(), LSystemError> {
    if rule.len() > MAX_RULE_LENGTH {
        return Err(LSystemError::RuleTooLong {
            symbol,
            length: rule.len(),
            max: MAX_RULE_LENGTH,
        });
    }
    let start = if symbol == ModuleSymbol::Core {
        match rule.first() {
            None => return Err(LSystemError::EmptyCoreRule),
            Some(&Symbol::CORE) => 1,
            Some(&found) => return Err(LSystemError::CoreRuleStart { found }),
        }
    } else {
        0
    };
    match rule[start..].iter().position(|s| *s == Symbol::CORE) {
        Some(p) => Err(LSystemError::MisplacedCore {
            rule: symbol,
            position: start + p,
        }),
        None => Ok(()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn b() -> Symbol {
        Symbol::Module(ModuleSymbol::Brick)
    }

    fn rules(core: Vec<Symbol>) -> [Vec<Symbol>; 5] {
        [core, vec![b()], vec![], vec![], vec![]]
    }

    #[test]
    fn names_round_trip_and_are_distinct() {
        for s in Symbol::ALL {
            assert_eq!(Symbol::from_name(s.name()), Some(s));
        }
        assert_eq!(Symbol::from_name("X"), None);
        let mut names: Vec<_> = Symbol::ALL.iter().map(|s| s.name()).collect();
        names.sort_unstable();
        names.dedup();
        assert_eq!(names.len(), 12);
        for m in ModuleSymbol::ALL {
            assert_eq!(ModuleSymbol::ALL[m.index()], m);
        }
    }

    #[test]
    fn the_core_rule_must_start_with_the_only_core() {
        assert!(Grammar::new(rules(vec![Symbol::CORE, b()])).is_ok());
        assert_eq!(
            Grammar::new(rules(vec![])),
            Err(LSystemError::EmptyCoreRule)
        );
        assert_eq!(
            Grammar::new(rules(vec![b(), Symbol::CORE])),
            Err(LSystemError::CoreRuleStart { found: b() })
        );
        assert_eq!(
            Grammar::new(rules(vec![Symbol::CORE, b(), Symbol::CORE])),
            Err(LSystemError::MisplacedCore {
                rule: ModuleSymbol::Core,
                position: 2
            })
        );
        let mut r = rules(vec![Symbol::CORE]);
        r[ModuleSymbol::JointVertical.index()] = vec![b(), Symbol::CORE];
        assert_eq!(
            Grammar::new(r),
            Err(LSystemError::MisplacedCore {
                rule: ModuleSymbol::JointVertical,
                position: 1
            })
        );
        let mut long = rules(vec![Symbol::CORE]);
        long[1] = vec![b(); MAX_RULE_LENGTH + 1];
        assert!(matches!(
            Grammar::new(long),
            Err(LSystemError::RuleTooLong { length, .. }) if length == MAX_RULE_LENGTH + 1
        ));
    }

    #[test]
    fn from_rules_needs_each_rule_once() {
        let all = |skip: usize| {
            ModuleSymbol::ALL
                .into_iter()
                .enumerate()
                .filter(move |(i, _)| *i != skip)
                .map(|(_, m)| {
                    let rule = if m == ModuleSymbol::Core {
                        vec![Symbol::CORE]
                    } else {
                        vec![]
                    };
                    (m, rule)
                })
        };
        assert!(Grammar::from_rules(all(99)).is_ok());
        assert_eq!(
            Grammar::from_rules(all(2)),
            Err(LSystemError::MissingRule {
                symbol: ModuleSymbol::BrickVertical
            })
        );
        let twice = all(99).chain([(ModuleSymbol::Brick, vec![])]);
        assert_eq!(
            Grammar::from_rules(twice),
            Err(LSystemError::DuplicateRule {
                symbol: ModuleSymbol::Brick
            })
        );
    }

    #[test]
    fn set_rule_keeps_the_grammar_valid() {
        let mut g = Grammar::new(rules(vec![Symbol::CORE])).unwrap();
        assert!(g.set_rule(ModuleSymbol::Core, vec![b()]).is_err());
        assert_eq!(g.rule(ModuleSymbol::Core), &[Symbol::CORE]);
        g.set_rule(ModuleSymbol::Brick, vec![b(), b()]).unwrap();
        assert_eq!(g.rule(ModuleSymbol::Brick).len(), 2);
        assert_eq!(g.len(), 3);
    }
}
