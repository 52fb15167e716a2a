//! Why the L-system encoding passes body size on so faithfully: the regression slope of child size
//! (number of modules) on midparent size, for one generation bred from a random generation 0, under
//! our operators and reading rules, with one of the original code's rules switched in at a time, and
//! with all of them together; then how far leaving the largest children out of the regression lowers it.
//!
//! `cargo run --release -p robot --example lsystem_size_heritability -- [--parents 2000] [--children 20000] [--seed 1] [--seeds 1]`
//!
//! With `--seeds N` (N > 1) it prints each midparent slope's mean and sd over seeds `seed`..`seed + N`,
//! the honest spread: the analytic standard error ignores that the children share 2000 parents.
//!
//! Generation 0 is `LSystemGenome::random`'s grammar with the paper's `LSystemParams` (streams: genesis,
//! generation 0). Parents are paired at random (two distinct genomes, uniformly): size is read off the
//! genotype, so the operators and the development alone decide how it is inherited (the tree
//! encoding's `size_heritability` example shows that tournaments on a size-blind fitness leave the slope
//! where it is). A child is bred as `LSystemEncoding::breed` breeds it: rule crossover of A and B, then
//! grammar mutation, from their own streams. Every variant uses the same parents, streams and grammars;
//! a reading rule changes how every grammar, the parents' too, develops; the original's alphabet and
//! mutation are emulated in [`original`], from the same streams. Slopes are ordinary least squares with
//! the analytic standard error (children sharing a parent are treated as independent).

mod common;

use clap::Parser;
use common::{Bred, breed_random_pairs, mean, ols, sd};
use original::Original;
use rand::RngExt;
use robot::LSystemParams;
use robot::lsystem::operators::{crossover_grammar, mutate_grammar, random_grammar};
use robot::lsystem::{
    Grammar, JointRule, MAX_RULE_LENGTH, MAX_SENTENCE_LENGTH, ModuleSymbol, Mount, MountRule, Move,
    REWRITE_PASSES, ReadRules, Reader, SensorRule, Symbol, read_with, rewrite,
};
use robot::rng::{Purpose, StreamRng, stream};

/// Slope of child size on midparent size for the L-system encoding, per operator and reading rule.
#[derive(Parser, Clone)]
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
    /// With more than one, runs seeds `seed`.. and prints each midparent slope's mean and sd over them.
    #[arg(long, default_value_t = 1)]
    seeds: u64,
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

/// The variants' bred generations, in table order.
fn run(args: &Args) -> Vec<(&'static str, usize, Bred)> {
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
        ..ReadRules::default()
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
        Variant {
            rules: ReadRules {
                core_back: true,
                ..ReadRules::default()
            },
            ..Variant::ours("the core's back once its other slots are full (original)")
        },
    ];
    let mut rows: Vec<_> = variants
        .iter()
        .map(|v| (v.name, v.max_modules, breed(&gen0, v, args)))
        .collect();
    let st = Original {
        st: true,
        ..Original::default()
    };
    let cells = ReadRules {
        sensors: SensorRule::Cell,
        ..ReadRules::default()
    };
    let all = ReadRules {
        sensors: SensorRule::Cell,
        core_back: true,
        ..original
    };
    let everything = Original {
        st: true,
        brain: true,
        mutation: true,
        rules: all,
    };
    let emulations = [
        (
            "six-rule emulation, every switch off (must equal ours)",
            Original::default(),
        ),
        ("touch sensors ST in the alphabet, taking a slot", st),
        (
            "ST, filling its cell too; one on a filled cell jams the body (original)",
            Original { rules: cells, ..st },
        ),
        (
            "brain commands in the rules, inert (original)",
            Original {
                brain: true,
                ..Original::default()
            },
        ),
        (
            "the original's mutation details",
            Original {
                mutation: true,
                ..Original::default()
            },
        ),
        (CENSORED, everything),
        (
            "all of the original's, but ST only takes a slot",
            Original {
                rules: ReadRules {
                    sensors: SensorRule::Slot,
                    ..all
                },
                ..everything
            },
        ),
    ];
    let emulated = emulations.map(|(name, o)| (name, 50, original::breed(o, args)));
    assert_eq!(
        emulated[0].2.y, rows[3].2.y,
        "the emulation with every switch off breeds other children than the library"
    );
    rows.extend(emulated);
    rows
}

/// The variant whose children the censoring table leaves out.
const CENSORED: &str = "all of the original's rules together";

/// Children larger than these are left out in the censoring table.
const CENSOR_AT: [f64; 5] = [50.0, 20.0, 15.0, 10.0, 7.0];

/// The share of children of at most `k` modules, and the midparent slope (with its standard error) on
/// them alone.
fn censored(bred: &Bred, k: f64) -> (f64, f64, f64) {
    let kept: Vec<usize> = (0..bred.y.len()).filter(|&i| bred.y[i] <= k).collect();
    let mid: Vec<f64> = kept.iter().map(|&i| bred.mid[i]).collect();
    let y: Vec<f64> = kept.iter().map(|&i| bred.y[i]).collect();
    let (slope, se) = ols(&mid, &y);
    (kept.len() as f64 / bred.y.len() as f64, slope, se)
}

fn main() {
    let args = Args::parse();
    println!(
        "L-system size: {} random genomes in generation 0, {} children from random pairs, seed {}{}\n",
        args.parents,
        args.children,
        args.seed,
        if args.seeds > 1 {
            format!(" and the next {}", args.seeds - 1)
        } else {
            String::new()
        }
    );
    if args.seeds > 1 {
        let runs: Vec<_> = (args.seed..args.seed + args.seeds)
            .map(|seed| {
                run(&Args {
                    seed,
                    ..args.clone()
                })
            })
            .collect();
        println!("| variant | midparent slope, mean (sd) over seeds | per seed |");
        println!("|---|---|---|");
        let line = |name: &str, slopes: Vec<f64>| {
            let each: Vec<String> = slopes.iter().map(|s| format!("{s:.3}")).collect();
            println!(
                "| {name} | {:.3} ({:.3}) | {} |",
                mean(&slopes),
                sd(&slopes),
                each.join(", ")
            );
        };
        for (i, (name, _, _)) in runs[0].iter().enumerate() {
            line(
                name,
                runs.iter().map(|r| ols(&r[i].2.mid, &r[i].2.y).0).collect(),
            );
        }
        for k in CENSOR_AT {
            let slopes = runs
                .iter()
                .filter_map(|r| r.iter().find(|(n, _, _)| *n == CENSORED))
                .map(|(_, _, bred)| censored(bred, k).1)
                .collect();
            line(&format!("{CENSORED}, children above {k} left out"), slopes);
        }
        return;
    }
    let rows = run(&args);
    println!(
        "| variant | gen-0 mean (sd) | gen-0 at the limit | midparent | on A | on B | mean child - A |"
    );
    println!("|---|---|---|---|---|---|---|");
    for (name, max_modules, bred) in &rows {
        print_row(name, *max_modules, bred);
    }
    // What the encoding cannot give, something outside it might: children missing from the regression.
    let Some((_, _, bred)) = rows.iter().find(|(n, _, _)| *n == CENSORED) else {
        return;
    };
    println!("\n{CENSORED}, children larger than k left out of the regression:\n");
    println!("| k | children kept | midparent |");
    println!("|---|---|---|");
    for k in CENSOR_AT {
        let (kept, slope, se) = censored(bred, k);
        println!("| {k} | {:.0}% | {slope:.3} ± {se:.3} |", 100.0 * kept);
    }
}

/// One line of the table: generation 0, the slopes of child size on midparent, A and B, and the mean
/// change from A.
fn print_row(name: &str, max_modules: usize, bred: &Bred) {
    let limit = max_modules as f64;
    let full = bred.gen0.iter().filter(|s| **s >= limit).count() as f64 / bred.gen0.len() as f64;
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

/// The original code's grammar as far as the body goes, each of its differences from ours behind a
/// switch: the touch sensor ST (a sixth rule, drawn wherever a module symbol is; it takes a free slot
/// of a core or brick and counts in no trait of size), the brain commands (two per random segment, and
/// two of the five categories `add` draws from; inert, since the CPPN gives the brain), and the
/// original's mutation details. Operators and streams mirror the library's draw for draw, so that with
/// every switch off it breeds exactly the library's children (checked in `main`).
mod original {
    use super::*;

    /// Which of the original's rules are switched in.
    #[derive(Clone, Copy, Default)]
    pub struct Original {
        /// Touch sensors ST in the alphabet.
        pub st: bool,
        /// Brain commands in the rules and among the symbols `add` inserts.
        pub brain: bool,
        /// The original's mutation: delete and swap pick symbols with replacement (a pick of C
        /// abandons the operator) and act on the first equal symbol of the rule; add never inserts at
        /// the end of a rule.
        pub mutation: bool,
        /// How the sentence is read.
        pub rules: ReadRules,
    }

    #[derive(Clone, Copy, PartialEq)]
    enum Sym {
        Ours(Symbol),
        Sensor,
        /// A brain command: no effect on the body; each carries its own random parameters in the
        /// original, so no two are equal.
        Brain,
    }

    /// Rules in the order C, B, BV, AJ1, AJ2 (, ST).
    type Rules = Vec<Vec<Sym>>;

    fn module(st: bool, rng: &mut StreamRng) -> Sym {
        let n = ModuleSymbol::ATTACHABLE.len() + usize::from(st);
        match rng.random_range(0..n) {
            4 => Sym::Sensor,
            i => Sym::Ours(Symbol::Module(ModuleSymbol::ATTACHABLE[i])),
        }
    }

    fn random(o: Original, max_segments: usize, rng: &mut StreamRng) -> Rules {
        let s = rng.random_range(1..=max_segments);
        let letters = 5 + usize::from(o.st);
        (0..letters)
            .map(|letter| {
                let mut rule = Vec::new();
                if letter == 0 {
                    rule.push(Sym::Ours(Symbol::CORE));
                }
                for _ in 0..s {
                    if o.brain {
                        // A controller-moving and a controller-changing command.
                        rule.extend([Sym::Brain, Sym::Brain]);
                    }
                    rule.push(Sym::Ours(Symbol::Mount(Mount::ALL[rng.random_range(0..3)])));
                    rule.push(module(o.st, rng));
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

    /// A symbol for `add`: a uniform category, then a uniform member.
    fn symbol(o: Original, rng: &mut StreamRng) -> Sym {
        let categories = if o.brain { 5 } else { 3 };
        match rng.random_range(0..categories) {
            0 => module(o.st, rng),
            1 => Sym::Ours(Symbol::Mount(Mount::ALL[rng.random_range(0..3)])),
            2 => Sym::Ours(Symbol::Move(Move::ALL[rng.random_range(0..4)])),
            _ => Sym::Brain,
        }
    }

    /// Where Python's `rule.index(rule[at])` points: the first equal symbol. Joints, sensors and brain
    /// commands carry random parameters in the original and are equal to no other symbol.
    fn first_equal(rule: &[Sym], at: usize) -> usize {
        match rule[at] {
            Sym::Ours(Symbol::Module(
                ModuleSymbol::JointHorizontal | ModuleSymbol::JointVertical,
            ))
            | Sym::Sensor
            | Sym::Brain => at,
            s => rule.iter().position(|x| *x == s).unwrap_or(at),
        }
    }

    fn mutate(g: &Rules, o: Original, p: f64, rng: &mut StreamRng) -> Rules {
        let mut g = g.clone();
        if rng.random::<f64>() >= p {
            return g;
        }
        let op = rng.random_range(0..3);
        let letter = rng.random_range(0..g.len());
        let first = usize::from(letter == 0);
        let rule = &mut g[letter];
        let core = Sym::Ours(Symbol::CORE);
        if o.mutation {
            match op {
                0 if rule.len() > 1 => {
                    let at = rng.random_range(0..rule.len());
                    if rule[at] != core {
                        rule.remove(first_equal(rule, at));
                    }
                }
                1 if rule.len() > 1 => {
                    let a = rng.random_range(0..rule.len());
                    let b = rng.random_range(0..rule.len());
                    if rule[a] != core && rule[b] != core {
                        let (a, b) = (first_equal(rule, a), first_equal(rule, b));
                        rule.swap(a, b);
                    }
                }
                // randint(first, len - 1); the original crashed on a C rule that is C alone.
                2 if rule.len() > first => {
                    let at = rng.random_range(first..rule.len());
                    let s = symbol(o, rng);
                    rule.insert(at, s);
                }
                _ => {}
            }
            return g;
        }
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
                let s = symbol(o, rng);
                rule.insert(at, s);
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

    fn size(g: &Rules, o: Original, max_modules: usize) -> f64 {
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
        let mut reader = Reader::new(max_modules, o.rules);
        for s in sentence {
            if reader.is_full() {
                break;
            }
            match s {
                Sym::Ours(s) => reader.step(s),
                Sym::Sensor => reader.sensor(),
                Sym::Brain => {}
            }
        }
        reader.finish().0.size() as f64
    }

    /// [`super::breed`] of the full default with the original's rules `o`, from the same streams.
    pub fn breed(o: Original, args: &Args) -> Bred {
        let p = LSystemParams::default();
        let gen0: Vec<Rules> = (0..args.parents)
            .map(|i| {
                let mut rng = stream(args.seed, Purpose::Genesis, 0, i);
                random(o, p.max_segments, &mut rng)
            })
            .collect();
        let child = |a: &Rules, b: &Rules, cross: &mut StreamRng, mutation: &mut StreamRng| {
            mutate(&crossover(a, b, cross), o, p.p_mutation, mutation)
        };
        breed_random_pairs(
            &gen0,
            |g| size(g, o, p.max_modules),
            child,
            args.seed,
            args.children,
        )
    }
}
