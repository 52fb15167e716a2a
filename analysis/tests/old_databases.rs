//! Databases written by an older heredity stay readable: the schema-1 fixtures (written by the master at commit
//! 026d36a, see `data/schema1/README.md`) give exactly the report tables that build wrote from them.

mod common;

use analysis::db;
use analysis::report::{ReportOptions, write_report};
use common::temp_dir;
use std::path::{Path, PathBuf};

// The only test in this binary: it changes the working directory.

fn fixture() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/schema1")
}

/// A CSV's header and its rows, byte for byte; the rows in sorted order, as the report may present them
/// in another order (the first-generation table now lists each trait's encodings together).
fn records(csv: &str) -> (Option<&str>, Vec<&str>) {
    let mut lines = csv.lines();
    let header = lines.next();
    let mut rows: Vec<&str> = lines.collect();
    rows.sort_unstable();
    (header, rows)
}

#[tokio::test]
async fn schema1_databases_give_the_tables_their_build_wrote() {
    let dir = temp_dir();
    // Read copies, so that nothing this test does can touch the record.
    let names = ["tree.sqlite", "lsystem.sqlite"];
    for name in names {
        std::fs::copy(fixture().join(name), dir.path().join(name)).unwrap();
    }
    // The runs table names each database as it was given, relative, as the old report was made.
    std::env::set_current_dir(dir.path()).unwrap();
    let dataset = db::load_all(&names).await.unwrap();
    assert_eq!(
        dataset.fitness_unit(),
        Some("cm/s"),
        "their runs selected on speed"
    );
    let out = dir.path().join("report");
    write_report(&dataset, &out, &ReportOptions::default()).unwrap();
    let expected_dir = fixture().join("tables");
    let mut compared = 0;
    for entry in std::fs::read_dir(&expected_dir).unwrap() {
        let expected = entry.unwrap().path();
        let name = expected.file_name().unwrap();
        let got = std::fs::read_to_string(out.join("tables").join(name))
            .unwrap_or_else(|e| panic!("the report has no table {name:?}: {e}"));
        assert_eq!(
            records(&got),
            records(&std::fs::read_to_string(&expected).unwrap()),
            "table {name:?} differs from what the schema-1 build wrote"
        );
        compared += 1;
    }
    assert_eq!(compared, 18, "every table the old build wrote is compared");
}
