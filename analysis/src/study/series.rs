//! Per-generation series of a trait per encoding: each run gives one value per generation, and the runs of an
//! encoding are summarised by their median and inter-quartile band.

use super::pairs::offspring_pairs;
use crate::dataset::{Dataset, Run};
use crate::stats::diversity::trait_diversity;
use crate::stats::heritability::{self, Heritability};
use crate::stats::summary::{Band, median};
use crate::table::{Cell, Table};
use crate::traits::Trait;

/// What a series shows.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Metric {
    /// The population median of the trait.
    Median,
    /// The change of the population median from the previous generation.
    Increment,
    /// h^2 between this generation (parents) and the next (offspring).
    Heritability,
    /// Median over the population of each individual's mean absolute difference to the others.
    Diversity,
}

impl Metric {
    /// Every metric, in panel order.
    pub const ALL: [Metric; 4] = [
        Metric::Median,
        Metric::Increment,
        Metric::Heritability,
        Metric::Diversity,
    ];

    /// Short name for columns and files.
    pub fn name(self) -> &'static str {
        match self {
            Metric::Median => "median",
            Metric::Increment => "increment",
            Metric::Heritability => "h2",
            Metric::Diversity => "diversity",
        }
    }

    /// Panel title.
    pub fn title(self, t: Trait) -> String {
        match self {
            Metric::Median => format!("median {t}"),
            Metric::Increment => format!("increment of the median {t}"),
            Metric::Heritability => format!("heritability h² of {t} (g → g+1)"),
            Metric::Diversity => format!("diversity of {t}"),
        }
    }
}

/// One run's values of every metric, by generation.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSeries {
    /// Population median per generation.
    pub median: Vec<Option<f64>>,
    /// Change of the median from the previous generation.
    pub increment: Vec<Option<f64>>,
    /// h^2 from generation g to g+1, at index g.
    pub heritability: Vec<Option<f64>>,
    /// Diversity per generation.
    pub diversity: Vec<Option<f64>>,
}

impl RunSeries {
    /// Every metric of `t` over the complete generations of `run`.
    pub fn of(run: &Run, t: Trait) -> RunSeries {
        let complete = run.complete_generations();
        let values: Vec<Vec<f64>> = run.generations[..complete]
            .iter()
            .map(|g| g.iter().filter_map(|i| i.get(t)).collect())
            .collect();
        let median: Vec<Option<f64>> = values.iter().map(|v| median(v)).collect();
        let increment = (0..complete)
            .map(
                |g| match (g.checked_sub(1).and_then(|p| median[p]), median[g]) {
                    (Some(before), Some(now)) => Some(now - before),
                    _ => None,
                },
            )
            .collect();
        let heritability = (0..complete)
            .map(|g| {
                let pairs = offspring_pairs(run, t, g + 1);
                match heritability::estimate(&pairs.pairs, None) {
                    Heritability::Defined(e) => Some(e.h2()),
                    Heritability::Undefined(_) => None,
                }
            })
            .collect();
        let diversity = values.iter().map(|v| trait_diversity(v)).collect();
        RunSeries {
            median,
            increment,
            heritability,
            diversity,
        }
    }

    /// The values of one metric.
    pub fn get(&self, m: Metric) -> &[Option<f64>] {
        match m {
            Metric::Median => &self.median,
            Metric::Increment => &self.increment,
            Metric::Heritability => &self.heritability,
            Metric::Diversity => &self.diversity,
        }
    }
}

/// Values by generation summarised over runs; `None` where no run has a value (a gap, never NaN).
pub type BandSeries = Vec<Option<Band>>;

/// Summarises per-run series: at each generation, the band of the runs that have a value there.
pub fn summarise(per_run: &[&[Option<f64>]]) -> BandSeries {
    let len = per_run.iter().map(|s| s.len()).max().unwrap_or(0);
    (0..len)
        .map(|g| {
            let v: Vec<f64> = per_run
                .iter()
                .filter_map(|s| s.get(g).copied().flatten())
                .collect();
            Band::of(&v)
        })
        .collect()
}

/// Every metric of one trait for one encoding.
#[derive(Debug, Clone, PartialEq)]
pub struct EncodingSeries {
    /// Encoding.
    pub encoding: String,
    /// Runs of the encoding.
    pub runs: usize,
    /// Bands per metric, in [`Metric::ALL`] order.
    pub metrics: [BandSeries; 4],
}

impl EncodingSeries {
    /// The bands of one metric.
    pub fn get(&self, m: Metric) -> &BandSeries {
        &self.metrics[Metric::ALL.iter().position(|&x| x == m).unwrap_or(0)]
    }
}

/// Every metric of `t` per encoding.
pub fn trait_series(dataset: &Dataset, t: Trait) -> Vec<EncodingSeries> {
    dataset
        .encodings()
        .into_iter()
        .map(|encoding| {
            let runs: Vec<RunSeries> = dataset
                .runs_of(&encoding)
                .map(|r| RunSeries::of(r, t))
                .collect();
            let metrics = Metric::ALL.map(|m| {
                let per_run: Vec<&[Option<f64>]> = runs.iter().map(|r| r.get(m)).collect();
                summarise(&per_run)
            });
            EncodingSeries {
                encoding,
                runs: runs.len(),
                metrics,
            }
        })
        .collect()
}

/// The series of one trait as a table with one row per encoding and generation: the compact one for reading
/// (median and IQR as text) and the full one for CSV (quartiles as numbers).
pub fn series_tables(t: Trait, series: &[EncodingSeries]) -> (Table, Table) {
    let name = format!("series_{t}");
    let title = format!("Per-generation series of {t} (median over runs, IQR in brackets)");
    let mut compact_columns = vec!["encoding", "generation", "runs"];
    let mut full_columns = compact_columns.clone();
    let full_names: Vec<[String; 3]> = Metric::ALL
        .iter()
        .map(|m| {
            [
                m.name().to_string(),
                format!("{}_q1", m.name()),
                format!("{}_q3", m.name()),
            ]
        })
        .collect();
    for (m, names) in Metric::ALL.iter().zip(&full_names) {
        compact_columns.push(m.name());
        compact_columns.push("IQR");
        full_columns.extend(names.iter().map(String::as_str));
    }
    let mut compact = Table::new(&name, &title, &compact_columns);
    let mut full = Table::new(&name, &title, &full_columns);
    for s in series {
        let len = s.metrics.iter().map(Vec::len).max().unwrap_or(0);
        for g in 0..len {
            let bands: Vec<Option<Band>> = s
                .metrics
                .iter()
                .map(|v| v.get(g).copied().flatten())
                .collect();
            let runs = bands.iter().flatten().map(|b| b.n).max().unwrap_or(0);
            let head = vec![
                Cell::text(&s.encoding),
                Cell::int(g as i64),
                Cell::int(runs as i64),
            ];
            let mut c = head.clone();
            let mut f = head;
            for b in &bands {
                c.push(Cell::opt(b.map(|b| b.median)));
                c.push(match b {
                    Some(b) if b.n > 1 => Cell::text(format!(
                        "[{}, {}]",
                        crate::format::number(b.q1),
                        crate::format::number(b.q3)
                    )),
                    _ => Cell::Empty,
                });
                f.push(Cell::opt(b.map(|b| b.median)));
                f.push(Cell::opt(b.map(|b| b.q1)));
                f.push(Cell::opt(b.map(|b| b.q3)));
            }
            compact.push(c);
            full.push(f);
        }
    }
    (compact, full)
}
