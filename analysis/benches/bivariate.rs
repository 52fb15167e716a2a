//! The bivariate animal model (a trait in two environments) with r_G's profile interval, on the pedigrees of
//! a G×E study: the first generation at the paper's scale (10 runs × 2 generations × 100 = 2,000 robots,
//! run and generation fixed) and one 50-generation run (5,000 robots, generation fixed), parents picked by
//! size-2 tournaments as the master does, 3 % of the robots without records.
//!
//! `cargo bench -p analysis --bench bivariate` prints the time of each fit and the row of
//! docs/animal-model-bivariate.md, "Cost". `BIVARIATE_BENCH_FULL=1` adds a full study's encoding (10 runs × 50 generations,
//! 50,000 robots).

use analysis::stats::animal::{BivariateModel, Observation, Pedigree, PedigreeRecord};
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

/// The pedigree with each animal's (generation, run).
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
                records.push(if g == 0 {
                    PedigreeRecord::base(id)
                } else {
                    let a = tournament(rng, &fitness, None);
                    let b = tournament(rng, &fitness, Some(a));
                    PedigreeRecord::child(id, previous[a], previous[b])
                });
                levels.push((g as u32, run as u32));
                current.push(id);
                id += 1;
            }
            previous = current;
        }
    }
    (records, levels)
}

/// One fit: (animals, records, seconds to build the model, seconds to fit with the interval, r_G text,
/// factorisations).
fn bench(runs: u64, generations: u64) -> (usize, usize, f64, f64, String, usize) {
    let mut rng = ChaCha12Rng::seed_from_u64(20270208);
    let (records, levels) = study(runs, generations, &mut rng);
    let pedigree = Pedigree::new(&records).expect("a valid pedigree");
    // G₀: h² 0.4 and 0.3, r_G 0.7; R₀: r_E 0.2 (σ²_P 1 each).
    let (ga, gb, rg) = (0.4f64, 0.3f64, 0.7);
    let (ea, eb, re) = (0.6f64, 0.7f64, 0.2);
    let mendelian = pedigree.mendelian_variances();
    let mut a = vec![[0.0; 2]; pedigree.len()];
    for k in 0..pedigree.len() {
        let mut mean = [0.0; 2];
        for p in pedigree.parents(k).into_iter().flatten() {
            mean = [0, 1].map(|t| mean[t] + 0.5 * a[p][t]);
        }
        let (z1, z2) = (normal(&mut rng), normal(&mut rng));
        let s = mendelian[k].sqrt();
        a[k] = [
            mean[0] + s * ga.sqrt() * z1,
            mean[1] + s * gb.sqrt() * (rg * z1 + (1.0 - rg * rg).sqrt() * z2),
        ];
    }
    let mut observations = Vec::new();
    let mut y = [Vec::new(), Vec::new()];
    let factors: &[&str] = if runs > 1 {
        &["generation", "run"]
    } else {
        &["generation"]
    };
    for (r, &(g, run)) in records.iter().zip(&levels) {
        if rng.random_bool(0.03) {
            continue;
        }
        let k = pedigree.position(r.id).expect("an animal");
        observations.push(Observation {
            animal: r.id,
            levels: if runs > 1 { vec![g, run] } else { vec![g] },
        });
        let (z1, z2) = (normal(&mut rng), normal(&mut rng));
        let e = [
            ea.sqrt() * z1,
            eb.sqrt() * (re * z1 + (1.0 - re * re).sqrt() * z2),
        ];
        y[0].push(a[k][0] + e[0] + 0.02 * f64::from(g) + 0.3 * f64::from(run));
        y[1].push(a[k][1] + e[1] - 0.01 * f64::from(g) + 0.1 * f64::from(run));
    }
    let building = Instant::now();
    let mut model = BivariateModel::new(&pedigree, &observations, factors).expect("a model");
    let build = building.elapsed().as_secs_f64();
    let fitting = Instant::now();
    let fit = model.fit([&y[0], &y[1]]).expect("a fit");
    let seconds = fitting.elapsed().as_secs_f64();
    let text = match &fit.correlation {
        Ok(c) => format!(
            "{:.3} [{:.3}, {:.3}] (true 0.7)",
            c.r, c.interval.lower, c.interval.upper
        ),
        Err(e) => e.to_string(),
    };
    println!(
        "{runs} run(s) × {generations} generations: {} animals, {} records; model {build:.2} s, fit with \
         interval {seconds:.2} s, {} factorisations ({:.1} ms each); r_G {text}, h² {:.3} {:.3}",
        pedigree.len(),
        observations.len(),
        fit.factorisations,
        1000.0 * seconds / fit.factorisations as f64,
        fit.heritability[0],
        fit.heritability[1],
    );
    (
        pedigree.len(),
        observations.len(),
        build,
        seconds,
        text,
        fit.factorisations,
    )
}

fn main() {
    let mut sizes = vec![(10, 2), (1, 50)];
    if std::env::var("BIVARIATE_BENCH_FULL").is_ok_and(|v| v == "1") {
        sizes.push((10, 50));
    }
    let mut table = Table::new(
        "| pedigree | animals | records | model | fit with interval | factorisations | r_G |",
        "|---|---:|---:|---:|---:|---:|---|",
    );
    for (runs, generations) in sizes {
        let (animals, records, build, seconds, text, factorisations) = bench(runs, generations);
        table.row(&[
            format!(
                "{runs} run{} × {generations} generations",
                if runs == 1 { "" } else { "s" }
            ),
            thousands(animals as u64),
            thousands(records as u64),
            format!("{build:.2} s"),
            format!("{seconds:.2} s"),
            factorisations.to_string(),
            text,
        ]);
    }
    bench_rows::print("docs/animal-model-bivariate.md, \"Cost\"", &[&table]);
}
