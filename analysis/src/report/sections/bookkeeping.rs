//! The appendix: what was read, the runs, the code and engine that made each, and the configs they ran.

use super::super::Section;
use super::super::assemble::Contents;
use super::super::provenance::{self, ConfigFile};
use crate::dataset::Dataset;
use crate::table::{Cell, Table};

/// The runs and the provenance sections, with the config files to write beside the report.
pub(in crate::report) fn sections(c: &mut Contents) -> (Vec<Section>, Vec<ConfigFile>) {
    let runs = runs_table(c.dataset);
    let runs = Section {
        id: "runs",
        title: "Appendix: runs".into(),
        intro: format!(
            "Every run read. Only completely evaluated generations are analysed, so a run still being \
             written counts up to its last complete generation.{}",
            if c.options.published {
                " These runs were read from a published dataset, whose tables hold no seeds, configs, code \
                 or engines (shown as 0 and unknown), nor genotypes or crossover shares: the report has no \
                 robot pictures or simulations, and its mosaic animal model takes every child as half of \
                 each parent."
            } else {
                ""
            }
        ),
        grid: false,
        items: vec![c.table(
            runs,
            None,
            "One row per run (experiment row) of each database; planned, written and complete count \
             generations, ok, failed and pending count individuals.",
            false,
        )],
    };
    // Its own table, so that the runs table stays the one older builds wrote.
    let (engines, configs) = provenance::provenance(c.dataset);
    let engines = Section {
        id: "provenance",
        title: "Appendix: code, engines and configs".into(),
        intro: "The code that created each run (package version and git commit), the engine that evaluated it \
                (`sim::ENGINE`: a hash of the simulating code, the compiler and the target; runs of different \
                engines may not simulate alike) and the config it ran, as stored in the database and written \
                beside this report."
            .into(),
        grid: false,
        items: vec![c.table(
            engines,
            None,
            "One row per run; unknown for databases written before the commit or the engine was recorded \
             (the code column then holds the package version alone).",
            false,
        )],
    };
    (vec![runs, engines], configs)
}

/// Notes on runs that are still being written, and on runs of different engines.
pub(in crate::report) fn data_notes(dataset: &Dataset) -> Vec<String> {
    let mut notes = Vec::new();
    for r in &dataset.runs {
        let complete = r.complete_generations();
        if complete < r.generations.len() {
            let last = r.generations.len() - 1;
            let left_out = if complete == last {
                "it is left out".to_string()
            } else {
                format!("generations {complete} to {last} are left out")
            };
            notes.push(format!(
                "{}: generation {complete} is not completely evaluated yet; {left_out}.",
                r.label()
            ));
        }
    }
    let mut engines: Vec<&str> = dataset
        .runs
        .iter()
        .filter_map(|r| r.engine.as_deref())
        .collect();
    engines.sort_unstable();
    engines.dedup();
    if engines.len() > 1 {
        notes.push(format!(
            "The runs come from {} simulation engines ({}; see the simulation engines table): their figures are \
             comparable only as far as those builds simulate alike.",
            engines.len(),
            engines.join(", ")
        ));
    }
    notes
}

fn runs_table(dataset: &Dataset) -> Table {
    let mut t = Table::new(
        "runs",
        "Runs",
        &[
            "database",
            "experiment",
            "encoding",
            "run",
            "seed",
            "population",
            "planned",
            "written",
            "complete",
            "ok",
            "failed",
            "pending",
            "finished",
        ],
    );
    for r in &dataset.runs {
        let (ok, failed, pending) = r.status_counts();
        t.push(vec![
            Cell::text(r.source.display().to_string()),
            Cell::text(&r.name),
            Cell::text(&r.encoding),
            Cell::int(r.run),
            Cell::text(r.seed.to_string()),
            Cell::int(r.population_size),
            Cell::int(r.generations_planned),
            Cell::int(r.generations.len() as i64),
            Cell::int(r.complete_generations() as i64),
            Cell::int(ok as i64),
            Cell::int(failed as i64),
            Cell::int(pending as i64),
            Cell::text(if r.finished { "yes" } else { "no" }),
        ]);
    }
    t
}
