//! Throughput of the tree encoding's variation operators and decoding, single-threaded.
//!
//! `cargo bench -p robot --bench variation` prints genotypes generated, mutated, crossed over and
//! decoded per second, and the cost of one full random + crossover + mutate + decode cycle; then the rows of
//! docs/performance.md, "Variation (tree encoding)".

use bench_rows::{Table, thousands};
use robot::rng::{Purpose, stream};
use robot::{TreeGenome, TreeParams};
use std::hint::black_box;
use std::time::Instant;

/// Individuals per measurement: enough for a stable figure in well under a second each.
const N: u64 = 20_000;

/// Times `run` over `n` individuals, prints the rate and adds the doc's row `operation` to `rows`.
fn rate(rows: &mut Table, (label, operation): (&str, &str), n: u64, run: impl FnOnce()) -> f64 {
    let t = Instant::now();
    run();
    let secs = t.elapsed().as_secs_f64();
    let per_s = n as f64 / secs;
    let each = 1e6 * secs / n as f64;
    println!("{label:<40} {per_s:>12.0} /s   {each:>8.2} µs each");
    let per_s_rounded = (per_s / 1000.0).round() as u64 * 1000;
    rows.row(&[operation, &thousands(per_s_rounded), &format!("{each:.1}")]);
    per_s
}

fn main() {
    let params = TreeParams::default();
    let seed = 2026;
    println!("tree encoding, default parameters, {N} individuals per figure, one thread");
    let mut rows = Table::new("| operation | per second | µs each |", "|---|---:|---:|");

    let mut pop = Vec::with_capacity(N as usize);
    rate(
        &mut rows,
        ("random genotypes", "random genotype"),
        N,
        || {
            for id in 0..N {
                pop.push(TreeGenome::random(
                    &params,
                    &mut stream(seed, Purpose::Genesis, 0, id),
                ));
            }
        },
    );
    let mean_size = pop.iter().map(|g| g.root.size()).sum::<usize>() as f64 / N as f64;

    let mut mutants = Vec::with_capacity(N as usize);
    rate(&mut rows, ("mutations", "mutation"), N, || {
        for (id, g) in pop.iter().enumerate() {
            mutants.push(g.mutate(&params, &mut stream(seed, Purpose::Mutation, 1, id as u64)));
        }
    });

    let mut children = Vec::with_capacity(N as usize);
    rate(&mut rows, ("crossovers", "crossover"), N, || {
        for id in 0..N as usize {
            let (a, b) = (&pop[id], &pop[(id + 1) % pop.len()]);
            children.push(a.crossover(
                b,
                &params,
                &mut stream(seed, Purpose::Crossover, 1, id as u64),
            ));
        }
    });

    let mut joints = 0;
    rate(
        &mut rows,
        ("decodes", "decode (body placement + brain)"),
        N,
        || {
            for g in &children {
                if let Ok(p) = g.decode(params.max_modules) {
                    joints += p.brain.joint_count();
                }
            }
        },
    );

    // Large bodies: the worst case for every operator's geometric checks.
    let big = TreeParams {
        random_size_mean: 45.0,
        random_size_sd: 5.0,
        ..params.clone()
    };
    let large: Vec<TreeGenome> = (0..N / 4)
        .map(|id| TreeGenome::random(&big, &mut stream(seed, Purpose::Genesis, 9, id)))
        .collect();
    let large_mutation = format!("mutation, bodies of ~{} modules", big.random_size_mean);
    let large_crossover = format!("crossover, bodies of ~{} modules", big.random_size_mean);
    let large_size = large.iter().map(|g| g.root.size()).sum::<usize>() as f64 / large.len() as f64;
    rate(
        &mut rows,
        ("mutations, bodies near 50 modules", &large_mutation),
        N / 4,
        || {
            for (id, g) in large.iter().enumerate() {
                black_box(g.mutate(&big, &mut stream(seed, Purpose::Mutation, 9, id as u64)));
            }
        },
    );
    rate(
        &mut rows,
        ("crossovers, bodies near 50 modules", &large_crossover),
        N / 4,
        || {
            for id in 0..large.len() {
                let (a, b) = (&large[id], &large[(id + 1) % large.len()]);
                black_box(a.crossover(
                    b,
                    &big,
                    &mut stream(seed, Purpose::Crossover, 9, id as u64),
                ));
            }
        },
    );

    let cycles = rate(
        &mut rows,
        (
            "full cycle (random+cross+mutate+decode)",
            "full cycle: 2 random parents + crossover + mutation + decode",
        ),
        N,
        || {
            for id in 0..N {
                let a = TreeGenome::random(&params, &mut stream(seed, Purpose::Genesis, 2, 2 * id));
                let b =
                    TreeGenome::random(&params, &mut stream(seed, Purpose::Genesis, 2, 2 * id + 1));
                let child = a.crossover(&b, &params, &mut stream(seed, Purpose::Crossover, 2, id));
                let child = child.mutate(&params, &mut stream(seed, Purpose::Mutation, 2, id));
                black_box(child.decode(params.max_modules).ok());
            }
        },
    );
    println!(
        "mean size: random {mean_size:.1}, large {large_size:.1} modules; {joints} joints decoded; {:.1} µs per individual",
        1e6 / cycles
    );
    black_box((mutants, children));
    bench_rows::print(
        "docs/performance.md, \"Variation (tree encoding)\"",
        &[&rows],
    );
}
