//! Genetic correlations between traits per encoding, from midparent-offspring cross-covariances pooled over
//! the runs of the encoding, either of generation 1 on 0 (the paper's generations: the parents are the random
//! generation 0, selected once) or of every complete generation on its parents.

use crate::dataset::{Dataset, Individual, Run, Status};
use crate::format::number;
use crate::stats::bootstrap::{BootstrapConfig, NoInterval};
use crate::stats::genetic_correlation::{self, NotEstimable, Records};
use crate::stats::seed;
use crate::study::pairs::LeftOut;
use crate::table::{Cell, Table};
use crate::traits::Trait;
use serde::Serialize;
use std::collections::HashMap;

/// Which offspring generations are pooled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Generations {
    /// Generation 1 on generation 0 (the paper's).
    First,
    /// Every complete generation on its parents, each run's generation centred on its own mean.
    All,
}

impl Generations {
    /// A label for tables.
    pub fn label(self) -> &'static str {
        match self {
            Generations::First => "generation 1 on 0",
            Generations::All => "all generations",
        }
    }

    pub(crate) fn stem(self) -> &'static str {
        match self {
            Generations::First => "first",
            Generations::All => "all",
        }
    }
}

/// One pair of traits.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CorrelationRecord {
    /// The first trait.
    pub trait_x: String,
    /// The second trait.
    pub trait_y: String,
    /// cov(X midparent, Y offspring).
    pub cov_xy: f64,
    /// cov(Y midparent, X offspring).
    pub cov_yx: f64,
    /// cov(X midparent, X offspring).
    pub cov_xx: f64,
    /// cov(Y midparent, Y offspring).
    pub cov_yy: f64,
    /// r_A, when estimable.
    pub r: Option<f64>,
    /// Lower end of its bootstrap interval.
    pub ci_low: Option<f64>,
    /// Upper end.
    pub ci_high: Option<f64>,
    /// Why there is no r_A or no interval, or that r_A is outside [−1, 1] (empty otherwise).
    pub note: String,
}

/// The genetic correlations of one encoding.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct CorrelationMatrix {
    /// Encoding.
    pub encoding: String,
    /// Which generations.
    pub generations: Generations,
    /// The traits, in order.
    pub traits: Vec<String>,
    /// Runs pooled.
    pub runs: usize,
    /// Offspring used (every trait known for it and its parents).
    pub records: usize,
    /// Families (offspring of the same parents in one run) among them, the units resampled.
    pub families: usize,
    /// Offspring left out.
    pub left_out: LeftOut,
    /// Offspring-on-midparent h² of each trait over the same records (none when undefined).
    pub heritability: Vec<Option<f64>>,
    /// Every pair of traits.
    pub pairs: Vec<CorrelationRecord>,
}

/// The midparent-offspring records of `traits` for the runs of `encoding`: offspring whose own and whose
/// parents' evaluations succeeded with every trait known.
fn records(
    dataset: &Dataset,
    encoding: &str,
    traits: &[Trait],
    generations: Generations,
) -> (Records, LeftOut, usize) {
    column_records(dataset, encoding, traits.len(), generations, |_, i, k| {
        i.get(traits[k])
    })
}

/// The midparent-offspring records of `columns` values, `value(run, individual, column)` each, for the
/// runs of `encoding`: offspring whose own and whose parents' evaluations succeeded with every value known.
pub(crate) fn column_records(
    dataset: &Dataset,
    encoding: &str,
    columns: usize,
    generations: Generations,
    value: impl Fn(&Run, &Individual, usize) -> Option<f64>,
) -> (Records, LeftOut, usize) {
    let mut out = Records::new(columns);
    let mut left_out = LeftOut::default();
    let mut families: HashMap<(usize, usize, Vec<i64>), usize> = HashMap::new();
    let mut groups = 0;
    let mut runs = 0;
    for (r, run) in dataset.runs_of(encoding).enumerate() {
        runs += 1;
        let complete = run.complete_generations();
        let last = match generations {
            Generations::First => complete.min(2),
            Generations::All => complete,
        };
        for g in 1..last {
            let group = groups;
            groups += 1;
            for child in &run.generations[g] {
                if child.parents.is_empty() {
                    continue;
                }
                let parents: Vec<_> = child.parents.iter().map(|&p| run.individual(p)).collect();
                let failed = child.status == Status::Failed
                    || parents
                        .iter()
                        .any(|p| p.is_some_and(|p| p.status == Status::Failed));
                if failed {
                    left_out.failed += 1;
                    continue;
                }
                let pair = |k: usize| -> Option<(f64, f64)> {
                    let v: Option<Vec<f64>> = parents
                        .iter()
                        .map(|p| p.and_then(|p| value(run, p, k)))
                        .collect();
                    let v = v?;
                    Some((
                        v.iter().sum::<f64>() / v.len() as f64,
                        value(run, child, k)?,
                    ))
                };
                let Some(values) = (0..columns).map(pair).collect::<Option<Vec<_>>>() else {
                    left_out.missing += 1;
                    continue;
                };
                let mut key = child.parents.clone();
                key.sort_unstable();
                let next = families.len();
                let family = *families.entry((r, g, key)).or_insert(next);
                let (mp, o): (Vec<f64>, Vec<f64>) = values.into_iter().unzip();
                out.push(group, family, &mp, &o);
            }
        }
    }
    (out, left_out, runs)
}

fn note(traits: &[Trait], pair: &genetic_correlation::Pair) -> String {
    not_estimable_note(traits, pair)
}

/// Why a pair of columns named `names` has no estimate or no interval, or that it is outside [−1, 1];
/// empty otherwise.
pub(crate) fn not_estimable_note(
    names: &[impl std::fmt::Display],
    pair: &genetic_correlation::Pair,
) -> String {
    match &pair.value {
        Err(NotEstimable::TooFewRecords { n, needed }) => {
            format!("not estimable: {n} offspring with every trait, at least {needed} needed")
        }
        Err(NotEstimable::CovarianceNotPositive {
            trait_index,
            covariance,
        }) => format!(
            "not estimable: the midparent-offspring covariance of {} is {} (≤ 0: no heritable variance \
             detected)",
            names[*trait_index],
            number(*covariance)
        ),
        Ok(e) => {
            let mut notes = Vec::new();
            if e.r.abs() > 1.0 {
                notes.push("outside [-1, 1] by sampling error".to_string());
            }
            match &e.ci {
                Ok(_) => {}
                Err(NoInterval::NoReplicates) => {}
                Err(why) => notes.push(format!("no interval: {why}")),
            }
            notes.join("; ")
        }
    }
}

/// The genetic correlations among `traits` for every encoding, pooled over its runs, with bootstrap
/// intervals over families seeded from `bootstrap.seed`, the encoding and the generations.
pub fn correlation_matrices(
    dataset: &Dataset,
    traits: &[Trait],
    generations: Generations,
    bootstrap: &BootstrapConfig,
) -> Vec<CorrelationMatrix> {
    let mut out = Vec::new();
    for encoding in dataset.encodings() {
        let (records, left_out, runs) = records(dataset, &encoding, traits, generations);
        let mut rng = seed::stream(
            bootstrap.seed,
            &["genetic correlation", &encoding, generations.stem()],
        );
        let m = genetic_correlation::estimate(&records, Some((bootstrap, &mut rng)));
        let pairs = m
            .pairs
            .iter()
            .map(|p| {
                let (r, ci_low, ci_high) = match &p.value {
                    Ok(e) => match &e.ci {
                        Ok(ci) => (Some(e.r), Some(ci.lower), Some(ci.upper)),
                        Err(_) => (Some(e.r), None, None),
                    },
                    Err(_) => (None, None, None),
                };
                CorrelationRecord {
                    trait_x: traits[p.x].name().to_string(),
                    trait_y: traits[p.y].name().to_string(),
                    cov_xy: p.cov_xy,
                    cov_yx: p.cov_yx,
                    cov_xx: m.covariance[p.x],
                    cov_yy: m.covariance[p.y],
                    r,
                    ci_low,
                    ci_high,
                    note: note(traits, p),
                }
            })
            .collect();
        out.push(CorrelationMatrix {
            encoding,
            generations,
            traits: traits.iter().map(|t| t.name().to_string()).collect(),
            runs,
            records: m.records,
            families: m.families,
            left_out,
            heritability: m.heritability.clone(),
            pairs,
        });
    }
    out
}

impl CorrelationMatrix {
    /// The pair of traits `a` and `b` (either order).
    pub fn pair(&self, a: &str, b: &str) -> Option<&CorrelationRecord> {
        self.pairs
            .iter()
            .find(|p| (p.trait_x == a && p.trait_y == b) || (p.trait_x == b && p.trait_y == a))
    }

    /// The matrix as a table: one row and one column per trait, r_A with its interval off the diagonal, the
    /// offspring-on-midparent h² on it.
    pub fn table(&self) -> Table {
        let name = crate::report::stem(&[
            "genetic_correlations",
            &self.encoding,
            self.generations.stem(),
        ]);
        let title = format!(
            "Genetic correlations r_A [95 % interval], {} encoding, {} ({} offspring in {} families, {} runs); \
             diagonal: h²",
            self.encoding,
            self.generations.label(),
            self.records,
            self.families,
            self.runs
        );
        let mut columns = vec!["trait"];
        columns.extend(self.traits.iter().map(String::as_str));
        let mut t = Table::new(&name, &title, &columns);
        for (i, x) in self.traits.iter().enumerate() {
            let mut row = vec![Cell::text(x)];
            for (j, y) in self.traits.iter().enumerate() {
                if i == j {
                    row.push(match self.heritability[i] {
                        Some(h) => Cell::text(format!("h² {}", number(h))),
                        None => Cell::text("h² undefined"),
                    });
                    continue;
                }
                let p = self.pair(x, y).expect("every pair");
                row.push(Cell::text(match (p.r, p.ci_low, p.ci_high) {
                    (Some(r), Some(l), Some(u)) => crate::format::with_interval(r, l, u),
                    (Some(r), ..) => format!("{} (no interval)", number(r)),
                    _ => "not estimable".to_string(),
                }));
            }
            t.push(row);
        }
        t
    }
}

/// Every pair of every matrix as one long table (the figures and notes behind the matrices).
pub fn pairs_table(matrices: &[CorrelationMatrix]) -> Table {
    let mut t = Table::new(
        "genetic_correlations",
        "Genetic correlations from midparent-offspring cross-covariances, every pair of traits",
        &[
            "encoding",
            "generations",
            "trait_x",
            "trait_y",
            "records",
            "families",
            "cov_xy",
            "cov_yx",
            "cov_xx",
            "cov_yy",
            "r_a",
            "ci_low",
            "ci_high",
            "note",
        ],
    );
    for m in matrices {
        for p in &m.pairs {
            t.push(vec![
                Cell::text(&m.encoding),
                Cell::text(m.generations.label()),
                Cell::text(&p.trait_x),
                Cell::text(&p.trait_y),
                Cell::int(m.records as i64),
                Cell::int(m.families as i64),
                Cell::num(p.cov_xy),
                Cell::num(p.cov_yx),
                Cell::num(p.cov_xx),
                Cell::num(p.cov_yy),
                Cell::opt(p.r),
                Cell::opt(p.ci_low),
                Cell::opt(p.ci_high),
                Cell::text(&p.note),
            ]);
        }
    }
    t
}
