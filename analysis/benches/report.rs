//! How long the report takes: reading the databases and writing every table and figure, on synthetic
//! databases of the quick config's size and of the paper's size.
//!
//! `cargo bench -p analysis --bench report` (then the rows of docs/performance.md, "The report")

#[path = "../tests/common/synthetic.rs"]
mod synthetic;

use analysis::db;
use analysis::report::{ReportOptions, write_report};
use bench_rows::{Table, significant, thousands};
use std::time::Instant;

#[tokio::main(flavor = "current_thread")]
async fn main() {
    let cases = [("quick config", 24, 10, 1), ("paper", 100, 50, 10)];
    let mut table = Table::new(
        "| data | individuals | whole report | of which reading |",
        "|---|---:|---:|---:|",
    );
    for (size, population, generations, runs) in cases {
        let label = format!(
            "{size} size: {population} robots, {generations} generations, {runs} run{} per encoding",
            if runs == 1 { "" } else { "s" }
        );
        let dir = tempfile::tempdir().expect("temp dir");
        let shape = |s: synthetic::Spec| synthetic::Spec {
            population,
            generations,
            runs,
            ..s
        };
        let tree = dir.path().join("tree.sqlite");
        let lsystem = dir.path().join("lsystem.sqlite");
        synthetic::write_database(&tree, &[shape(synthetic::Spec::tree(runs))]).await;
        synthetic::write_database(&lsystem, &[shape(synthetic::Spec::lsystem(runs))]).await;
        let mut best = f64::INFINITY;
        let mut load_best = f64::INFINITY;
        let mut figures = 0;
        for _ in 0..3 {
            let t = Instant::now();
            let dataset = db::load_all(&[&tree, &lsystem]).await.expect("load");
            let loaded = t.elapsed().as_secs_f64();
            let summary = write_report(
                &dataset,
                &dir.path().join("report"),
                &ReportOptions::default(),
            )
            .expect("report");
            figures = summary.figures.len();
            let took = t.elapsed().as_secs_f64();
            // Each repetition as it ends, so that a long case shows progress and its spread.
            println!("  {size} size, one report: {took:.2} s");
            best = best.min(took);
            load_best = load_best.min(loaded);
        }
        let individuals = 2 * population * generations * runs;
        println!(
            "{label}: {individuals} individuals, {figures} figures (PNG + SVG): report {best:.2} s, of which reading \
             {load_best:.3} s (best of 3)"
        );
        table.row(&[
            label,
            thousands(individuals as u64),
            format!("{} s", significant(best, 2)),
            format!("{} s", significant(load_best, 2)),
        ]);
    }
    bench_rows::print("docs/performance.md, \"The report\"", &[&table]);
}
