//! The analysis reads a database the master really wrote (two local workers), with a fitness other than speed:
//! the report has every trait of the schema, the stored fitness is the configured trait, and analysis reads it
//! from the run instead of guessing.

mod support;

use analysis::db;
use analysis::report::{ReportOptions, write_report};
use analysis::stats::bootstrap::BootstrapConfig;
use support::db::{block_on, individuals};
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

/// The master stores each parent's shares with its child; analysis recovers the same shares, to the bit, by
/// breeding every child again when they are missing (as in a database bred before schema 4), for the tree
/// encoding and for the L-system, whose CPPN innovation registry carries over from child to child.
#[test]
fn shares_missing_from_a_database_are_recovered_as_the_master_stored_them() {
    let dir = tempfile::tempdir().unwrap();
    for encoding in ["tree", "lsystem"] {
        let db = run_two_workers(
            dir.path(),
            encoding,
            &format!(
                "encoding = \"{encoding}\"\nseed = 9\npopulation_size = 8\ngenerations = 4\n\
                 [sim]\nduration = 1.0\n"
            ),
        );
        let stored = individuals(&db);
        let children: Vec<_> = stored.iter().filter(|r| r.parents.is_some()).collect();
        assert_eq!(children.len(), 24);
        assert!(children.iter().all(|r| r.shares.is_some()), "{encoding}");
        // Unequal shares are the point: a tree child is mostly its first parent.
        assert!(
            children.iter().any(|r| r.shares.unwrap().body != 0.5),
            "{encoding}"
        );

        let erased = dir.path().join(format!("{encoding}-erased.sqlite"));
        std::fs::copy(&db, &erased).unwrap();
        block_on(lineage::testing::execute(
            &erased,
            "UPDATE individuals SET parent1_body_share = NULL, parent1_brain_share = NULL",
        ))
        .unwrap();
        let mut dataset = block_on(db::load_all(&[&erased])).unwrap();
        assert!(db::lacks_shares(&dataset.runs[0]));
        let recovery = block_on(db::recover_shares(&mut dataset)).unwrap();
        assert_eq!(recovery.len(), 1);
        assert_eq!(
            (
                recovery[0].recovered,
                recovery[0].differed,
                &recovery[0].problem
            ),
            (24, 0, &None)
        );
        for r in &children {
            let individual = dataset.runs[0].individual(r.id).unwrap();
            let (ours, theirs) = (individual.shares.unwrap(), r.shares.unwrap());
            assert_eq!(
                (ours.body.to_bits(), ours.brain.to_bits()),
                (theirs.body.to_bits(), theirs.brain.to_bits()),
                "{encoding} #{}",
                r.id
            );
        }

        // A child the operators of this build would not breed keeps unknown shares instead of wrong ones.
        block_on(lineage::testing::execute(
            &erased,
            &format!(
                "UPDATE individuals SET genotype = (SELECT genotype FROM individuals WHERE id = {}) WHERE id = {}",
                children[0].id, children[1].id
            ),
        ))
        .unwrap();
        let mut dataset = block_on(db::load_all(&[&erased])).unwrap();
        let recovery = block_on(db::recover_shares(&mut dataset)).unwrap();
        assert!(recovery[0].differed >= 1, "{encoding}: {recovery:?}");
        assert!(
            dataset.runs[0]
                .individual(children[1].id)
                .unwrap()
                .shares
                .is_none()
        );
    }
}
