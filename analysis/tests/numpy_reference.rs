//! The statistics agree with numpy on the data in tests/data (made and answered by tests/data/reference.py).

use analysis::stats::diversity::{MinMax, space_diversity, trait_diversity};
use analysis::stats::ols;
use analysis::stats::summary::Band;

fn read_csv(text: &str) -> Vec<Vec<f64>> {
    text.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            l.split(',')
                .map(|v| v.trim().parse().expect("a number"))
                .collect()
        })
        .collect()
}

fn close(what: &str, ours: f64, numpy: f64) {
    let tolerance = 1e-10 * numpy.abs().max(1.0);
    assert!(
        (ours - numpy).abs() <= tolerance,
        "{what}: ours {ours}, numpy {numpy}"
    );
}

#[test]
fn regression_quantiles_and_diversity_match_numpy() {
    let expected: serde_json::Value =
        serde_json::from_str(include_str!("data/expected.json")).expect("expected.json");
    let get = |k: &str| {
        expected[k]
            .as_f64()
            .unwrap_or_else(|| panic!("{k} in expected.json"))
    };
    let pairs = read_csv(include_str!("data/pairs.csv"));
    let x: Vec<f64> = pairs.iter().map(|r| r[0]).collect();
    let y: Vec<f64> = pairs.iter().map(|r| r[1]).collect();
    assert_eq!(x.len() as f64, get("n"));

    let fit = ols::fit(&x, &y).expect("a fit");
    close("slope", fit.slope, get("slope"));
    close("intercept", fit.intercept, get("intercept"));
    close("slope standard error", fit.slope_se, get("slope_se"));
    close("R squared", fit.r_squared.expect("R^2"), get("r_squared"));

    let b = Band::of(&y).expect("a band");
    close("first quartile", b.q1, get("offspring_q1"));
    close("median", b.median, get("offspring_median"));
    close("third quartile", b.q3, get("offspring_q3"));
    close(
        "trait diversity",
        trait_diversity(&y).expect("diversity"),
        get("offspring_diversity"),
    );

    let population = read_csv(include_str!("data/population.csv"));
    let scales: Vec<MinMax> = (0..3)
        .map(|k| MinMax::fit(population.iter().map(|r| r[k])).expect("a range"))
        .collect();
    let points: Vec<Vec<f64>> = population
        .iter()
        .map(|r| r.iter().zip(&scales).map(|(v, s)| s.apply(*v)).collect())
        .collect();
    close(
        "trait-space diversity",
        space_diversity(&points).expect("diversity"),
        get("population_space_diversity"),
    );
}
