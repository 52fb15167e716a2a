//! The answer on one screen: the paper's traits as rows, the encodings as columns, h² by every estimator the
//! report has, and for each pair of encodings the difference of the paper's estimator with its interval,
//! p-value and verdict.

use super::animal::{AnimalRow, Scope};
use super::encoding_comparison::ComparisonRow;
use super::estimate::Estimate;
use super::first_generation::HeritabilityRow;
use super::realised::RealisedRow;
use crate::dataset::Dataset;
use crate::format;
use crate::table::{Cell, Table};
use crate::traits::Trait;

/// Which estimator a row of the summary gives.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Estimator {
    /// The paper's: offspring (generation 1) on midparent (generation 0), runs pooled.
    Midparent,
    /// REML over the whole pedigree, Mendelian relationships.
    Animal,
    /// The slope of the cumulative response on the cumulative selection differential (fitness only).
    Realised,
}

impl Estimator {
    /// Its name in the table.
    pub fn label(self) -> &'static str {
        match self {
            Estimator::Midparent => "midparent slope",
            Estimator::Animal => "animal model",
            Estimator::Realised => "realised",
        }
    }
}

/// One trait by one estimator.
#[derive(Debug, Clone, PartialEq)]
pub struct SummaryRow {
    /// Trait.
    pub trait_: Trait,
    /// Estimator.
    pub estimator: Estimator,
    /// h² of each encoding, in the data set's order.
    pub estimates: Vec<Estimate>,
    /// Each pair of encodings compared (midparent rows only), in [`ComparisonRow`] order.
    pub differences: Vec<ComparisonRow>,
}

/// What the summary is made from: the analyses the report's sections show.
#[derive(Debug, Clone, Copy)]
pub struct Sources<'a> {
    /// The first-generation table's rows.
    pub first: &'a [HeritabilityRow],
    /// Their comparisons between encodings.
    pub comparisons: &'a [ComparisonRow],
    /// The animal model under Mendelian relationships, when it was fitted.
    pub animal: Option<&'a [AnimalRow]>,
    /// The realised heritability of fitness.
    pub realised: &'a [RealisedRow],
}

/// The traits of the summary among those analysed: fitness (unless it is speed), then the paper's six in
/// the paper's order.
pub fn summary_traits(analysed: &[Trait]) -> Vec<Trait> {
    std::iter::once(Trait::FITNESS)
        .chain(Trait::PAPER)
        .filter(|t| analysed.contains(t))
        .collect()
}

/// The scope that covers every run of `encoding`: the pool, or its only run.
fn whole(dataset: &Dataset, encoding: &str) -> Scope {
    let runs: Vec<_> = dataset.runs_of(encoding).collect();
    match runs.as_slice() {
        [only] => Scope::Run {
            label: only.label(),
        },
        _ => Scope::Pooled { runs: runs.len() },
    }
}

/// The rows of the summary of `traits`: each trait's paper estimate with the comparisons, then the animal
/// model's (when fitted), then for the trait selected on the realised h².
pub fn summary_rows(dataset: &Dataset, traits: &[Trait], from: Sources) -> Vec<SummaryRow> {
    let encodings = dataset.encodings();
    let selected = if traits.contains(&Trait::FITNESS) || !dataset.fitness_is_speed() {
        Trait::FITNESS
    } else {
        Trait::SPEED
    };
    let mut rows = Vec::new();
    for &t in traits {
        let midparent = encodings
            .iter()
            .map(|e| {
                from.first
                    .iter()
                    .find(|r| r.trait_ == t && &r.encoding == e)
                    .map_or_else(
                        || Estimate::missing("not computed"),
                        |r| Estimate::midparent(&r.value),
                    )
            })
            .collect();
        rows.push(SummaryRow {
            trait_: t,
            estimator: Estimator::Midparent,
            estimates: midparent,
            differences: from
                .comparisons
                .iter()
                .filter(|c| c.trait_ == t)
                .cloned()
                .collect(),
        });
        if from.animal.is_some() {
            let animal = encodings
                .iter()
                .map(|e| Estimate::animal(from.animal, e, t, &whole(dataset, e)))
                .collect();
            rows.push(other(t, Estimator::Animal, animal));
        }
        if t == selected {
            let realised = encodings
                .iter()
                .map(|e| {
                    let scope = whole(dataset, e);
                    from.realised
                        .iter()
                        .find(|r| &r.encoding == e && r.scope == scope)
                        .map_or_else(|| Estimate::missing("not computed"), Estimate::realised)
                })
                .collect();
            rows.push(other(t, Estimator::Realised, realised));
        }
    }
    rows
}

fn other(trait_: Trait, estimator: Estimator, estimates: Vec<Estimate>) -> SummaryRow {
    SummaryRow {
        trait_,
        estimator,
        estimates,
        differences: Vec::new(),
    }
}

/// The pairs of encodings compared, "a − b", in the comparisons' order (a before b in the data set's order).
fn pairs(encodings: &[String]) -> Vec<(&str, &str)> {
    let mut out = Vec::new();
    for (i, a) in encodings.iter().enumerate() {
        for b in &encodings[i + 1..] {
            out.push((a.as_str(), b.as_str()));
        }
    }
    out
}

/// The comparison of `a` and `b` among a row's differences.
fn difference<'r>(row: &'r SummaryRow, a: &str, b: &str) -> Option<&'r ComparisonRow> {
    row.differences
        .iter()
        .find(|c| c.encoding_a == a && c.encoding_b == b)
}

/// A p-value as read: three decimals, "< 0.001" below.
fn p_text(p: f64) -> String {
    if p < 0.001 {
        "< 0.001".into()
    } else {
        format::fixed(p, 3)
    }
}

/// The summary as shown (h² and differences with their intervals in one cell each, the trait named once)
/// and as written to CSV (every number in its own column, at full precision).
pub fn summary_tables(rows: &[SummaryRow], encodings: &[String]) -> (Table, Table) {
    let title =
        "Heritability by trait, encoding and estimator, and the difference between encodings";
    let pairs = pairs(encodings);
    let mut shown_columns = vec!["trait".to_string(), "estimator".to_string()];
    shown_columns.extend(encodings.iter().cloned());
    let mut full_columns = vec!["trait".to_string(), "estimator".to_string()];
    for e in encodings {
        full_columns.extend(["h2", "ci_low", "ci_high"].map(|c| format!("{e}_{c}")));
    }
    for (a, b) in &pairs {
        shown_columns.extend([format!("{a} − {b}"), "p".into(), "higher h²".into()]);
        let d = format!("{a}_minus_{b}");
        full_columns.extend([
            d.clone(),
            format!("{d}_ci_low"),
            format!("{d}_ci_high"),
            format!("{a}_vs_{b}_p"),
            format!("{a}_vs_{b}_verdict"),
        ]);
    }
    let shown_refs: Vec<&str> = shown_columns.iter().map(String::as_str).collect();
    let full_refs: Vec<&str> = full_columns.iter().map(String::as_str).collect();
    let mut shown = Table::new("summary", title, &shown_refs);
    let mut full = Table::new("summary", title, &full_refs);
    let mut last_trait = None;
    for row in rows {
        let first_of_trait = last_trait != Some(row.trait_);
        last_trait = Some(row.trait_);
        let mut s = vec![
            Cell::text(if first_of_trait {
                row.trait_.name()
            } else {
                ""
            }),
            Cell::text(row.estimator.label()),
        ];
        let mut f = vec![
            Cell::text(row.trait_.name()),
            Cell::text(row.estimator.label()),
        ];
        for e in &row.estimates {
            s.push(Cell::text(e.short_text()));
            f.extend([Cell::opt(e.h2), Cell::opt(e.ci_low), Cell::opt(e.ci_high)]);
        }
        for (a, b) in &pairs {
            match difference(row, a, b).map(|c| &c.value) {
                Some(Ok(c)) => {
                    s.extend([
                        Cell::text(format::with_interval(
                            c.difference,
                            c.interval.lower,
                            c.interval.upper,
                        )),
                        Cell::text(p_text(c.p_value)),
                        Cell::text(c.verdict.word(a, b)),
                    ]);
                    f.extend([
                        Cell::num(c.difference),
                        Cell::num(c.interval.lower),
                        Cell::num(c.interval.upper),
                        Cell::num(c.p_value),
                        Cell::text(c.verdict.word(a, b)),
                    ]);
                }
                Some(Err(why)) => {
                    s.extend([Cell::text("undefined"), Cell::Empty, Cell::Empty]);
                    f.extend(std::iter::repeat_n(Cell::Empty, 4));
                    f.push(Cell::text(format!("undefined: {why}")));
                }
                None => {
                    s.extend(std::iter::repeat_n(Cell::Empty, 3));
                    f.extend(std::iter::repeat_n(Cell::Empty, 5));
                }
            }
        }
        shown.push(s);
        full.push(f);
    }
    (shown, full)
}
