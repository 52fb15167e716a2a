//! The first-generation table: h^2 between generations 0 and 1 for every trait and encoding, pooled over runs.

use super::pairs::{LeftOut, PairSet, pooled_pairs};
use crate::dataset::Dataset;
use crate::stats::bootstrap::BootstrapConfig;
use crate::stats::heritability::{self, Heritability};
use crate::stats::seed;
use crate::table::{Cell, Table};
use crate::traits::Trait;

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
                let (low, high, note) = match &e.ci {
                    Ok(ci) => (Cell::num(ci.lower), Cell::num(ci.upper), String::new()),
                    Err(why) => (Cell::Empty, Cell::Empty, why.to_string()),
                };
                let note = if e.fit.r_squared.is_none() {
                    "all offspring equal: R² undefined".to_string()
                } else {
                    note
                };
                cells.extend([
                    Cell::num(e.h2()),
                    Cell::num(e.fit.slope_se),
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
