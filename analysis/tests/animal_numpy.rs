//! The animal model agrees with an independent dense REML in numpy (tests/data/animal_reference.py, which
//! builds A by the tabular method and writes the likelihood on V = σ²_A Z A Z' + σ²_E I) on three pedigrees
//! of 148 to 2,000 animals: one deeply inbred with selfing, two runs pooled, and twenty generations of our
//! breeding structure. The fixtures and the expected answers are committed; to make them again run
//! `python3 animal_reference.py` in tests/data (its docstring says how to get numpy and scipy).

use analysis::stats::animal::{AnimalModel, Observation, Pedigree, PedigreeRecord};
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

/// (observations, values) with generation, and run when pooled, as the fixed factors.
fn records(csv: &str, pooled: bool) -> (Vec<Observation>, Vec<f64>) {
    let mut obs = Vec::new();
    let mut y = Vec::new();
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
        y.push(f[3].parse().expect("a value"));
    }
    (obs, y)
}

fn number(v: &Value, key: &str) -> f64 {
    v[key]
        .as_f64()
        .unwrap_or_else(|| panic!("{key} in animal_expected.json"))
}

fn check_case(name: &str, pedigree_csv: &str, records_csv: &str, expected: &Value) {
    let e = &expected[name];
    let pooled = e["pooled"].as_bool().expect("pooled");
    let p = Pedigree::new(&pedigree(pedigree_csv)).expect("a valid pedigree");

    // Inbreeding by Meuwissen & Luo against the diagonal of the tabular A, and log|A| from D.
    let f_sum: f64 = p.inbreeding().iter().sum();
    assert!(
        (f_sum - number(e, "inbreeding_sum")).abs() < 1e-9,
        "{name}: ΣF {f_sum}"
    );
    let f_max = p.inbreeding().iter().copied().fold(0.0, f64::max);
    assert!(
        (f_max - number(e, "inbreeding_max")).abs() < 1e-12,
        "{name}: max F {f_max}"
    );
    if let Some(each) = e["inbreeding"].as_object() {
        for (id, f) in each {
            let k = p.position(id.parse().unwrap()).expect("an animal");
            let ours = p.inbreeding()[k];
            assert!(
                (ours - f.as_f64().unwrap()).abs() < 1e-12,
                "{name}: F of {id}: {ours} vs {f}"
            );
        }
    }
    let log_det = p.log_det_a();
    assert!(
        (log_det - number(e, "log_det_a")).abs() < 1e-8 * log_det.abs(),
        "{name}: log|A| {log_det}"
    );

    let (obs, y) = records(records_csv, pooled);
    let factors: &[&str] = if pooled {
        &["generation", "run"]
    } else {
        &["generation"]
    };
    let mut model = AnimalModel::new(&p, &obs, factors).expect("a model");
    let counts = model.counts();
    assert_eq!(counts.animals as f64, number(e, "animals"), "{name}");
    assert_eq!(counts.records as f64, number(e, "records"), "{name}");
    assert_eq!(
        counts.base_animals as f64,
        number(e, "base_animals"),
        "{name}"
    );
    assert_eq!(
        counts.fixed_effects as f64,
        number(e, "fixed_effects"),
        "{name}"
    );

    // The likelihood itself, point by point: the sparse equations against the dense V.
    for point in e["profile_at"].as_array().expect("profile_at") {
        let (h2, numpy) = (point[0].as_f64().unwrap(), point[1].as_f64().unwrap());
        let ours = model.log_likelihood(&y, h2).unwrap().expect("estimable");
        assert!(
            (ours - numpy).abs() < 1e-7 * numpy.abs(),
            "{name}: ℓ({h2}) ours {ours}, numpy {numpy}"
        );
    }

    let fit = model.fit(&y).expect("a fit");
    let ours = fit.outcome.estimate().expect("an estimate");
    let h2 = number(e, "h2");
    let sigma2_a = number(e, "sigma2_a");
    let [low, high] = [
        e["interval"][0].as_f64().unwrap(),
        e["interval"][1].as_f64().unwrap(),
    ];
    eprintln!(
        "{name}: h² ours {:.6} numpy {h2:.6} (Δ {:.1e}), σ²_A ours {:.6} numpy {sigma2_a:.6} (Δ {:.1e}), \
         interval ours [{:.4}, {:.4}] numpy [{low:.4}, {high:.4}], SE ours {:.5} numpy {:.5}, {} evaluations",
        ours.h2,
        (ours.h2 - h2).abs(),
        ours.sigma2_a,
        (ours.sigma2_a - sigma2_a).abs(),
        ours.interval.lower,
        ours.interval.upper,
        ours.se.unwrap_or(f64::NAN),
        number(e, "se_delta_method"),
        ours.evaluations,
    );
    // The bar: within 0.01.
    assert!(
        (ours.h2 - h2).abs() < 0.01,
        "{name}: h² {} vs {h2}",
        ours.h2
    );
    assert!(
        (ours.sigma2_a - sigma2_a).abs() < 0.01 * sigma2_a.max(1.0),
        "{name}: σ²_A {} vs {sigma2_a}",
        ours.sigma2_a
    );
    // What both optimisers reach on one smooth function is far closer; a looser agreement would mean a
    // search that stops early.
    assert!(
        (ours.h2 - h2).abs() < 1e-4,
        "{name}: h² {} vs {h2}",
        ours.h2
    );
    assert!(
        (ours.log_likelihood - number(e, "log_likelihood")).abs() < 1e-6,
        "{name}: ℓ̂ {} vs {}",
        ours.log_likelihood,
        number(e, "log_likelihood")
    );
    assert!(
        (ours.sigma2_e - number(e, "sigma2_e")).abs() < 1e-3 * number(e, "sigma2_e"),
        "{name}: σ²_E"
    );
    assert!(
        (ours.interval.lower - low).abs() < 1e-3,
        "{name}: lower end {}",
        ours.interval.lower
    );
    assert!(
        (ours.interval.upper - high).abs() < 1e-3,
        "{name}: upper end {}",
        ours.interval.upper
    );
    // SE from the profile's curvature against the 2 × 2 observed information of (σ²_A, σ²_E).
    let se = ours.se.expect("an interior maximum has an SE");
    let numpy_se = number(e, "se_delta_method");
    assert!(
        (se / numpy_se - 1.0).abs() < 0.01,
        "{name}: SE {se} vs {numpy_se}"
    );
}

#[test]
fn the_animal_model_agrees_with_dense_reml_in_numpy() {
    let expected: Value = serde_json::from_str(include_str!("data/animal_expected.json"))
        .expect("animal_expected.json");
    check_case(
        "inbred",
        include_str!("data/animal_inbred_pedigree.csv"),
        include_str!("data/animal_inbred_records.csv"),
        &expected,
    );
    check_case(
        "runs",
        include_str!("data/animal_runs_pedigree.csv"),
        include_str!("data/animal_runs_records.csv"),
        &expected,
    );
    check_case(
        "large",
        include_str!("data/animal_large_pedigree.csv"),
        include_str!("data/animal_large_records.csv"),
        &expected,
    );
}
