//! The bivariate animal model agrees with an independent dense REML in numpy (tests/data/bivariate_reference.py,
//! which writes the likelihood on the full covariance G₀ ⊗ ZAZ' + R₀ ⊗ I of both traits' records and
//! maximises it over six parameters with scipy), on two pedigrees: two runs of four generations of 60
//! pooled (r_G 0.5), and one run of five generations of 80 (r_G 0.95, the interval reaching 1). The
//! fixtures and the expected answers are committed; to make them again run `python3 bivariate_reference.py`
//! in tests/data (its docstring says how to get numpy and scipy).

use analysis::stats::animal::{BivariateModel, Observation, Pedigree, PedigreeRecord};
use serde_json::Value;

fn parse_id(field: &str) -> Option<u64> {
    (!field.trim().is_empty()).then(|| field.trim().parse().expect("an id"))
}

fn pedigree(csv: &str) -> Vec<PedigreeRecord> {
    csv.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|l| {
            let f: Vec<&str> = l.split(',').collect();
            PedigreeRecord {
                id: parse_id(f[0]).expect("an animal id"),
                sire: parse_id(f[1]),
                dam: parse_id(f[2]),
                sire_share: 0.5,
            }
        })
        .collect()
}

/// (observations, [y₁, y₂]) with generation, and run when pooled, as the fixed factors.
fn records(csv: &str, pooled: bool) -> (Vec<Observation>, [Vec<f64>; 2]) {
    let mut obs = Vec::new();
    let mut y = [Vec::new(), Vec::new()];
    for l in csv.lines().skip(1).filter(|l| !l.trim().is_empty()) {
        let f: Vec<&str> = l.split(',').collect();
        let generation: u32 = f[1].parse().expect("a generation");
        let run: u32 = f[2].parse().expect("a run");
        obs.push(Observation {
            animal: f[0].parse().expect("an id"),
            levels: if pooled {
                vec![generation, run]
            } else {
                vec![generation]
            },
        });
        y[0].push(f[3].parse().expect("a value"));
        y[1].push(f[4].parse().expect("a value"));
    }
    (obs, y)
}

fn number(v: &Value) -> f64 {
    v.as_f64().expect("a number in bivariate_expected.json")
}

fn matrix(v: &Value) -> [[f64; 2]; 2] {
    [0, 1].map(|i| [0, 1].map(|j| number(&v[i][j])))
}

fn check_case(name: &str, pedigree_csv: &str, records_csv: &str, expected: &Value) {
    let e = &expected[name];
    let pooled = e["pooled"].as_bool().expect("pooled");
    let p = Pedigree::new(&pedigree(pedigree_csv)).expect("a valid pedigree");
    let (obs, y) = records(records_csv, pooled);
    let factors: &[&str] = if pooled {
        &["generation", "run"]
    } else {
        &["generation"]
    };
    let mut model = BivariateModel::new(&p, &obs, factors).expect("a model");
    let counts = model.counts();
    assert_eq!(counts.animals as f64, number(&e["animals"]), "{name}");
    assert_eq!(counts.records as f64, number(&e["records"]), "{name}");
    assert_eq!(
        counts.fixed_effects as f64,
        number(&e["fixed_effects"]),
        "{name}"
    );
    let y = [y[0].as_slice(), y[1].as_slice()];

    // The likelihood point by point: canonical transformation and sparse equations against the dense V.
    for point in e["log_likelihood_at"].as_array().expect("points") {
        let (g, r, numpy) = (matrix(&point[0]), matrix(&point[1]), number(&point[2]));
        let ours = model.log_likelihood(y, g, r).expect("a likelihood");
        assert!(
            (ours - numpy).abs() < 1e-9 * numpy.abs(),
            "{name}: ℓ at {g:?}, {r:?}: ours {ours}, numpy {numpy}"
        );
    }

    let fit = model.fit(y).expect("a fit");
    let c = fit.correlation.expect("a genetic correlation");
    let (g, r) = (matrix(&e["genetic"]), matrix(&e["residual"]));
    let interval = [number(&e["interval"][0]), number(&e["interval"][1])];
    eprintln!(
        "{name}: r_G ours {:.6} numpy {:.6}, interval ours [{:.4}, {:.4}] numpy [{:.4}, {:.4}], ℓ̂ ours {:.8} \
         numpy {:.8}, {} factorisations",
        c.r,
        number(&e["r_g"]),
        c.interval.lower,
        c.interval.upper,
        interval[0],
        interval[1],
        fit.log_likelihood,
        number(&e["log_likelihood"]),
        fit.factorisations,
    );
    // The same maximum: both searches are converged far beyond what the data tell (measured: covariances
    // within 5e-7 of each other relative to their scale, r_G within 1e-7, the interval's ends within 1e-5,
    // the root finder's tolerance being 1e-4).
    assert!(
        (fit.log_likelihood - number(&e["log_likelihood"])).abs() < 1e-7,
        "{name}: ℓ̂ {} vs {}",
        fit.log_likelihood,
        number(&e["log_likelihood"])
    );
    let mut largest: f64 = 0.0;
    for i in 0..2 {
        for j in 0..2 {
            let scale = (g[i][i] * g[j][j]).sqrt().max((r[i][i] * r[j][j]).sqrt());
            largest = largest
                .max((fit.genetic[i][j] - g[i][j]).abs() / scale)
                .max((fit.residual[i][j] - r[i][j]).abs() / scale);
            assert!(
                (fit.genetic[i][j] - g[i][j]).abs() < 1e-5 * scale,
                "{name}: G₀[{i}][{j}] {} vs {}",
                fit.genetic[i][j],
                g[i][j]
            );
            assert!(
                (fit.residual[i][j] - r[i][j]).abs() < 1e-5 * scale,
                "{name}: R₀[{i}][{j}] {} vs {}",
                fit.residual[i][j],
                r[i][j]
            );
        }
    }
    eprintln!(
        "{name}: largest difference of a covariance {largest:.1e} (relative), of r_G {:.1e}, of the \
         interval's ends {:.1e} and {:.1e}, of ℓ_P(1) {:.1e}",
        (c.r - number(&e["r_g"])).abs(),
        (c.interval.lower - interval[0]).abs(),
        (c.interval.upper - interval[1]).abs(),
        (c.log_likelihood_at_one - number(&e["log_likelihood_at_one"])).abs(),
    );
    assert!(
        (c.r - number(&e["r_g"])).abs() < 1e-6,
        "{name}: r_G {} vs {}",
        c.r,
        number(&e["r_g"])
    );
    // The profile interval: the same ends, or the same end at ±1.
    assert_eq!(
        c.interval.reaches_one,
        e["reaches_one"].as_bool().unwrap(),
        "{name}"
    );
    assert_eq!(
        c.interval.reaches_minus_one,
        e["reaches_minus_one"].as_bool().unwrap(),
        "{name}"
    );
    for (ours, numpy) in [
        (c.interval.lower, interval[0]),
        (c.interval.upper, interval[1]),
    ] {
        assert!(
            (ours - numpy).abs() < 1e-4,
            "{name}: interval end {ours} vs {numpy}"
        );
    }
    assert!(
        (c.log_likelihood_at_one - number(&e["log_likelihood_at_one"])).abs() < 1e-7,
        "{name}: ℓ_P(1) {} vs {}",
        c.log_likelihood_at_one,
        number(&e["log_likelihood_at_one"])
    );
}

#[test]
fn the_bivariate_model_agrees_with_dense_reml_in_numpy() {
    let expected: Value = serde_json::from_str(include_str!("data/bivariate_expected.json"))
        .expect("bivariate_expected.json");
    check_case(
        "moderate",
        include_str!("data/bivariate_moderate_pedigree.csv"),
        include_str!("data/bivariate_moderate_records.csv"),
        &expected,
    );
    check_case(
        "high",
        include_str!("data/bivariate_high_pedigree.csv"),
        include_str!("data/bivariate_high_records.csv"),
        &expected,
    );
}
