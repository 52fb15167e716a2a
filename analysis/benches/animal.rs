//! The animal model on one trait of a full study's encoding: 10 runs × 50 generations × 100 robots = 50,000
//! animals, parents picked by size-2 tournaments as the master does, pooled over runs (run and generation
//! fixed). The bar: under a minute on one core and under 2 GB.
//!
//! `cargo bench -p analysis --bench animal` prints the time of each stage and the peak resident memory (VmHWM),
//! then the row of docs/animal-model.md, "Checks".
//! `ANIMAL_BENCH_RUNS=2 ANIMAL_BENCH_GENERATIONS=10` makes a smaller pedigree (e.g. for a debug build);
//! `ANIMAL_BENCH_FACTORISATION=simplicial` (or `supernodal`) overrides faer's choice, to compare the two.

use analysis::stats::animal::equations::Factorisation;
use analysis::stats::animal::{AnimalModel, Observation, Pedigree, PedigreeRecord};
use bench_rows::{Table, thousands};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha12Rng;
use std::time::Instant;

const POPULATION: u64 = 100;

fn normal(rng: &mut ChaCha12Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn env(name: &str, default: u64) -> u64 {
    std::env::var(name)
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}

/// Winner of a size-2 tournament among `fitness`, never `exclude`.
fn tournament(rng: &mut ChaCha12Rng, fitness: &[f64], exclude: Option<usize>) -> usize {
    let mut draw = || loop {
        let k = rng.random_range(0..fitness.len());
        if Some(k) != exclude {
            return k;
        }
    };
    let (a, b) = (draw(), draw());
    if fitness[b] > fitness[a] { b } else { a }
}

/// The pedigree with each animal's (generation, run), selected on a noisy phenotype.
fn study(
    runs: u64,
    generations: u64,
    rng: &mut ChaCha12Rng,
) -> (Vec<PedigreeRecord>, Vec<(u32, u32)>) {
    let mut records = Vec::new();
    let mut levels = Vec::new();
    let mut id = 1u64;
    for run in 0..runs {
        let mut previous: Vec<u64> = Vec::new();
        for g in 0..generations {
            let fitness: Vec<f64> = previous.iter().map(|_| normal(rng)).collect();
            let mut current = Vec::new();
            for _ in 0..POPULATION {
                let record = if g == 0 {
                    PedigreeRecord::base(id)
                } else {
                    let a = tournament(rng, &fitness, None);
                    let b = tournament(rng, &fitness, Some(a));
                    PedigreeRecord::child(id, previous[a], previous[b])
                };
                records.push(record);
                levels.push((g as u32, run as u32));
                current.push(id);
                id += 1;
            }
            previous = current;
        }
    }
    (records, levels)
}

fn peak_rss_mib() -> Option<f64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib / 1024.0)
}

fn main() {
    let runs = env("ANIMAL_BENCH_RUNS", 10);
    let generations = env("ANIMAL_BENCH_GENERATIONS", 50);
    let mut rng = ChaCha12Rng::seed_from_u64(20270131);
    let (records, levels) = study(runs, generations, &mut rng);

    let started = Instant::now();
    let pedigree = Pedigree::new(&records).expect("a valid pedigree");
    let pedigree_time = started.elapsed();

    // Breeding values at h² = 0.4 down the pedigree, a generation trend, 3 % failed evaluations.
    let (sigma2_a, sigma2_e): (f64, f64) = (0.4, 0.6);
    let mendelian = pedigree.mendelian_variances();
    let mut a = vec![0.0; pedigree.len()];
    for k in 0..pedigree.len() {
        let parents: f64 = pedigree
            .parents(k)
            .into_iter()
            .flatten()
            .map(|p| 0.5 * a[p])
            .sum();
        a[k] = parents + (sigma2_a * mendelian[k]).sqrt() * normal(&mut rng);
    }
    let mut observations = Vec::new();
    let mut y = Vec::new();
    for (r, &(g, run)) in records.iter().zip(&levels) {
        if rng.random_bool(0.03) {
            continue;
        }
        let k = pedigree.position(r.id).expect("an animal");
        observations.push(Observation {
            animal: r.id,
            levels: vec![g, run],
        });
        y.push(
            a[k] + 0.02 * f64::from(g) + 0.3 * f64::from(run) + sigma2_e.sqrt() * normal(&mut rng),
        );
    }

    let building = Instant::now();
    let kind = match std::env::var("ANIMAL_BENCH_FACTORISATION").as_deref() {
        Ok("simplicial") => Factorisation::Simplicial,
        Ok("supernodal") => Factorisation::Supernodal,
        _ => Factorisation::Auto,
    };
    let mut model =
        AnimalModel::with_factorisation(&pedigree, &observations, &["generation", "run"], kind)
            .expect("a model");
    let build_time = building.elapsed();
    let fitting = Instant::now();
    let fit = model.fit(&y).expect("a fit");
    let fit_time = fitting.elapsed();
    let total = started.elapsed();

    let c = fit.counts;
    let (c_nnz, l_nnz) = model.sizes();
    println!(
        "animal model: {} animals ({} base), {} records, {} fixed effects; C̃ {} non-zeros (lower), factor {} ({:?} -> {})",
        c.animals,
        c.base_animals,
        c.records,
        c.fixed_effects,
        c_nnz,
        l_nnz,
        kind,
        if model.is_supernodal() {
            "supernodal"
        } else {
            "simplicial"
        }
    );
    println!(
        "pedigree (order, F by Meuwissen-Luo) {:.2} s, equations (A⁻¹, AMD, symbolic) {:.2} s, REML {:.2} s; total {:.2} s",
        pedigree_time.as_secs_f64(),
        build_time.as_secs_f64(),
        fit_time.as_secs_f64(),
        total.as_secs_f64()
    );
    let factorisations = match fit.outcome.estimate() {
        Some(e) => {
            println!(
                "h² {:.4} (SE {:.4}, 95 % profile interval {:.4}-{:.4}; true 0.4), σ²_A {:.4}, σ²_E {:.4}, {} evaluations, {:.3} s each",
                e.h2,
                e.se.unwrap_or(f64::NAN),
                e.interval.lower,
                e.interval.upper,
                e.sigma2_a,
                e.sigma2_e,
                e.evaluations,
                fit_time.as_secs_f64() / e.evaluations as f64
            );
            e.evaluations.to_string()
        }
        None => {
            println!("not estimable: {:?}", fit.outcome);
            "not estimable".to_string()
        }
    };
    let peak = peak_rss_mib();
    match peak {
        Some(m) => println!("peak resident memory (VmHWM) {m:.0} MiB"),
        None => println!("peak resident memory: /proc/self/status not readable"),
    }
    let mut table = Table::new(
        "| animals | whole fit | pedigree and inbreeding | A⁻¹ and symbolic factorisation | REML | factorisations | peak memory |",
        "|---:|---:|---:|---:|---:|---:|---:|",
    );
    let secs = |d: std::time::Duration| format!("{:.1} s", d.as_secs_f64());
    table.row(&[
        thousands(c.animals as u64),
        secs(total),
        secs(pedigree_time),
        secs(build_time),
        secs(fit_time),
        factorisations,
        peak.map_or("unknown".into(), |m| format!("{m:.0} MiB")),
    ]);
    bench_rows::print("docs/animal-model.md, \"Checks\"", &[&table]);
}
