//! The `analysis` binary: help, errors a user can act on, and each subcommand on a synthetic database.

mod common;

use common::cli::{analysis, text};
use common::synthetic::{self, Spec};
use common::{path_in, temp_dir};
use std::process::Command;

async fn database(dir: &tempfile::TempDir) -> String {
    let path = path_in(dir, "run.sqlite");
    let spec = Spec {
        population: 8,
        generations: 3,
        ..Spec::tree(1)
    };
    synthetic::write_database(&path, &[spec]).await;
    path.to_string_lossy().into_owned()
}

#[test]
fn help_names_every_subcommand_and_trait() {
    let o = analysis(&["--help"]);
    assert!(o.status.success());
    let help = text(&o.stdout);
    for word in ["report", "lineage", "best", "export", "traits", "branching"] {
        assert!(help.contains(word), "{word} missing from\n{help}");
    }
    let o = analysis(&["report", "--help"]);
    assert!(text(&o.stdout).contains("--db <FILE>") && text(&o.stdout).contains("--bootstrap <N>"));
}

#[tokio::test]
async fn an_unknown_trait_lists_the_known_ones() {
    let dir = temp_dir();
    let db = database(&dir).await;
    let o = Command::new(env!("CARGO_BIN_EXE_analysis"))
        .args(["best", "--db", &db, "--trait", "wingspan"])
        .env("RUST_BACKTRACE", "1")
        .output()
        .expect("run analysis");
    assert!(!o.status.success());
    let err = text(&o.stderr);
    assert!(
        err.starts_with("error: ") && !err.contains("backtrace"),
        "{err}"
    );
    assert!(
        err.contains("unknown trait \"wingspan\"; the known traits are: fitness, speed, balance"),
        "{err}"
    );
}

#[tokio::test]
async fn bad_databases_are_named_in_the_error() {
    let dir = temp_dir();
    let notes = path_in(&dir, "notes.sqlite");
    std::fs::write(
        &notes,
        "not a database at all, just some text that is long enough",
    )
    .unwrap();
    let o = analysis(&[
        "report",
        "--db",
        &notes.to_string_lossy(),
        "--out",
        &path_in(&dir, "r").to_string_lossy(),
    ]);
    assert!(!o.status.success());
    assert!(
        text(&o.stderr).contains("notes.sqlite: not an SQLite database"),
        "{}",
        text(&o.stderr)
    );
    let o = analysis(&["lineage", "--db", "/nonexistent/run.sqlite", "--id", "1"]);
    assert!(
        text(&o.stderr).contains("/nonexistent/run.sqlite: no such file"),
        "{}",
        text(&o.stderr)
    );
}

#[tokio::test]
async fn every_subcommand_works_on_a_run() {
    let dir = temp_dir();
    let db = database(&dir).await;
    let out = path_in(&dir, "report");
    let o = analysis(&[
        "report",
        "--db",
        &db,
        "--out",
        &out.to_string_lossy(),
        "--trait",
        "size",
        "--trait",
        "speed",
        "--bootstrap",
        "100",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert!(text(&o.stdout).contains("figures"), "{}", text(&o.stdout));
    assert!(out.join("index.html").is_file() && out.join("figures/series_size.png").is_file());
    assert!(
        !out.join("figures/series_balance.png").exists(),
        "--trait restricts the report"
    );

    let o = analysis(&["best", "--db", &db, "--top", "2"]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let best = text(&o.stdout);
    assert_eq!(best.lines().count(), 2 + 3 * 2, "{best}");

    let id = best
        .lines()
        .nth(2 + 4)
        .unwrap()
        .split('|')
        .nth(6)
        .unwrap()
        .trim()
        .to_string();
    let o = analysis(&[
        "lineage", "--db", &db, "--id", &id, "--depth", "1", "--trait", "size",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let tree = text(&o.stdout);
    assert!(
        tree.starts_with(&format!("#{id} generation 2 ")) && tree.contains("├─ parent 1: #"),
        "{tree}"
    );

    let csv = path_in(&dir, "all.csv");
    let o = analysis(&["export", "--db", &db, "--out", &csv.to_string_lossy()]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    assert_eq!(
        std::fs::read_to_string(&csv).unwrap().lines().count(),
        1 + 3 * 8
    );

    let o = analysis(&["traits"]);
    assert!(text(&o.stdout).contains("speed       cm/s"));
}
