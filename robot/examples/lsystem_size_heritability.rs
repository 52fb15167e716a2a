//! Why the L-system encoding passes body size on so faithfully: the regression slope of child size
//! (number of modules) on midparent size, for one generation bred from a random generation 0, under
//! our operators and reading rules and with one of the original code's rules switched in at a time.
//!
//! `cargo run --release -p robot --example lsystem_size_heritability -- [--parents 2000] [--children 20000] [--seed 1]`
//!
//! Generation 0 is `LSystemGenome::random`'s grammar with the paper's `LSystemParams` (streams: genesis,
//! generation 0). Parents are paired at random (two distinct genomes, uniformly): size is read off the
//! genotype, so the operators and the development alone decide how it is inherited (the tree
//! encoding's `size_heritability` example shows that tournaments on a size-blind fitness leave the slope
//! where it is). A child is bred as `LSystemEncoding::breed` breeds it: rule crossover of A and B, then
//! grammar mutation, from their own streams. Every variant uses the same parents, streams and grammars;
//! a reading rule changes how every grammar, the parents' too, develops. Slopes are ordinary least
//! squares with the analytic standard error (children sharing a parent are treated as independent).

mod common;

use clap::Parser;
use common::{Bred, breed_random_pairs, mean, ols, sd};
use rand::RngExt;
use robot::LSystemParams;
use robot::lsystem::operators::{crossover_grammar, mutate_grammar, random_grammar};
use robot::lsystem::{
    Grammar, JointRule, MAX_RULE_LENGTH, MAX_SENTENCE_LENGTH, ModuleSymbol, Mount, MountRule, Move,
    REWRITE_PASSES, ReadRules, Reader, Symbol, read_with, rewrite,
};
use robot::rng::{Purpose, StreamRng, stream};

/// Slope of child size on midparent size for the L-system encoding, per operator and reading rule.
#[derive(Parser)]
struct Args {
    /// Genomes in generation 0.
    #[arg(long, default_value_t = 2000)]
    parents: u64,
    /// Children bred (each from its own random pair).
    #[arg(long, default_value_t = 20_000)]
    children: u64,
    /// Experiment seed.
    #[arg(long, default_value_t = 1)]
    seed: u64,
}

/// One breeding and development setup.
struct Variant {
    name: &'static str,
    crossover: bool,
    mutation: bool,
    rules: ReadRules,
    max_modules: usize,
}

impl Variant {
    fn ours(name: &'static str) -> Variant {
        Variant {
            name,
            crossover: true,
            mutation: true,
            rules: ReadRules::default(),
            max_modules: LSystemParams::default().max_modules,
        }
    }
}

fn size(g: &Grammar, var: &Variant) -> f64 {
    read_with(&rewrite(g), var.max_modules, var.rules).0.size() as f64
}

fn breed(gen0: &[Grammar], var: &Variant, args: &Args) -> Bred {
    let p = LSystemParams::default();
    let child = |a: &Grammar, b: &Grammar, cross: &mut StreamRng, mutate: &mut StreamRng| {
        let crossed = if var.crossover {
            crossover_grammar(a, b, cross).0
        } else {
            a.clone()
        };
        if var.mutation {
            mutate_grammar(&crossed, p.p_mutation, mutate).0
        } else {
            crossed
        }
    };
    breed_random_pairs(gen0, |g| size(g, var), child, args.seed, args.children)
}

fn main() {
    let args = Args::parse();
    let p = LSystemParams::default();
    let gen0: Vec<Grammar> = (0..args.parents)
        .map(|i| {
            random_grammar(
                p.max_segments,
                &mut stream(args.seed, Purpose::Genesis, 0, i),
            )
        })
        .collect();
    let original = ReadRules {
        mount: MountRule::UntilAttached,
        joints: JointRule::AnyToFront,
    };
    let variants = [
        Variant {
            crossover: false,
            mutation: false,
            ..Variant::ours("copy of A")
        },
        Variant {
            mutation: false,
            ..Variant::ours("crossover only")
        },
        Variant {
            crossover: false,
            ..Variant::ours("mutation only")
        },
        Variant::ours("full default (ours)"),
        Variant {
            max_modules: 1000,
            ..Variant::ours("full default, max_modules 1000")
        },
        Variant {
            rules: ReadRules {
                mount: MountRule::UntilAttached,
                ..ReadRules::default()
            },
            ..Variant::ours("mount kept until attached (original)")
        },
        Variant {
            rules: ReadRules {
                mount: MountRule::Adjacent,
                ..ReadRules::default()
            },
            ..Variant::ours("mount only right before a module (paper, literal)")
        },
        Variant {
            rules: ReadRules {
                joints: JointRule::AnyToFront,
                ..ReadRules::default()
            },
            ..Variant::ours("any mount on a joint to its front (original)")
        },
        Variant {
            rules: original,
            ..Variant::ours("both of the original's reading rules")
        },
    ];
    println!(
        "L-system size: {} random genomes in generation 0, {} children from random pairs, seed {}\n",
        args.parents, args.children, args.seed
    );
    println!(
        "| variant | gen-0 mean (sd) | gen-0 at the limit | midparent | on A | on B | mean child - A |"
    );
    println!("|---|---|---|---|---|---|---|");
    let rows = variants
        .iter()
        .map(|v| (v.name, v.max_modules, breed(&gen0, v, &args)));
    let sensors = [
        ("six-rule grammar without ST (must equal ours)", false),
        ("touch sensors ST in the alphabet (original)", true),
    ];
    let emulated = sensors.map(|(name, st)| (name, 50, six_rules::breed(st, &args)));
    let ours = breed(&gen0, &variants[3], &args);
    assert_eq!(
        emulated[0].2.y, ours.y,
        "the six-rule emulation without ST breeds other children than the library"
    );
    for (name, max_modules, bred) in rows.chain(emulated) {
        let limit = max_modules as f64;
        let full =
            bred.gen0.iter().filter(|s| **s >= limit).count() as f64 / bred.gen0.len() as f64;
        let (mid, se) = ols(&bred.mid, &bred.y);
        let (on_a, _) = ols(&bred.xa, &bred.y);
        let (on_b, _) = ols(&bred.xb, &bred.y);
        let change = mean(&bred.y) - mean(&bred.xa);
        println!(
            "| {} | {:.1} ({:.1}) | {:.0}% | {mid:.3} ± {se:.3} | {on_a:.3} | {on_b:.3} | {change:+.2} |",
            name,
            mean(&bred.gen0),
            sd(&bred.gen0),
            100.0 * full,
        );
    }
}

/// The original code's alphabet as far as the body goes: ours plus the touch sensor ST, which has a
/// rule of its own (a sixth), is drawn wherever a module symbol is, takes a free slot of a core or
/// brick and counts in no trait of size. Operators and streams mirror the library's draw for draw, so
/// that without ST it breeds exactly the library's children (checked in `main`).
mod six_rules {
    use super::*;

    #[derive(Clone, Copy, PartialEq)]
    pub enum Sym {
        Ours(Symbol),
        Sensor,
    }

    /// Rules in the order C, B, BV, AJ1, AJ2 (, ST).
    type Rules = Vec<Vec<Sym>>;

    fn letters(st: bool) -> usize {
        if st { 6 } else { 5 }
    }

    fn module(st: bool, rng: &mut StreamRng) -> Sym {
        let n = ModuleSymbol::ATTACHABLE.len() + usize::from(st);
        match rng.random_range(0..n) {
            4 => Sym::Sensor,
            i => Sym::Ours(Symbol::Module(ModuleSymbol::ATTACHABLE[i])),
        }
    }

    fn random(st: bool, max_segments: usize, rng: &mut StreamRng) -> Rules {
        let s = rng.random_range(1..=max_segments);
        (0..letters(st))
            .map(|letter| {
                let mut rule = Vec::new();
                if letter == 0 {
                    rule.push(Sym::Ours(Symbol::CORE));
                }
                for _ in 0..s {
                    rule.push(Sym::Ours(Symbol::Mount(Mount::ALL[rng.random_range(0..3)])));
                    rule.push(module(st, rng));
                    rule.push(Sym::Ours(Symbol::Move(Move::ALL[rng.random_range(0..4)])));
                }
                rule
            })
            .collect()
    }

    fn crossover(a: &Rules, b: &Rules, rng: &mut StreamRng) -> Rules {
        a.iter()
            .zip(b)
            .map(|(ra, rb)| if rng.random::<f64>() < 0.5 { rb } else { ra }.clone())
            .collect()
    }

    fn mutate(g: &Rules, st: bool, p: f64, rng: &mut StreamRng) -> Rules {
        let mut g = g.clone();
        if rng.random::<f64>() >= p {
            return g;
        }
        let op = rng.random_range(0..3);
        let letter = rng.random_range(0..g.len());
        let first = usize::from(letter == 0);
        let rule = &mut g[letter];
        match op {
            0 if rule.len() > 1 && rule.len() > first => {
                let at = rng.random_range(first..rule.len());
                rule.remove(at);
            }
            1 if rule.len() >= first + 2 => {
                let a = rng.random_range(first..rule.len());
                let mut b = rng.random_range(first..rule.len() - 1);
                if b >= a {
                    b += 1;
                }
                rule.swap(a, b);
            }
            2 if rule.len() < MAX_RULE_LENGTH => {
                let at = rng.random_range(first..=rule.len());
                let symbol = match rng.random_range(0..3) {
                    0 => module(st, rng),
                    1 => Sym::Ours(Symbol::Mount(Mount::ALL[rng.random_range(0..3)])),
                    _ => Sym::Ours(Symbol::Move(Move::ALL[rng.random_range(0..4)])),
                };
                rule.insert(at, symbol);
            }
            _ => {}
        }
        g
    }

    fn letter(s: Sym) -> Option<usize> {
        match s {
            Sym::Ours(Symbol::Module(m)) => Some(m.index()),
            Sym::Sensor => Some(5),
            _ => None,
        }
    }

    fn size(g: &Rules, max_modules: usize) -> f64 {
        let mut sentence = vec![Sym::Ours(Symbol::CORE)];
        for _ in 0..REWRITE_PASSES {
            let mut next = Vec::with_capacity(sentence.len() * 4);
            let mut full = false;
            for &s in &sentence {
                match letter(s) {
                    Some(l) if !full => {
                        if next.len() + g[l].len() > MAX_SENTENCE_LENGTH {
                            full = true;
                            next.push(s);
                        } else {
                            next.extend_from_slice(&g[l]);
                        }
                    }
                    _ => next.push(s),
                }
            }
            sentence = next;
        }
        let mut reader = Reader::new(max_modules, ReadRules::default());
        for s in sentence {
            if reader.is_full() {
                break;
            }
            match s {
                Sym::Ours(s) => reader.step(s),
                Sym::Sensor => reader.sensor(),
            }
        }
        reader.finish().0.size() as f64
    }

    /// [`super::breed`] of the full default with this alphabet, from the same streams.
    pub fn breed(st: bool, args: &Args) -> Bred {
        let p = LSystemParams::default();
        let gen0: Vec<Rules> = (0..args.parents)
            .map(|i| {
                let mut rng = stream(args.seed, Purpose::Genesis, 0, i);
                random(st, p.max_segments, &mut rng)
            })
            .collect();
        let child = |a: &Rules, b: &Rules, cross: &mut StreamRng, mutation: &mut StreamRng| {
            mutate(&crossover(a, b, cross), st, p.p_mutation, mutation)
        };
        breed_random_pairs(
            &gen0,
            |g| size(g, p.max_modules),
            child,
            args.seed,
            args.children,
        )
    }
}
