//! L-system genomes: the grammar and the CPPN.

use super::ConvertError;
use crate::v1;
use robot::LSystemGenome;
use robot::cppn::{Activation, CppnError, CppnGenome, HiddenNode, Link};
use robot::lsystem::{Grammar, LSystemError, ModuleSymbol, Mount, Move, Symbol};

/// An L-system genome as a message.
pub fn lsystem_genome_to_proto(genome: &LSystemGenome) -> v1::LSystemGenome {
    v1::LSystemGenome {
        grammar: Some(grammar_to_proto(&genome.grammar)),
        cppn: Some(cppn_to_proto(&genome.cppn)),
    }
}

/// An L-system genome from a message: a valid grammar (one rule per module symbol, C's rule starting
/// with the only C) and a valid CPPN (acyclic, no dangling link, weights in bounds).
pub fn lsystem_genome_from_proto(
    genome: &v1::LSystemGenome,
) -> Result<LSystemGenome, ConvertError> {
    let grammar = genome
        .grammar
        .as_ref()
        .ok_or(ConvertError::Missing("lsystem.grammar"))?;
    let cppn = genome
        .cppn
        .as_ref()
        .ok_or(ConvertError::Missing("lsystem.cppn"))?;
    Ok(LSystemGenome {
        grammar: grammar_from_proto(grammar)?,
        cppn: cppn_from_proto(cppn).map_err(LSystemError::from)?,
    })
}

/// A grammar as a message, rules in the order C, B, BV, AJ1, AJ2.
pub fn grammar_to_proto(g: &Grammar) -> v1::Grammar {
    v1::Grammar {
        rules: g
            .rules()
            .map(|(m, rule)| v1::GrammarRule {
                symbol: symbol_to_proto(Symbol::Module(m)) as i32,
                body: rule.iter().map(|s| symbol_to_proto(*s) as i32).collect(),
            })
            .collect(),
    }
}

/// A grammar from a message; each problem is an [`LSystemError`] naming the rule and symbol.
pub fn grammar_from_proto(g: &v1::Grammar) -> Result<Grammar, LSystemError> {
    let mut rules = Vec::with_capacity(g.rules.len());
    for r in &g.rules {
        let lhs = symbol_from_proto(r.symbol).ok_or_else(|| LSystemError::UnknownSymbol {
            rule: "(left-hand side)".into(),
            position: 0,
            symbol: format!("enum value {}", r.symbol),
        })?;
        let Symbol::Module(m) = lhs else {
            return Err(LSystemError::RuleForNonModule {
                symbol: lhs.name().to_string(),
            });
        };
        let body = r
            .body
            .iter()
            .enumerate()
            .map(|(position, &raw)| {
                symbol_from_proto(raw).ok_or_else(|| LSystemError::UnknownSymbol {
                    rule: m.name().to_string(),
                    position,
                    symbol: format!("enum value {raw}"),
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        rules.push((m, body));
    }
    Grammar::from_rules(rules)
}

/// A CPPN genome as a message.
pub fn cppn_to_proto(g: &CppnGenome) -> v1::CppnGenome {
    v1::CppnGenome {
        nodes: g
            .hidden()
            .iter()
            .map(|n| v1::CppnNode {
                id: n.id,
                activation: activation_to_proto(n.activation) as i32,
            })
            .collect(),
        links: g
            .links()
            .iter()
            .map(|l| v1::CppnLink {
                innovation: l.innovation,
                from: l.from,
                to: l.to,
                weight: l.weight,
            })
            .collect(),
    }
}

/// A CPPN genome from a message, checked by [`CppnGenome::new`].
pub fn cppn_from_proto(g: &v1::CppnGenome) -> Result<CppnGenome, CppnError> {
    let hidden = g
        .nodes
        .iter()
        .map(|n| {
            activation_from_proto(n.activation)
                .map(|activation| HiddenNode {
                    id: n.id,
                    activation,
                })
                .ok_or_else(|| CppnError::UnknownActivation {
                    node: n.id,
                    name: format!("enum value {}", n.activation),
                })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let links = g
        .links
        .iter()
        .map(|l| Link {
            innovation: l.innovation,
            from: l.from,
            to: l.to,
            weight: l.weight,
        })
        .collect();
    CppnGenome::new(hidden, links)
}

fn symbol_to_proto(s: Symbol) -> v1::GrammarSymbol {
    use v1::GrammarSymbol as P;
    match s {
        Symbol::Module(ModuleSymbol::Core) => P::Core,
        Symbol::Module(ModuleSymbol::Brick) => P::Brick,
        Symbol::Module(ModuleSymbol::BrickVertical) => P::BrickVertical,
        Symbol::Module(ModuleSymbol::JointHorizontal) => P::JointHorizontal,
        Symbol::Module(ModuleSymbol::JointVertical) => P::JointVertical,
        Symbol::Mount(Mount::Left) => P::AddLeft,
        Symbol::Mount(Mount::Front) => P::AddFront,
        Symbol::Mount(Mount::Right) => P::AddRight,
        Symbol::Move(Move::Back) => P::MoveBack,
        Symbol::Move(Move::Right) => P::MoveRight,
        Symbol::Move(Move::Front) => P::MoveFront,
        Symbol::Move(Move::Left) => P::MoveLeft,
    }
}

/// The symbol for a raw enum value; `None` for UNSPECIFIED or a value this version does not know.
fn symbol_from_proto(raw: i32) -> Option<Symbol> {
    use v1::GrammarSymbol as P;
    Some(match P::try_from(raw).ok()? {
        P::Unspecified => return None,
        P::Core => Symbol::Module(ModuleSymbol::Core),
        P::Brick => Symbol::Module(ModuleSymbol::Brick),
        P::BrickVertical => Symbol::Module(ModuleSymbol::BrickVertical),
        P::JointHorizontal => Symbol::Module(ModuleSymbol::JointHorizontal),
        P::JointVertical => Symbol::Module(ModuleSymbol::JointVertical),
        P::AddLeft => Symbol::Mount(Mount::Left),
        P::AddFront => Symbol::Mount(Mount::Front),
        P::AddRight => Symbol::Mount(Mount::Right),
        P::MoveBack => Symbol::Move(Move::Back),
        P::MoveRight => Symbol::Move(Move::Right),
        P::MoveFront => Symbol::Move(Move::Front),
        P::MoveLeft => Symbol::Move(Move::Left),
    })
}

fn activation_to_proto(a: Activation) -> v1::CppnActivation {
    use v1::CppnActivation as P;
    match a {
        Activation::Tanh => P::Tanh,
        Activation::SignedStep => P::SignedStep,
        Activation::Gaussian => P::Gaussian,
        Activation::Sine => P::Sine,
        Activation::Linear => P::Linear,
    }
}

fn activation_from_proto(raw: i32) -> Option<Activation> {
    use v1::CppnActivation as P;
    Some(match P::try_from(raw).ok()? {
        P::Unspecified => return None,
        P::Tanh => Activation::Tanh,
        P::SignedStep => Activation::SignedStep,
        P::Gaussian => Activation::Gaussian,
        P::Sine => Activation::Sine,
        P::Linear => Activation::Linear,
    })
}
