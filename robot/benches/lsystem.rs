//! Cost of the L-system encoding per individual, single-threaded: grammar development, CPPN queries for
//! the CPG brain, whole decodes, and the variation operators.
//!
//! `cargo bench -p robot --bench lsystem` prints time per individual for random genomes of generation 0
//! and for genomes after 30 generations of crossover and mutation (longer rules, grown CPPNs); then the rows
//! of docs/performance.md, "Variation (L-system encoding)".

use bench_rows::{Table, significant};
use robot::cppn::{CppnGenome, CppnParams, InnovationRegistry};
use robot::lsystem::{
    Grammar, LSystemGenome, LSystemParams, ModuleSymbol, Symbol, cpg_network, develop, rewrite,
};
use robot::rng::{Purpose, stream};
use robot::{Body, Brain};
use std::hint::black_box;
use std::time::Instant;

/// Individuals per measurement.
const N: u64 = 20_000;

fn per_item(label: &str, n: usize, run: impl FnOnce()) -> f64 {
    let t = Instant::now();
    run();
    let us = 1e6 * t.elapsed().as_secs_f64() / n as f64;
    println!("{label:<44} {us:>9.2} µs each");
    us
}

/// A population bred for `generations` generations with arbitrary fitness, as the master breeds it.
fn evolved(params: &LSystemParams, seed: u64, generations: u64) -> Vec<LSystemGenome> {
    let n = 200u64;
    let mut registry = InnovationRegistry::new();
    let mut pop: Vec<LSystemGenome> = (0..n)
        .map(|id| LSystemGenome::random(params, &mut stream(seed, Purpose::Genesis, 0, id)))
        .collect();
    for g in 1..=generations {
        registry.begin_generation();
        pop = (0..n)
            .map(|id| {
                let (a, b) = (&pop[id as usize], &pop[((id * 7 + 3) % n) as usize]);
                let fa = Some((id % 5) as f64);
                let child = a.crossover(
                    fa,
                    b,
                    Some(2.0),
                    &mut stream(seed, Purpose::Crossover, g, id),
                );
                child.mutate(
                    params,
                    &mut registry,
                    &mut stream(seed, Purpose::Mutation, g, id),
                )
            })
            .collect();
    }
    pop
}

/// What one set of genomes costs to decode (µs each) and what it decodes to (means per genome).
struct Decoding {
    develop: f64,
    brain: f64,
    decode: f64,
    modules: f64,
    joints: f64,
    links: f64,
    hidden: f64,
    queries: f64,
}

impl Decoding {
    /// The doc's row: `genomes`, body, CPPN, and the three costs.
    fn row(&self, genomes: &str) -> Vec<String> {
        // Hidden nodes only where the CPPNs have grown some: a random CPPN has none.
        let hidden = if self.hidden > 0.0 {
            format!("{} hidden nodes, ", short(self.hidden))
        } else {
            String::new()
        };
        vec![
            genomes.to_string(),
            format!(
                "{} modules, {} joints",
                short(self.modules),
                short(self.joints)
            ),
            format!(
                "{} links, {hidden}{} queries",
                short(self.links),
                short(self.queries)
            ),
            format!("{} µs", significant(self.develop, 2)),
            format!("{} µs", significant(self.brain, 2)),
            format!("{} µs", significant(self.decode, 2)),
        ]
    }
}

/// A mean to one decimal, without a trailing ".0".
fn short(x: f64) -> String {
    let s = format!("{x:.1}");
    s.strip_suffix(".0").map_or(s.clone(), str::to_string)
}

fn measure(label: &str, pop: &[LSystemGenome], params: &LSystemParams) -> Decoding {
    let settings = params.decode_settings();
    let n = pop.len();
    let sentence = pop.iter().map(|g| rewrite(&g.grammar).len()).sum::<usize>() as f64 / n as f64;
    let rules = pop.iter().map(|g| g.grammar.len()).sum::<usize>() as f64 / n as f64;
    let links = pop.iter().map(|g| g.cppn.links().len()).sum::<usize>() as f64 / n as f64;
    println!(
        "{label}: {n} genomes, {rules:.1} rule symbols, sentence {sentence:.0} symbols, {links:.1} CPPN links"
    );

    let mut bodies = Vec::with_capacity(n);
    let develop = per_item("  develop (rewrite + turtle + layout)", n, || {
        for g in pop {
            let tree = develop(&g.grammar, settings.max_modules);
            bodies.push(Body::build_with_limit(&tree, settings.max_modules).ok());
        }
    });
    let (mut joints, mut queries) = (0usize, 0usize);
    let brain = per_item("  CPPN compile + brain queries", n, || {
        for (g, body) in pop.iter().zip(&bodies) {
            if let Some(body) = body {
                let net = cpg_network(
                    body,
                    &g.cppn.compile(),
                    settings.neighbour_distance,
                    settings.weight_scale,
                );
                joints += net.oscillator_weights.len();
                queries += net.oscillator_weights.len() + net.connections.len();
                black_box(net);
            }
        }
    });
    let size = bodies.iter().flatten().map(Body::size).sum::<usize>() as f64 / n as f64;
    println!(
        "  mean body {size:.1} modules, {:.1} joints, {:.1} CPPN queries",
        joints as f64 / n as f64,
        queries as f64 / n as f64
    );
    let mut params_count = 0;
    let decode = per_item("  whole decode (body + brain)", n, || {
        for g in pop {
            if let Ok(p) = g.decode(&settings) {
                params_count += p.brain.parameter_count();
                if let Brain::Cpg(net) = p.brain {
                    black_box(net);
                }
            }
        }
    });
    black_box(params_count);
    Decoding {
        develop,
        brain,
        decode,
        modules: size,
        joints: joints as f64 / n as f64,
        links,
        hidden: pop.iter().map(|g| g.cppn.hidden().len()).sum::<usize>() as f64 / n as f64,
        queries: queries as f64 / n as f64,
    }
}

fn worst_case(seed: u64) -> LSystemGenome {
    let parse = |t: &str| {
        t.split_whitespace()
            .filter_map(Symbol::from_name)
            .collect::<Vec<_>>()
    };
    // Only C grows; its tail is a brick, then eight times "a vertical joint either side, the next brick
    // in front": a comb of joints, three tails long once rewritten, cut at 50 modules.
    let core = format!(
        "C add_front B {}",
        "add_left AJ2 move_back add_right AJ2 move_back add_front B ".repeat(8)
    );
    let rules = [core.as_str(), "B", "BV", "AJ1", "AJ2"];
    let grammar = Grammar::from_rules(ModuleSymbol::ALL.into_iter().zip(rules.map(parse)))
        .expect("a valid hand-written grammar");
    let busy = CppnParams {
        p_add_node: 0.4,
        p_add_link: 0.5,
        p_remove_link: 0.0,
        p_perturb_weights: 0.1,
        ..CppnParams::default()
    };
    let mut registry = InnovationRegistry::new();
    let mut cppn = CppnGenome::random(&busy, &mut stream(seed, Purpose::Genesis, 0, 0));
    for k in 0..400 {
        cppn = cppn
            .mutate(
                &busy,
                &mut registry,
                &mut stream(seed, Purpose::Mutation, k, 0),
            )
            .0;
    }
    LSystemGenome { grammar, cppn }
}

fn main() {
    let params = LSystemParams::default();
    let seed = 2026;
    println!("L-system encoding, default parameters, one thread");

    let gen0: Vec<LSystemGenome> = (0..N)
        .map(|id| LSystemGenome::random(&params, &mut stream(seed, Purpose::Genesis, 0, id)))
        .collect();
    let d0 = measure("generation 0", &gen0, &params);

    let late = evolved(&params, seed, 30);
    let late: Vec<LSystemGenome> = late.iter().cycle().take(N as usize).cloned().collect();
    let d30 = measure("after 30 generations", &late, &params);

    // Worst case: a grammar that fills all 50 modules (a comb of joints and bricks) and a CPPN grown by
    // 400 structure-heavy mutations.
    let worst = worst_case(seed);
    let dw = measure("50-module bodies, grown CPPN", &vec![worst; 2000], &params);

    let mut registry = InnovationRegistry::new();
    let random = per_item("random genome", N as usize, || {
        for id in 0..N {
            black_box(LSystemGenome::random(
                &params,
                &mut stream(seed, Purpose::Genesis, 1, id),
            ));
        }
    });
    let bred = per_item("crossover + mutation (late genomes)", N as usize, || {
        for id in 0..N as usize {
            let (a, b) = (&late[id], &late[(id + 1) % late.len()]);
            let child = a.crossover(
                Some(1.0),
                b,
                Some(0.5),
                &mut stream(seed, Purpose::Crossover, 1, id as u64),
            );
            black_box(child.mutate(
                &params,
                &mut registry,
                &mut stream(seed, Purpose::Mutation, 1, id as u64),
            ));
        }
    });
    println!(
        "decode per individual: {:.2} µs (generation 0), {:.2} µs (after 30 generations), {:.2} µs (worst case)",
        d0.decode, d30.decode, dw.decode
    );
    let mut decoding = Table::new(
        "| genomes | body | CPPN | develop (rewrite + turtle + layout) | CPPN compile + brain queries | whole decode |",
        "|---|---|---|---:|---:|---:|",
    );
    decoding
        .row(&d0.row("generation 0 (random)"))
        .row(&d30.row("after 30 generations of crossover + mutation"))
        .row(&dw.row("worst case: 50-module comb, CPPN grown by 400 structure-heavy mutations"));
    let mut variation = Table::new("| variation | µs each |", "|---|---:|");
    variation
        .row(&["a random genome".to_string(), significant(random, 2)])
        .row(&[
            "crossover + mutation of an evolved genome (with the innovation registry)".to_string(),
            significant(bred, 2),
        ]);
    bench_rows::print(
        "docs/performance.md, \"Variation (L-system encoding)\"",
        &[&decoding, &variation],
    );
}
