//! Realised heritability of fitness per run and per encoding (runs pooled), from the breeder's-equation rows,
//! beside the paper's estimator (offspring on midparent, generation 1 on 0) and the animal model's h² of
//! fitness for the same runs.
//!
//! Only fitness is done: it is the trait the runs selected on, so it is the only one whose selection
//! differential is the cause of its response.

use super::animal::{AnimalRow, Scope};
use super::breeder::{BreederRow, run_rows};
use super::estimate::Estimate;
use super::pairs::{offspring_pairs, pooled_pairs};
use crate::dataset::{Dataset, Run};
use crate::format;
use crate::stats::bootstrap::BootstrapConfig;
use crate::stats::heritability;
use crate::stats::realised::{self, Outcome, Step};
use crate::stats::seed;
use crate::table::{Cell, Table};
use crate::traits::Trait;
use serde::Serialize;

/// The realised heritability of fitness over one run or the pooled runs of an encoding.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RealisedRow {
    /// Encoding.
    pub encoding: String,
    /// One run or the pool.
    pub scope: Scope,
    /// Generations of selection (points of the regression), over every run pooled.
    pub generations: usize,
    /// The cumulative selection differential at the last generation (the mean over runs when pooled).
    pub cumulative_s: Option<f64>,
    /// The cumulative response at the last generation (the mean over runs when pooled).
    pub cumulative_r: Option<f64>,
    /// The slope through the origin of cumulative R on cumulative S.
    pub h2: Option<f64>,
    /// Its standard error under drift and the sampling error of generation means.
    pub se: Option<f64>,
    /// Lower end of its 95 % interval.
    pub ci_low: Option<f64>,
    /// Upper end of that interval.
    pub ci_high: Option<f64>,
    /// The slope through the origin of each generation's R on its S.
    pub h2_per_generation: Option<f64>,
    /// Its standard error under the same error model.
    pub se_per_generation: Option<f64>,
    /// The drift variance of the genetic mean per generation the errors were computed with (the mean over
    /// the generations).
    pub drift_variance: Option<f64>,
    /// The paper's estimator of fitness (offspring on midparent, generation 1 on 0) over the same runs.
    pub midparent: Estimate,
    /// The animal model's h² of fitness (REML, whole pedigree) over the same runs.
    pub animal: Estimate,
    /// Why the realised h² is not estimable (empty otherwise).
    pub note: String,
}

impl RealisedRow {
    /// The realised h² with its interval, or the note saying why there is none: a line of progress.
    pub fn summary(&self) -> String {
        match (self.h2, self.ci_low, self.ci_high) {
            (Some(h), Some(l), Some(u)) => {
                format!("realised h² {}", crate::format::with_interval(h, l, u))
            }
            _ => self.note.clone(),
        }
    }
}

/// The selection steps of a run: one per breeder's-equation row.
///
/// A generation whose mean is undefined (every evaluation failed) has no row, so the run's cumulative sums
/// skip it.
fn steps(rows: &[BreederRow]) -> Vec<Step> {
    rows.iter()
        .map(|r| Step {
            selection_differential: r.selection_differential,
            response: r.realised,
            variances: r.variances,
            counts: r.counts,
            concentration: r.concentration,
        })
        .collect()
}

fn row(
    encoding: &str,
    scope: Scope,
    runs: &[Vec<Step>],
    midparent: Estimate,
    animal: Estimate,
) -> RealisedRow {
    let outcome = realised::estimate(runs);
    let with_steps: Vec<&Vec<Step>> = runs.iter().filter(|r| !r.is_empty()).collect();
    let total = |f: fn(&Step) -> f64| -> Option<f64> {
        let sums: Vec<f64> = with_steps.iter().map(|r| r.iter().map(f).sum()).collect();
        crate::stats::summary::mean(&sums)
    };
    let mut out = RealisedRow {
        encoding: encoding.to_string(),
        scope,
        generations: runs.iter().map(Vec::len).sum(),
        cumulative_s: total(|s| s.selection_differential),
        cumulative_r: total(|s| s.response),
        h2: None,
        se: None,
        ci_low: None,
        ci_high: None,
        h2_per_generation: None,
        se_per_generation: None,
        drift_variance: None,
        midparent,
        animal,
        note: String::new(),
    };
    match outcome {
        Outcome::Estimated(e) => {
            out.h2 = Some(e.h2);
            out.se = Some(e.se);
            out.ci_low = Some(e.ci_low);
            out.ci_high = Some(e.ci_high);
            out.h2_per_generation = Some(e.per_generation);
            out.se_per_generation = Some(e.per_generation_se);
            out.drift_variance = Some(e.drift_variance);
        }
        Outcome::NotEstimable(why) => out.note = format!("not estimable: {why}"),
    }
    out
}

/// The realised heritability of fitness for every run and, with two runs or more, every encoding's runs
/// pooled. `bootstrap` is that of the paper's estimator beside it; `animal` holds the animal model's rows of
/// fitness to show beside (none: not computed).
pub fn realised_rows(
    dataset: &Dataset,
    bootstrap: &BootstrapConfig,
    animal: Option<&[AnimalRow]>,
) -> Vec<RealisedRow> {
    let mut rows = Vec::new();
    for encoding in dataset.encodings() {
        let runs: Vec<&Run> = dataset.runs_of(&encoding).collect();
        let all: Vec<Vec<Step>> = runs.iter().map(|r| steps(&run_rows(r))).collect();
        for (run, steps) in runs.iter().zip(&all) {
            let scope = Scope::Run { label: run.label() };
            let mut rng = seed::stream(
                bootstrap.seed,
                &["realised midparent", &encoding, &scope.label()],
            );
            let pairs = offspring_pairs(run, Trait::FITNESS, 1);
            let midparent = Estimate::midparent(&heritability::estimate(
                &pairs.pairs,
                Some((bootstrap, &mut rng)),
            ));
            let animal = Estimate::animal(animal, &encoding, Trait::FITNESS, &scope);
            rows.push(row(
                &encoding,
                scope,
                std::slice::from_ref(steps),
                midparent,
                animal,
            ));
        }
        if runs.len() < 2 {
            continue;
        }
        let scope = Scope::Pooled { runs: runs.len() };
        // The same stream as the first-generation table's, so the two give the same figures.
        let mut rng = seed::stream(
            bootstrap.seed,
            &["heritability", &encoding, Trait::FITNESS.name(), "1"],
        );
        let pairs = pooled_pairs(dataset, &encoding, Trait::FITNESS, 1);
        let midparent = Estimate::midparent(&heritability::estimate(
            &pairs.pairs,
            Some((bootstrap, &mut rng)),
        ));
        let animal = Estimate::animal(animal, &encoding, Trait::FITNESS, &scope);
        rows.push(row(&encoding, scope, &all, midparent, animal));
    }
    rows
}

/// The rows as a table.
pub fn realised_table(rows: &[RealisedRow]) -> Table {
    let mut t = Table::new(
        "realised_heritability",
        "Realised heritability of fitness (cumulative response on cumulative selection differential), \
         beside the paper's estimator and the animal model",
        &[
            "encoding",
            "scope",
            "generations",
            "cumulative_S",
            "cumulative_R",
            "h2_realised",
            "se",
            "ci_low",
            "ci_high",
            "h2_per_generation",
            "se_per_generation",
            "drift_variance",
            "h2_midparent",
            "midparent_ci_low",
            "midparent_ci_high",
            "h2_animal",
            "animal_ci_low",
            "animal_ci_high",
            "note",
        ],
    );
    for r in rows {
        let mut notes = Vec::new();
        if !r.note.is_empty() {
            notes.push(r.note.clone());
        }
        for (name, b) in [("midparent", &r.midparent), ("animal model", &r.animal)] {
            if let Some(n) = &b.note {
                notes.push(format!("{name}: {n}"));
            }
        }
        let d = format::interval_decimals(r.ci_low, r.ci_high);
        let dm = format::interval_decimals(r.midparent.ci_low, r.midparent.ci_high);
        let da = format::interval_decimals(r.animal.ci_low, r.animal.ci_high);
        t.push(vec![
            Cell::text(&r.encoding),
            Cell::text(r.scope.label()),
            Cell::int(r.generations as i64),
            Cell::opt(r.cumulative_s),
            Cell::opt(r.cumulative_r),
            Cell::opt_rounded(r.h2, d),
            Cell::opt_rounded(r.se, d),
            Cell::opt_rounded(r.ci_low, d),
            Cell::opt_rounded(r.ci_high, d),
            Cell::opt(r.h2_per_generation),
            Cell::opt(r.se_per_generation),
            Cell::opt(r.drift_variance),
            Cell::opt_rounded(r.midparent.h2, dm),
            Cell::opt_rounded(r.midparent.ci_low, dm),
            Cell::opt_rounded(r.midparent.ci_high, dm),
            Cell::opt_rounded(r.animal.h2, da),
            Cell::opt_rounded(r.animal.ci_low, da),
            Cell::opt_rounded(r.animal.ci_high, da),
            Cell::text(notes.join("; ")),
        ]);
    }
    t
}
