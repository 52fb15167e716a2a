//! Falconer's parent-offspring estimator recovers a known genetic correlation. Two traits X and Y carry
//! correlated additive breeding values (h²_X = 0.5, h²_Y = 0.4, r_A = 0.6) and environmental deviations
//! correlated the other way (r_E = −0.3, so the phenotypic correlation, about 0.1, is far from r_A); runs are
//! bred with the master's structure (size-2 tournaments on a fitness with genetics of its own, two parents per
//! child, a few failed evaluations), and each child's breeding values are its parents' mean plus Mendelian
//! sampling of half the genetic covariance.
//!
//! 200 data sets of 5 runs × 100 robots, generation 1 on 0, and 100 of 2 runs × 6 generations pooled: the mean
//! estimate is within 0.05 of r_A (measured: +0.02, the ratio's small-sample bias) and the 95 % bootstrap
//! intervals cover it at least 85 % of the time (measured: 90 % and 87 %, short of 95 %; resampling whole
//! first-parent families instead does not close the gap, analysis/README.md).

mod common;

use analysis::Dataset;
use analysis::stats::bootstrap::BootstrapConfig;
use analysis::stats::seed::stream;
use analysis::study::genetic_correlations::{Generations, correlation_matrices};
use analysis::{Run, Trait};
use common::breeding::{Breeding, cholesky, correlated};

const R_A: f64 = 0.6;
const X: Trait = Trait::PAPER[0];
const Y: Trait = Trait::PAPER[5];

fn runs(label: &str, runs: u32, generations: usize) -> Vec<Run> {
    let (hx, hy): (f64, f64) = (0.5, 0.4);
    let gxy = R_A * (hx * hy).sqrt();
    let genetic = cholesky(&[vec![hx, gxy, 0.0], vec![gxy, hy, 0.0], vec![0.0, 0.0, 0.5]]);
    let exy = -0.3 * ((1.0 - hx) * (1.0 - hy)).sqrt();
    let environment = cholesky(&[
        vec![1.0 - hx, exy, 0.0],
        vec![exy, 1.0 - hy, 0.0],
        vec![0.0, 0.0, 0.5],
    ]);
    let phenotype = move |a: &[f64], rng: &mut _| {
        let e = correlated(&environment, 1.0, rng);
        let mut t = [None; Trait::COUNT];
        t[X.index()] = Some(a[0] + e[0]);
        t[Y.index()] = Some(a[1] + e[1]);
        let fitness = a[2] + e[2];
        t[Trait::FITNESS.index()] = Some(fitness);
        t[Trait::SPEED.index()] = Some(fitness);
        t
    };
    let breeding = Breeding {
        population: 100,
        generations,
        fail_rate: 0.02,
        genetic: &genetic,
        adjust: &|_| {},
        phenotype: &phenotype,
    };
    (0..runs)
        .map(|k| breeding.run("tree", k, &mut stream(32, &[label, &k.to_string()])))
        .collect()
}

fn recovers(generations: Generations, sets: usize, runs_per_set: u32, length: usize) {
    let config = BootstrapConfig {
        replicates: 250,
        ..BootstrapConfig::default()
    };
    let (mut sum, mut covered, mut records) = (0.0, 0, 0);
    for set in 0..sets {
        let label = format!("genetic correlation {generations:?} {set}");
        let dataset = Dataset {
            runs: runs(&label, runs_per_set, length),
        };
        let matrices = correlation_matrices(&dataset, &[X, Y, Trait::SPEED], generations, &config);
        assert_eq!(matrices.len(), 1);
        let m = &matrices[0];
        assert_eq!(m.pairs.len(), 3);
        records += m.records;
        let p = m.pair(X.name(), Y.name()).expect("the pair");
        let r = p.r.unwrap_or_else(|| panic!("set {set}: {p:?}"));
        sum += r;
        let (low, high) = (
            p.ci_low.expect("an interval"),
            p.ci_high.expect("an interval"),
        );
        covered += usize::from(low <= R_A && R_A <= high);
    }
    let n = sets as f64;
    let mean = sum / n;
    let coverage = covered as f64 / n;
    eprintln!(
        "{generations:?}: r_A = {R_A}: mean estimate {mean:.4}, coverage {coverage:.3} over {sets} data sets \
         of {} offspring",
        records / sets
    );
    assert!((mean - R_A).abs() < 0.05, "mean estimate {mean}");
    assert!(
        (0.85..=0.99).contains(&coverage),
        "the 95 % intervals cover r_A {coverage} of the time"
    );
}

#[test]
fn a_genetic_correlation_is_recovered_from_generation_1_on_0() {
    recovers(Generations::First, 200, 5, 2);
}

#[test]
fn a_genetic_correlation_is_recovered_from_every_generation() {
    recovers(Generations::All, 100, 2, 6);
}

#[test]
fn a_trait_without_heritable_variance_is_not_estimable_and_says_why() {
    // Fitness (= speed) has breeding values, but Y's are zero, so its parent-offspring covariance is noise
    // around 0: with one small run it is at or below zero for some seed; find one and check the message.
    let genetic = cholesky(&[vec![0.5, 0.0], vec![0.0, 0.5]]);
    let phenotype = |a: &[f64], rng: &mut _| {
        let mut t = [None; Trait::COUNT];
        t[Trait::SPEED.index()] = Some(a[0] + common::breeding::normal(rng));
        t[Trait::FITNESS.index()] = t[Trait::SPEED.index()];
        t[Y.index()] = Some(common::breeding::normal(rng));
        t
    };
    let breeding = Breeding {
        population: 30,
        generations: 2,
        fail_rate: 0.0,
        genetic: &genetic,
        adjust: &|_| {},
        phenotype: &phenotype,
    };
    let config = BootstrapConfig {
        replicates: 100,
        ..BootstrapConfig::default()
    };
    let found = (0..50).find_map(|k| {
        let run = breeding.run("tree", 0, &mut stream(33, &[&k.to_string()]));
        let m = correlation_matrices(
            &Dataset { runs: vec![run] },
            &[Trait::SPEED, Y],
            Generations::First,
            &config,
        );
        let p = m[0].pairs[0].clone();
        (p.cov_yy <= 0.0).then_some(p)
    });
    let p = found.expect("a seed where Y's covariance is not positive");
    assert_eq!((p.r, p.ci_low, p.ci_high), (None, None, None));
    assert!(
        p.note.starts_with(&format!(
            "not estimable: the midparent-offspring covariance of {} is",
            Y.name()
        )) && p.note.ends_with("(≤ 0: no heritable variance detected)"),
        "{}",
        p.note
    );
}
