//! Realised heritability recovers a known h² from selection. Runs are bred with the master's structure
//! (size-2 tournaments on fitness, two parents per child, a few failed evaluations) on one additive breeding
//! value a per robot: a base robot's a ~ N(0, σ²_A), a child's the mean of its parents' plus Mendelian sampling
//! N(0, σ²_A / 2), fitness = a + e with e ~ N(0, σ²_E). Each generation's breeding values are rescaled about
//! their mean to variance σ²_A, which keeps the mean (so the response) and holds h² at its starting value:
//! without it selection would shrink σ²_A (the Bulmer effect) and the realised h² would have no single true
//! value to recover.
//!
//! 200 runs of 16 generations × 100 at h² = 0.3 and at 0.6: the mean per-run estimate is within 0.03 of the
//! truth, the per-run 95 % intervals cover it 90–99 % of the time, the mean standard error is within 20 % of
//! the estimates' spread, and the pooled estimates of groups of five runs cover it 85–100 % of the time (40
//! groups only). The per-generation slope's interval covers it 90–99 % of the time too.

mod common;

use analysis::Dataset;
use analysis::stats::bootstrap::BootstrapConfig;
use analysis::stats::seed::stream;
use analysis::study::animal::Scope;
use analysis::study::realised::{RealisedRow, realised_rows};
use analysis::{Run, Trait};
use common::breeding::{Breeding, normal};

const RUNS: usize = 200;
const POOL: usize = 5;

fn runs(h2: f64) -> Vec<Run> {
    let genetic = vec![vec![h2.sqrt()]];
    let hold = |values: &mut [Vec<f64>]| {
        let n = values.len() as f64;
        let mean = values.iter().map(|v| v[0]).sum::<f64>() / n;
        let var = values.iter().map(|v| (v[0] - mean).powi(2)).sum::<f64>() / n;
        let scale = (h2 / var).sqrt();
        for v in values.iter_mut() {
            v[0] = mean + (v[0] - mean) * scale;
        }
    };
    let phenotype = |a: &[f64], rng: &mut _| {
        let mut t = [None; Trait::COUNT];
        t[Trait::FITNESS.index()] = Some(a[0] + (1.0 - h2).sqrt() * normal(rng));
        t
    };
    let breeding = Breeding {
        population: 100,
        generations: 16,
        fail_rate: 0.02,
        genetic: &genetic,
        adjust: &hold,
        phenotype: &phenotype,
    };
    let label = h2.to_string();
    (0..RUNS)
        .map(|k| {
            let mut rng = stream(31, &["realised recovery", &label, &k.to_string()]);
            breeding.run("tree", k as u32, &mut rng)
        })
        .collect()
}

fn covers(r: &RealisedRow, h2: f64) -> bool {
    r.ci_low.expect("an interval") <= h2 && h2 <= r.ci_high.expect("an interval")
}

fn recovers(h2: f64) {
    let all = runs(h2);
    let config = BootstrapConfig {
        // Only the paper's estimator beside it resamples; fewer resamples keep the test short.
        replicates: 100,
        ..BootstrapConfig::default()
    };
    let mut estimates = Vec::new();
    let (mut se_sum, mut drift_sum) = (0.0, 0.0);
    let mut covered = 0;
    let mut per_generation_covered = 0;
    for run in &all {
        let dataset = Dataset {
            runs: vec![run.clone()],
        };
        let rows = realised_rows(&dataset, &config, None);
        assert_eq!(rows.len(), 1, "one run gives one row");
        let r = &rows[0];
        assert_eq!(r.generations, 15, "{r:?}");
        assert!(matches!(r.scope, Scope::Run { .. }));
        let h = r.h2.expect("an estimate");
        se_sum += r.se.unwrap();
        drift_sum += r.drift_variance.unwrap();
        estimates.push(h);
        covered += usize::from(covers(r, h2));
        let (b, se) = (r.h2_per_generation.unwrap(), r.se_per_generation.unwrap());
        per_generation_covered += usize::from((b - h2).abs() <= 1.96 * se);
    }
    let n = estimates.len() as f64;
    let mean = estimates.iter().sum::<f64>() / n;
    let sd = (estimates.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let coverage = covered as f64 / n;
    let per_generation = per_generation_covered as f64 / n;
    let mean_se = se_sum / n;

    let mut pooled_covered = 0;
    let mut pooled = Vec::new();
    for group in all.chunks(POOL) {
        let dataset = Dataset {
            runs: group.to_vec(),
        };
        let rows = realised_rows(&dataset, &config, None);
        let p = rows
            .iter()
            .find(|r| r.scope == Scope::Pooled { runs: POOL })
            .expect("a pooled row");
        assert_eq!(p.generations, 15 * POOL);
        pooled.push(p.h2.unwrap());
        pooled_covered += usize::from(covers(p, h2));
    }
    let groups = pooled.len() as f64;
    let pooled_mean = pooled.iter().sum::<f64>() / groups;
    let pooled_coverage = pooled_covered as f64 / groups;
    eprintln!(
        "h² = {h2}: per run mean {mean:.4} (bias {:+.4}, its SE {:.4}), SD {sd:.4}, mean SE {mean_se:.4}, \
         mean drift variance {:.5}, coverage {coverage:.3}, per-generation slope's coverage \
         {per_generation:.3} over {RUNS} runs; pooled by {POOL}: mean {pooled_mean:.4}, coverage \
         {pooled_coverage:.3} over {groups} groups",
        mean - h2,
        sd / n.sqrt(),
        drift_sum / n
    );
    assert!(
        (mean_se / sd - 1.0).abs() < 0.2,
        "h² = {h2}: mean SE {mean_se} vs SD {sd}"
    );
    assert!(
        (0.90..=0.99).contains(&per_generation),
        "h² = {h2}: per-generation intervals cover the truth {per_generation} of the time"
    );
    assert!((mean - h2).abs() < 0.03, "h² = {h2}: mean estimate {mean}");
    assert!(
        (0.90..=0.99).contains(&coverage),
        "h² = {h2}: per-run intervals cover the truth {coverage} of the time"
    );
    assert!(
        (0.85..=1.0).contains(&pooled_coverage),
        "h² = {h2}: pooled intervals cover the truth {pooled_coverage} of the time"
    );
    assert!(
        (pooled_mean - h2).abs() < 0.03,
        "h² = {h2}: pooled {pooled_mean}"
    );
}

#[test]
fn a_heritability_of_0_3_is_recovered_from_the_response_to_selection() {
    recovers(0.3);
}

#[test]
fn a_heritability_of_0_6_is_recovered_from_the_response_to_selection() {
    recovers(0.6);
}

#[test]
fn a_run_without_selection_or_with_too_few_generations_is_not_estimable() {
    // Fitness equal for everyone: tournaments pick at random and S is exactly zero.
    let genetic = vec![vec![0.5]];
    let flat = |_: &[f64], _: &mut _| {
        let mut t = [None; Trait::COUNT];
        t[Trait::FITNESS.index()] = Some(1.0);
        t
    };
    let breeding = Breeding {
        population: 20,
        generations: 6,
        fail_rate: 0.0,
        genetic: &genetic,
        adjust: &|_| {},
        phenotype: &flat,
    };
    let run = breeding.run("tree", 0, &mut stream(1, &["flat"]));
    let rows = realised_rows(
        &Dataset { runs: vec![run] },
        &BootstrapConfig::default(),
        None,
    );
    assert_eq!(rows[0].h2, None);
    assert_eq!(
        rows[0].note,
        "not estimable: the selection differential is zero in all 5 generations"
    );
    let short = Breeding {
        generations: 3,
        ..breeding
    };
    let run = short.run("tree", 0, &mut stream(1, &["short"]));
    let rows = realised_rows(
        &Dataset { runs: vec![run] },
        &BootstrapConfig::default(),
        None,
    );
    assert_eq!(rows[0].h2, None);
    assert_eq!(
        rows[0].note,
        "not estimable: 2 generations of selection with a response, at least 3 needed"
    );
    assert_eq!(rows[0].animal.note.as_deref(), Some("not computed"));
}
