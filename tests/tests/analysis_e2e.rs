//! The analysis reads a database the master really wrote (two local workers), with a fitness other than speed:
//! the report has every trait of the schema, the stored fitness is the configured trait, and analysis reads it
//! from the run instead of guessing.

mod support;

use analysis::db;
use analysis::report::{ReportOptions, write_report};
use analysis::stats::bootstrap::BootstrapConfig;
use support::run_two_workers;

#[test]
fn the_report_reads_what_the_master_wrote_with_its_fitness() {
    let dir = tempfile::tempdir().unwrap();
    let db = run_two_workers(
        dir.path(),
        "balance",
        "encoding = \"tree\"\nseed = 5\npopulation_size = 8\ngenerations = 3\nfitness = \"balance\"\n\
         [sim]\nduration = 2.0\n",
    );

    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap();
    let dataset = rt.block_on(db::load_all(&[&db])).unwrap();
    let run = &dataset.runs[0];
    assert_eq!(
        run.fitness, "balance",
        "the run's fitness is read, not guessed"
    );
    assert_eq!(run.complete_generations(), 3);
    assert!(!dataset.fitness_is_speed());
    assert_eq!(
        dataset.fitness_unit(),
        None,
        "balance has no unit, so fitness has none"
    );
    let evaluated: Vec<_> = run
        .generations
        .iter()
        .flatten()
        .filter(|i| i.status == analysis::Status::Ok)
        .collect();
    assert!(evaluated.len() > 12, "most robots evaluate");
    let balance: analysis::Trait = "balance".parse().unwrap();
    for i in &evaluated {
        assert_eq!(i.get(analysis::Trait::FITNESS), i.get(balance), "#{}", i.id);
    }

    let report = dir.path().join("report");
    let options = ReportOptions {
        bootstrap: BootstrapConfig {
            replicates: 100,
            ..BootstrapConfig::default()
        },
        ..ReportOptions::default()
    };
    write_report(&dataset, &report, &options).unwrap();
    let first = std::fs::read_to_string(report.join("tables/first_generation.csv")).unwrap();
    // Fitness is not speed here, so it is reported as a trait of its own, beside every trait of the schema.
    for name in std::iter::once("fitness").chain(sim::TRAITS.iter().map(|t| t.name)) {
        let row = first
            .lines()
            .find(|l| l.starts_with(&format!("tree,{name},")))
            .unwrap_or_else(|| panic!("no first-generation row for {name}:\n{first}"));
        assert!(!row.contains("NaN"), "{row}");
    }
    let size = first.lines().find(|l| l.starts_with("tree,size,")).unwrap();
    let h2: f64 = size.split(',').nth(6).unwrap().parse().unwrap();
    assert!(h2.is_finite(), "{size}");
}
