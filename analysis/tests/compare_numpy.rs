//! The difference of h² between two encodings, its bootstrap interval and its permutation p-value agree
//! with numpy's independent computation on the data in tests/data (made and answered by
//! tests/data/compare_reference.py); the interval also agrees with the normal-theory one from the slopes'
//! standard errors, and a case with exact lines gives the known difference with no spread.

use analysis::stats::bootstrap::BootstrapConfig;
use analysis::stats::compare::{Verdict, compare};
use analysis::stats::heritability::Pair;

/// The pairs of encoding `a` and of `b`, one list per run.
fn runs_of_both() -> (Vec<Vec<Pair>>, Vec<Vec<Pair>>) {
    let (mut a, mut b): (Vec<Vec<Pair>>, Vec<Vec<Pair>>) = (Vec::new(), Vec::new());
    for line in include_str!("data/compare_pairs.csv").lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let side = if f[0] == "a" { &mut a } else { &mut b };
        let run: usize = f[1].parse().unwrap();
        if side.len() <= run {
            side.resize(run + 1, Vec::new());
        }
        side[run].push(Pair {
            midparent: f[2].parse().unwrap(),
            offspring: f[3].parse().unwrap(),
        });
    }
    (a, b)
}

fn expected(key: &str) -> f64 {
    let v: serde_json::Value =
        serde_json::from_str(include_str!("data/compare_expected.json")).unwrap();
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} in compare_expected.json"))
}

#[test]
fn the_difference_its_interval_and_its_p_value_match_numpy() {
    let (a, b) = runs_of_both();
    let config = BootstrapConfig {
        replicates: 4000,
        level: 0.95,
        seed: 1,
    };
    let c = compare(&a, &b, &config, &["compare-numpy"]).unwrap();
    for (what, ours, numpy) in [
        ("h² of a", c.h2_a, expected("h2_a")),
        ("h² of b", c.h2_b, expected("h2_b")),
        ("difference", c.difference, expected("difference")),
        (
            "within-run difference",
            c.within_run_difference,
            expected("within_run_difference"),
        ),
    ] {
        assert!(
            (ours - numpy).abs() < 1e-10,
            "{what}: ours {ours}, numpy {numpy}"
        );
    }
    // Two Monte Carlo estimates of the same quantiles and tail probability (4,000 and 20,000 draws): their
    // standard errors are a few thousandths, far inside these bounds.
    let width = expected("ci_high") - expected("ci_low");
    for (what, ours, numpy) in [
        ("lower end", c.interval.lower, expected("ci_low")),
        ("upper end", c.interval.upper, expected("ci_high")),
    ] {
        assert!(
            (ours - numpy).abs() < 0.05 * width,
            "{what}: ours {ours}, numpy {numpy}"
        );
    }
    assert!(
        (c.p_value - expected("p_value")).abs() < 0.025,
        "p: ours {}, numpy {}",
        c.p_value,
        expected("p_value")
    );
    // The normal-theory interval of two independent slopes: close, not equal (it ignores the runs).
    for (ours, normal) in [
        (c.interval.lower, expected("normal_ci_low")),
        (c.interval.upper, expected("normal_ci_high")),
    ] {
        assert!(
            (ours - normal).abs() < 0.2 * width,
            "ours {ours}, normal {normal}"
        );
    }
}

#[test]
fn exact_lines_give_their_difference_with_no_spread() {
    // Offspring = 0.8 midparent in every run of a and 0.3 midparent in every run of b: every resample
    // and every fit gives those slopes exactly.
    let line = |slope: f64, shift: f64| -> Vec<Pair> {
        (0..12)
            .map(|i| {
                let midparent = shift + f64::from(i) * 0.25;
                Pair {
                    midparent,
                    offspring: 1.0 + slope * midparent,
                }
            })
            .collect()
    };
    let a = vec![line(0.8, 0.0), line(0.8, 2.0)];
    let b = vec![line(0.3, 1.0), line(0.3, -1.0), line(0.3, 0.5)];
    let config = BootstrapConfig {
        replicates: 500,
        level: 0.95,
        seed: 3,
    };
    let c = compare(&a, &b, &config, &["exact"]).unwrap();
    assert!((c.difference - 0.5).abs() < 1e-12, "{c:?}");
    assert!(
        (c.interval.lower - 0.5).abs() < 1e-9 && (c.interval.upper - 0.5).abs() < 1e-9,
        "{c:?}"
    );
    assert_eq!(c.verdict, Verdict::AHigher);
    // Only a reshuffle that keeps every pair on its own side is as extreme as the data.
    assert!(c.p_value < 0.01, "{c:?}");
}
