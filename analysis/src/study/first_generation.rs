//! The first-generation table: h^2 between generations 0 and 1 for every trait and encoding, pooled over runs.

use super::pairs::{LeftOut, PairSet, pooled_pairs};
use crate::dataset::Dataset;
use crate::format;
use crate::stats::bootstrap::BootstrapConfig;
use crate::stats::heritability::{self, Heritability};
use crate::stats::seed;
use crate::table::{Cell, Table};
use crate::traits::Trait;
use serde::Serialize;

/// Heritability of one trait in one encoding.
#[derive(Debug, Clone, PartialEq)]
pub struct HeritabilityRow {
    /// Encoding.
    pub encoding: String,
    /// Trait.
    pub trait_: Trait,
    /// Runs pooled.
    pub runs: usize,
    /// The pairs regressed (kept for the scatter plots).
    pub pairs: PairSet,
    /// The estimate or why it is undefined.
    pub value: Heritability,
}

/// h^2 of generation `offspring` on its parents for every trait and encoding, pooled over runs, with a
/// bootstrap interval seeded from `bootstrap.seed`, the encoding and the trait.
pub fn heritability_rows(
    dataset: &Dataset,
    traits: &[Trait],
    offspring: usize,
    bootstrap: &BootstrapConfig,
) -> Vec<HeritabilityRow> {
    let mut rows = Vec::new();
    for encoding in dataset.encodings() {
        let runs = dataset.runs_of(&encoding).count();
        for &t in traits {
            let pairs = pooled_pairs(dataset, &encoding, t, offspring);
            let generation = offspring.to_string();
            let mut rng = seed::stream(
                bootstrap.seed,
                &["heritability", &encoding, t.name(), &generation],
            );
            let value = heritability::estimate(&pairs.pairs, Some((bootstrap, &mut rng)));
            rows.push(HeritabilityRow {
                encoding: encoding.clone(),
                trait_: t,
                runs,
                pairs,
                value,
            });
        }
    }
    rows
}

/// The rows as a table: n, left-out counts, h^2, standard error, interval, R^2 and a note.
pub fn heritability_table(name: &str, title: &str, rows: &[HeritabilityRow]) -> Table {
    let mut t = Table::new(
        name,
        title,
        &[
            "encoding", "trait", "runs", "n", "failed", "missing", "h2", "se", "ci_low", "ci_high",
            "r2", "note",
        ],
    );
    for r in rows {
        let LeftOut { failed, missing } = r.pairs.left_out;
        let mut cells = vec![
            Cell::text(&r.encoding),
            Cell::text(r.trait_.name()),
            Cell::int(r.runs as i64),
            Cell::int(r.pairs.pairs.len() as i64),
            Cell::int(failed as i64),
            Cell::int(missing as i64),
        ];
        match &r.value {
            Heritability::Defined(e) => {
                let d =
                    e.ci.as_ref()
                        .ok()
                        .and_then(|ci| format::decimals_for(ci.upper - ci.lower));
                let (low, high, note) = match &e.ci {
                    Ok(ci) => (
                        Cell::rounded(ci.lower, d),
                        Cell::rounded(ci.upper, d),
                        String::new(),
                    ),
                    Err(why) => (Cell::Empty, Cell::Empty, why.to_string()),
                };
                let note = if e.fit.r_squared.is_none() {
                    "all offspring equal: R² undefined".to_string()
                } else {
                    note
                };
                cells.extend([
                    Cell::rounded(e.h2(), d),
                    Cell::rounded(e.fit.slope_se, d),
                    low,
                    high,
                    Cell::opt(e.fit.r_squared),
                    Cell::text(note),
                ]);
            }
            Heritability::Undefined(why) => {
                cells.extend([
                    Cell::Empty,
                    Cell::Empty,
                    Cell::Empty,
                    Cell::Empty,
                    Cell::Empty,
                ]);
                cells.push(Cell::text(format!("undefined: {why}")));
            }
        }
        t.push(cells);
    }
    t
}

/// The influence diagnostic of the rows: h² with and without the 1 % most influential pairs (largest
/// |DFBETA| of the slope), and how far it moved.
pub fn influence_table(name: &str, title: &str, rows: &[HeritabilityRow]) -> Table {
    let mut t = Table::new(
        name,
        title,
        &[
            "encoding",
            "trait",
            "n",
            "h2",
            "left_out",
            "h2_without",
            "shift",
            "note",
        ],
    );
    for r in rows {
        let mut cells = vec![
            Cell::text(&r.encoding),
            Cell::text(r.trait_.name()),
            Cell::int(r.pairs.pairs.len() as i64),
        ];
        match &r.value {
            Heritability::Defined(e) => {
                cells.push(Cell::num(e.h2()));
                match e.influence {
                    Some(i) => cells.extend([
                        Cell::int(i.left_out as i64),
                        Cell::num(i.slope_without),
                        Cell::num(i.slope_without - e.h2()),
                        Cell::Empty,
                    ]),
                    None => cells.extend([
                        Cell::Empty,
                        Cell::Empty,
                        Cell::Empty,
                        Cell::text("no slope without the most influential pairs"),
                    ]),
                }
            }
            Heritability::Undefined(why) => {
                cells.extend([Cell::Empty, Cell::Empty, Cell::Empty, Cell::Empty]);
                cells.push(Cell::text(format!("undefined: {why}")));
            }
        }
        t.push(cells);
    }
    t
}

/// A row of the first-generation table for machine-readable output (`analysis heritability --json`).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct HeritabilityRecord {
    /// Encoding.
    pub encoding: String,
    /// Trait name.
    #[serde(rename = "trait")]
    pub trait_name: String,
    /// Runs pooled.
    pub runs: usize,
    /// Pairs regressed.
    pub n: usize,
    /// Pairs left out because an evaluation failed.
    pub failed: usize,
    /// Pairs left out for a missing value.
    pub missing: usize,
    /// The slope, when defined.
    pub h2: Option<f64>,
    /// Its standard error.
    pub se: Option<f64>,
    /// Lower end of the bootstrap interval.
    pub ci_low: Option<f64>,
    /// Upper end of the bootstrap interval.
    pub ci_high: Option<f64>,
    /// R² of the regression.
    pub r2: Option<f64>,
    /// Pairs left out by the influence diagnostic (the 1 % most influential).
    pub influential: Option<usize>,
    /// The slope without them.
    pub h2_without_influential: Option<f64>,
    /// Why the slope is undefined, or why it has no interval.
    pub note: Option<String>,
}

/// The rows as [`HeritabilityRecord`]s.
pub fn heritability_records(rows: &[HeritabilityRow]) -> Vec<HeritabilityRecord> {
    rows.iter()
        .map(|r| {
            let mut record = HeritabilityRecord {
                encoding: r.encoding.clone(),
                trait_name: r.trait_.name().to_string(),
                runs: r.runs,
                n: r.pairs.pairs.len(),
                failed: r.pairs.left_out.failed,
                missing: r.pairs.left_out.missing,
                h2: None,
                se: None,
                ci_low: None,
                ci_high: None,
                r2: None,
                influential: None,
                h2_without_influential: None,
                note: None,
            };
            match &r.value {
                Heritability::Defined(e) => {
                    record.h2 = Some(e.h2());
                    record.se = Some(e.fit.slope_se).filter(|v| v.is_finite());
                    record.r2 = e.fit.r_squared;
                    record.influential = e.influence.map(|i| i.left_out);
                    record.h2_without_influential = e.influence.map(|i| i.slope_without);
                    match &e.ci {
                        Ok(ci) => {
                            record.ci_low = Some(ci.lower);
                            record.ci_high = Some(ci.upper);
                        }
                        Err(why) => record.note = Some(why.to_string()),
                    }
                }
                Heritability::Undefined(why) => record.note = Some(format!("undefined: {why}")),
            }
            record
        })
        .collect()
}
