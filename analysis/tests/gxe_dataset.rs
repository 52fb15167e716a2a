//! The published dataset of the G×E study (`docs/study/gxe/data/`) reads back into its runs: Falconer's
//! cross-environment r_G computed from it is the committed report's table to the last digit, and the bivariate
//! animal model's r_G are those docs/study-gxe.md gives (its r_G table).

use analysis::Trait;
use analysis::db::read_published;
use analysis::stats::animal::Inheritance;
use analysis::stats::bootstrap::BootstrapConfig;
use analysis::study::bivariate::animal_cross_environment;
use analysis::study::environments::cross_environment;
use analysis::study::genetic_correlations::Generations;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

fn gxe() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/study/gxe")
}

/// The committed report's table of Falconer's r_G: (encoding, trait, x, y) → (r, low, high).
fn committed() -> HashMap<(String, String, String, String), [f64; 3]> {
    let text =
        std::fs::read_to_string(gxe().join("tables/cross_environment_correlations.csv")).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    lines
        .map(|l| {
            // The quoted text columns (with commas) come after the numbers read here.
            let f: Vec<&str> = l.split(',').collect();
            let key = ["encoding", "trait", "environment_x", "environment_y"]
                .map(|c| f[column(c)].to_string());
            let value = ["r_g", "ci_low", "ci_high"].map(|c| f[column(c)].parse::<f64>().unwrap());
            (
                (
                    key[0].clone(),
                    key[1].clone(),
                    key[2].clone(),
                    key[3].clone(),
                ),
                value,
            )
        })
        .collect()
}

/// docs/study-gxe.md's animal-model r_G [interval] of each trait, encoding and pair of grounds.
const DOCUMENTED: [(&str, &str, &str, &str, f64, f64, f64); 18] = [
    ("tree", "speed", "flat", "slope", 0.79, 0.71, 0.87),
    ("tree", "speed", "flat", "rough", 0.82, 0.76, 0.88),
    ("tree", "speed", "slope", "rough", 0.69, 0.59, 0.77),
    ("lsystem", "speed", "flat", "slope", 0.95, 0.90, 1.0),
    ("lsystem", "speed", "flat", "rough", 0.98, 0.95, 1.0),
    ("lsystem", "speed", "slope", "rough", 0.96, 0.89, 1.0),
    ("tree", "balance", "flat", "slope", 0.97, 0.93, 1.0),
    ("tree", "balance", "flat", "rough", 0.76, 0.70, 0.81),
    ("tree", "balance", "slope", "rough", 0.81, 0.74, 0.87),
    ("lsystem", "balance", "flat", "slope", 0.98, 0.94, 1.0),
    ("lsystem", "balance", "flat", "rough", 0.99, 0.97, 1.0),
    ("lsystem", "balance", "slope", "rough", 0.98, 0.94, 1.0),
    ("hybrid", "speed", "flat", "slope", 0.89, 0.81, 0.96),
    ("hybrid", "speed", "flat", "rough", 0.88, 0.81, 0.94),
    ("hybrid", "speed", "slope", "rough", 0.82, 0.73, 0.90),
    ("hybrid", "balance", "flat", "slope", 0.89, 0.85, 0.93),
    ("hybrid", "balance", "flat", "rough", 0.75, 0.69, 0.80),
    ("hybrid", "balance", "slope", "rough", 0.73, 0.66, 0.79),
];

#[test]
fn the_gxe_dataset_gives_the_reports_falconer_table_and_the_documented_animal_model() {
    let data = gxe().join("data");
    let dataset = read_published(
        &data.join("gxe-study.csv.gz"),
        Some(&data.join("gxe-study-environments.csv.gz")),
    )
    .unwrap();
    assert_eq!(dataset.runs.len(), 30, "three encodings of ten runs");
    assert_eq!(dataset.environment_names(), ["flat", "slope", "rough"]);
    assert!(
        dataset
            .runs
            .iter()
            .all(|r| r.complete_generations() == 2 && r.fitness == "speed")
    );
    let traits = [Trait::SPEED, "balance".parse().unwrap()];

    let falconer = cross_environment(
        &dataset,
        &traits,
        Generations::First,
        &BootstrapConfig::default(),
    );
    let committed = committed();
    let mut compared = 0;
    for c in &falconer {
        for p in &c.pairs {
            let key = (
                c.encoding.clone(),
                c.trait_.name().to_string(),
                p.x.clone(),
                p.y.clone(),
            );
            let [r, low, high] = committed[&key];
            let (l, h) = p.interval.unwrap();
            for (ours, report) in [(p.r.unwrap(), r), (l, low), (h, high)] {
                assert!(
                    (ours - report).abs() <= 1e-12,
                    "{key:?}: {ours} vs {report}"
                );
            }
            compared += 1;
        }
    }
    assert_eq!(compared, 18);

    let animal =
        animal_cross_environment(&dataset, &traits, Inheritance::Mendelian, |_| {}).unwrap();
    assert_eq!(animal.len(), 18);
    for (encoding, t, x, y, r, low, high) in DOCUMENTED {
        let a = animal
            .iter()
            .find(|a| a.encoding == encoding && a.trait_.name() == t && a.x == x && a.y == y)
            .unwrap();
        assert_eq!(a.records, 2000);
        let (l, h) = a.interval().unwrap();
        for (ours, documented) in [(a.r().unwrap(), r), (l, low), (h, high)] {
            assert!(
                (ours - documented).abs() <= 0.005 + 1e-9,
                "{encoding} {t} {x}–{y}: {ours:.4} where docs/study-gxe.md has {documented}"
            );
        }
        // Bold in the table exactly when the interval is wholly below 1.
        assert_eq!(a.clearly_below_one(), high < 1.0, "{encoding} {t} {x}–{y}");
    }
}

/// `analysis report --dataset` reports a published dataset without its databases: the same Falconer table
/// the databases' report has, the bivariate animal model beside it, no robot pictures or simulations, and a
/// runs appendix that says what the tables do not hold. A dataset it cannot read leaves nothing behind.
#[test]
fn a_published_dataset_is_reported_without_its_databases() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("report");
    let data = gxe().join("data");
    let report = |individuals: &Path, out: &Path| {
        std::process::Command::new(env!("CARGO_BIN_EXE_analysis"))
            .args(["report", "--dataset"])
            .arg(individuals)
            .arg("--environments")
            .arg(data.join("gxe-study-environments.csv.gz"))
            .arg("--out")
            .arg(out)
            .args([
                "--trait",
                "speed",
                "--trait",
                "balance",
                "--bootstrap",
                "200",
            ])
            .output()
            .unwrap()
    };
    let o = report(&data.join("gxe-study.csv.gz"), &out);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text =
        std::fs::read_to_string(out.join("tables/cross_environment_correlations.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let expected = committed();
    let mut compared = 0;
    for line in text.lines().skip(1) {
        let f: Vec<&str> = line.split(',').collect();
        let key = ["encoding", "trait", "environment_x", "environment_y"]
            .map(|c| f[column(c)].to_string());
        let key = (
            key[0].clone(),
            key[1].clone(),
            key[2].clone(),
            key[3].clone(),
        );
        // The point estimate does not depend on the bootstrap; the committed report's is the databases'.
        assert_eq!(
            f[column("r_g")].parse::<f64>().unwrap(),
            expected[&key][0],
            "{key:?}"
        );
        assert!(
            f[column("animal_r_g")]
                .parse::<f64>()
                .is_ok_and(f64::is_finite),
            "{line}"
        );
        compared += 1;
    }
    assert_eq!(compared, 18);
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("read from a published dataset"), "no caveat");
    assert!(md.contains("h² by the animal model over the whole pedigree in each environment"));
    assert!(!out.join("gallery").exists() && !out.join("replays").exists());

    let missing = dir.path().join("missing");
    let o = report(&dir.path().join("no-such.csv.gz"), &missing);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && o.status.code() != Some(101), "{err}");
    assert!(err.contains("no-such.csv.gz"), "{err}");
    assert!(!missing.exists(), "a report of nothing was started");
}
