//! The animal model recovers a known heritability. Breeding values are simulated down a real pedigree (a
//! database of 20 generations × 100 robots with parents picked by size-2 tournaments, written through the
//! master's write API and read back through the pedigree the `heritability` command builds): a base robot's
//! a ~ N(0, σ²_A), a child's a = the mean of its parents' + Mendelian sampling N(0, σ²_A/2 (1 − F̄)), F̄ the
//! mean of the parents' inbreeding, and y = a + a generation effect + e, e ~ N(0, σ²_E), only for robots whose
//! evaluation succeeded (the failed ones stay in A without a record).
//!
//! The simulation is this file's own: it walks the database's rows, and takes F from a dense A filled by the
//! tabular method, not from the code under test. At h² = 0.2, 0.5 and 0.8, 200 simulations each (fixed seeds):
//! the mean estimate is within 0.03 of the truth and the 95 % profile intervals cover it 90–98 % of the time.

mod common;

use analysis::stats::animal::{AnimalModel, Observation, Outcome};
use analysis::stats::seed::stream;
use analysis::study::animal::pedigree_of;
use analysis::{Run, Status};
use common::synthetic::{self, Spec};
use common::{path_in, temp_dir};
use rand::RngExt;
use rand_chacha::ChaCha12Rng;
use std::collections::HashMap;

const SIMULATIONS: usize = 200;

fn normal(rng: &mut ChaCha12Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// One run of 20 generations × 100 with the master's breeding structure, read back from its database.
async fn real_pedigree() -> Run {
    let dir = temp_dir();
    let path = path_in(&dir, "pedigree.sqlite");
    let spec = Spec {
        name: "animal-recovery".into(),
        encoding: "tree".into(),
        runs: 1,
        population: 100,
        generations: 20,
        seed: 30,
        fail_rate: 0.03,
        mutation: 0.25,
        noise: 0.4,
    };
    synthetic::write_database(&path, &[spec]).await;
    let mut dataset = analysis::db::load_all(&[&path])
        .await
        .expect("the database");
    assert_eq!(dataset.runs.len(), 1);
    dataset.runs.remove(0)
}

/// The robots of a run in generation order (parents first), each with the indices of its parents.
struct Family {
    ids: Vec<i64>,
    generation: Vec<u32>,
    parents: Vec<Vec<usize>>,
    evaluated: Vec<bool>,
    /// Inbreeding coefficients from the tabular A.
    inbreeding: Vec<f64>,
}

impl Family {
    fn of(run: &Run) -> Family {
        let robots: Vec<_> = run.generations.iter().flatten().collect();
        let index: HashMap<i64, usize> =
            robots.iter().enumerate().map(|(k, r)| (r.id, k)).collect();
        let parents: Vec<Vec<usize>> = robots
            .iter()
            .map(|r| r.parents.iter().map(|p| index[p]).collect())
            .collect();
        let n = robots.len();
        // A by the tabular method, row by row: A_ij = (A_js + A_jd) / 2 for j < i, A_ii = 1 + A_sd / 2.
        let mut a = vec![0.0f64; n * n];
        for i in 0..n {
            for j in 0..i {
                let v = parents[i].iter().map(|&p| 0.5 * a[j * n + p]).sum::<f64>();
                a[i * n + j] = v;
                a[j * n + i] = v;
            }
            a[i * n + i] = 1.0
                + match parents[i][..] {
                    [s, d] => 0.5 * a[s * n + d],
                    _ => 0.0,
                };
        }
        Family {
            ids: robots.iter().map(|r| r.id).collect(),
            generation: robots.iter().map(|r| r.generation).collect(),
            evaluated: robots.iter().map(|r| r.status == Status::Ok).collect(),
            inbreeding: (0..n).map(|i| a[i * n + i] - 1.0).collect(),
            parents,
        }
    }

    /// One simulated trait: the records of the evaluated robots, in row order.
    fn simulate(&self, sigma2_a: f64, sigma2_e: f64, rng: &mut ChaCha12Rng) -> Vec<f64> {
        let mut a = vec![0.0; self.ids.len()];
        for k in 0..a.len() {
            a[k] = match self.parents[k][..] {
                [] => sigma2_a.sqrt() * normal(rng),
                [s, d] => {
                    let f = 0.5 * (self.inbreeding[s] + self.inbreeding[d]);
                    0.5 * (a[s] + a[d]) + (0.5 * sigma2_a * (1.0 - f)).sqrt() * normal(rng)
                }
                _ => panic!("the master breeds every child from two parents"),
            };
        }
        (0..a.len())
            .filter(|&k| self.evaluated[k])
            .map(|k| {
                let g = f64::from(self.generation[k]);
                a[k] + 0.4 * g.sin() + 0.05 * g + sigma2_e.sqrt() * normal(rng)
            })
            .collect()
    }
}

async fn recovers(h2: f64) {
    let run = real_pedigree().await;
    let family = Family::of(&run);
    assert_eq!(family.ids.len(), 2000);
    let mean_f = family.inbreeding.iter().sum::<f64>() / 2000.0;
    let pedigree = pedigree_of(&run).expect("the run's pedigree");
    let observations: Vec<Observation> = (0..family.ids.len())
        .filter(|&k| family.evaluated[k])
        .map(|k| Observation {
            animal: family.ids[k] as u64,
            levels: vec![family.generation[k]],
        })
        .collect();
    let mut model = AnimalModel::new(&pedigree, &observations, &["generation"]).expect("a model");
    let counts = model.counts();
    assert_eq!((counts.animals, counts.base_animals), (2000, 100));
    assert!(counts.records < 2000, "failed evaluations have no record");

    let label = format!("{h2}");
    let (mut sum, mut sum_sq, mut covered, mut se_sum) = (0.0, 0.0, 0, 0.0);
    for k in 0..SIMULATIONS {
        let mut rng = stream(30, &["animal recovery", &label, &k.to_string()]);
        let y = family.simulate(h2, 1.0 - h2, &mut rng);
        let fit = model.fit(&y).expect("a fit");
        let Outcome::Estimated(e) = fit.outcome else {
            panic!("simulation {k}: {:?}", fit.outcome)
        };
        sum += e.h2;
        sum_sq += e.h2 * e.h2;
        covered += usize::from(e.interval.covers(h2));
        se_sum += e.se.unwrap_or(f64::NAN);
    }
    let n = SIMULATIONS as f64;
    let mean = sum / n;
    let sd = (sum_sq / n - mean * mean).sqrt() * (n / (n - 1.0)).sqrt();
    let coverage = covered as f64 / n;
    let mean_se = se_sum / n;
    eprintln!(
        "h² = {h2}: mean estimate {mean:.4} (bias {:+.4}, its SE {:.4}), SD {sd:.4}, mean SE {mean_se:.4}, \
         coverage {coverage:.3} over {SIMULATIONS} simulations; {} animals, {} records, mean F {mean_f:.4}",
        mean - h2,
        sd / n.sqrt(),
        counts.animals,
        counts.records,
    );
    assert!((mean - h2).abs() < 0.03, "h² = {h2}: mean estimate {mean}");
    assert!(
        (0.90..=0.98).contains(&coverage),
        "h² = {h2}: the 95 % intervals cover the truth {coverage} of the time"
    );
    // The curvature SE describes the spread of the estimates (loosely: the SD is itself estimated).
    assert!(
        (mean_se / sd - 1.0).abs() < 0.25,
        "h² = {h2}: mean SE {mean_se} vs SD {sd}"
    );
}

#[tokio::test]
async fn a_heritability_of_0_2_is_recovered() {
    recovers(0.2).await;
}

#[tokio::test]
async fn a_heritability_of_0_5_is_recovered() {
    recovers(0.5).await;
}

#[tokio::test]
async fn a_heritability_of_0_8_is_recovered() {
    recovers(0.8).await;
}
