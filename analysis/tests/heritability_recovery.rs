//! Heritability recovers a known slope from synthetic pairs, and its bootstrap interval has about the
//! coverage it claims.

use analysis::stats::bootstrap::BootstrapConfig;
use analysis::stats::heritability::{Heritability, Pair, estimate};
use analysis::stats::seed::stream;
use rand::RngExt;
use rand_chacha::ChaCha12Rng;

fn normal(rng: &mut ChaCha12Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// `n` pairs with offspring = 0.6 * midparent + noise; midparents are means of two normal parents.
fn synthetic_pairs(n: usize, slope: f64, rng: &mut ChaCha12Rng) -> Vec<Pair> {
    (0..n)
        .map(|_| {
            let midparent = (3.0 + normal(rng) + 3.0 + normal(rng)) / 2.0;
            Pair {
                midparent,
                offspring: 1.0 + slope * midparent + 0.5 * normal(rng),
            }
        })
        .collect()
}

#[test]
fn a_known_slope_is_recovered_within_its_interval() {
    let mut data = stream(1, &["recovery data"]);
    let pairs = synthetic_pairs(3000, 0.6, &mut data);
    let config = BootstrapConfig::default();
    let h = estimate(
        &pairs,
        Some((&config, &mut stream(1, &["recovery bootstrap"]))),
    );
    let Heritability::Defined(e) = h else {
        panic!("{h:?}")
    };
    let ci = e.ci.expect("an interval");
    assert!(ci.lower < 0.6 && 0.6 < ci.upper, "{e:?}");
    // Var(midparent) = 1/2 and noise sd 0.5 give SE = 0.5 / sqrt(3000 * 0.5) = 0.0129.
    assert!((e.fit.slope_se - 0.0129).abs() < 0.0013, "{e:?}");
    assert!((e.h2() - 0.6).abs() < 4.0 * e.fit.slope_se, "{e:?}");
    // The percentile interval of a well-behaved slope is close to +-1.96 SE.
    let width = ci.upper - ci.lower;
    assert!(
        (width / (2.0 * 1.96 * e.fit.slope_se) - 1.0).abs() < 0.15,
        "{e:?}"
    );
    assert_eq!(e.fit.n, 3000);
}

#[test]
fn the_interval_covers_the_true_slope_about_95_percent_of_the_time() {
    let trials = 200;
    let config = BootstrapConfig {
        replicates: 300,
        ..BootstrapConfig::default()
    };
    let mut covered = 0;
    let mut se_covered = 0;
    for trial in 0..trials {
        let label = trial.to_string();
        let pairs = synthetic_pairs(100, 0.6, &mut stream(2, &["coverage data", &label]));
        let h = estimate(
            &pairs,
            Some((&config, &mut stream(2, &["coverage bootstrap", &label]))),
        );
        let Heritability::Defined(e) = h else {
            panic!("{h:?}")
        };
        let ci = e.ci.expect("an interval");
        covered += usize::from(ci.lower <= 0.6 && 0.6 <= ci.upper);
        se_covered += usize::from((e.h2() - 0.6).abs() <= 1.96 * e.fit.slope_se);
    }
    let share = covered as f64 / trials as f64;
    let se_share = se_covered as f64 / trials as f64;
    eprintln!("coverage over {trials} trials: bootstrap {share}, normal theory {se_share}");
    assert!((0.90..=0.99).contains(&share), "bootstrap coverage {share}");
    assert!(
        (0.90..=0.99).contains(&se_share),
        "normal-theory coverage {se_share}"
    );
}
