//! A trait's heritability in each environment of a list beyond the first generation: the animal model over
//! the whole pedigree (runs pooled), and h² from each generation to the next, the runs as evaluated in each
//! environment alone. The first generation's table is [`super::environments::heritability_by_environment`].

use super::animal::{AnimalRow, Scope, animal_rows};
use super::series::{BandSeries, Metric, trait_series};
use crate::dataset::Dataset;
use crate::error::Result;
use crate::format::with_interval;
use crate::stats::animal::Inheritance;
use crate::table::{Cell, Table};
use crate::traits::Trait;

/// The animal model's h² of one trait of one encoding in each environment.
#[derive(Debug, Clone, PartialEq)]
pub struct AnimalByEnvironment {
    /// Encoding.
    pub encoding: String,
    /// The trait.
    pub trait_: Trait,
    /// Per environment (list order) its name and the fit: over the pooled runs, or the one run's.
    pub fits: Vec<(String, AnimalRow)>,
}

/// The animal model (Mendelian A, generation and run fixed effects) of each of `traits` in each
/// environment, per encoding: each environment's records read as the trait of its own.
pub fn animal_by_environment(
    dataset: &Dataset,
    traits: &[Trait],
) -> Result<Vec<AnimalByEnvironment>> {
    let mut out: Vec<AnimalByEnvironment> = Vec::new();
    for name in dataset.environment_names() {
        let rows = animal_rows(
            &dataset.in_environment(&name),
            traits,
            Inheritance::Mendelian,
            |_| {},
        )?;
        for row in rows.into_iter().filter(|r| covers_every_run(dataset, r)) {
            let t = traits
                .iter()
                .copied()
                .find(|t| t.name() == row.trait_name)
                .expect("a row of one of the traits asked for");
            match out
                .iter_mut()
                .find(|a| a.encoding == row.encoding && a.trait_ == t)
            {
                Some(a) => a.fits.push((name.clone(), row)),
                None => out.push(AnimalByEnvironment {
                    encoding: row.encoding.clone(),
                    trait_: t,
                    fits: vec![(name.clone(), row)],
                }),
            }
        }
    }
    Ok(out)
}

/// The pooled fit, or the run's own when its encoding has one run.
fn covers_every_run(dataset: &Dataset, row: &AnimalRow) -> bool {
    match row.scope {
        Scope::Pooled { .. } => true,
        Scope::Run { .. } => dataset.runs_of(&row.encoding).count() == 1,
    }
}

/// h² [95 % interval] by the animal model per encoding and trait (rows) and environment (columns).
pub fn animal_by_environment_table(results: &[AnimalByEnvironment]) -> Table {
    let names: Vec<&str> = results
        .first()
        .map(|a| a.fits.iter().map(|(n, _)| n.as_str()).collect())
        .unwrap_or_default();
    let mut columns = vec!["encoding", "trait", "generations", "records"];
    columns.extend(&names);
    let mut t = Table::new(
        "heritability_by_environment_animal",
        "h² by the animal model over the whole pedigree in each environment [95 % interval]",
        &columns,
    );
    for a in results {
        let first = a.fits.first().map(|(_, r)| r);
        let mut cells = vec![
            Cell::text(&a.encoding),
            Cell::text(a.trait_.name()),
            Cell::int(first.map_or(0, |r| r.generations as i64)),
            Cell::int(first.map_or(0, |r| r.fit.counts.records as i64)),
        ];
        for (_, r) in &a.fits {
            cells.push(Cell::text(match r.fit.outcome.estimate() {
                Some(e) => with_interval(e.h2, e.interval.lower, e.interval.upper),
                None => r.note.clone(),
            }));
        }
        t.push(cells);
    }
    t
}

/// h² of one trait from each generation to the next in each environment, per encoding: the median over its
/// runs with the inter-quartile band, by generation.
#[derive(Debug, Clone, PartialEq)]
pub struct SeriesByEnvironment {
    /// Encoding.
    pub encoding: String,
    /// Runs summarised.
    pub runs: usize,
    /// Per environment (list order) its name and h² from generation g to g + 1 at index g.
    pub series: Vec<(String, BandSeries)>,
}

/// h² of `t` from each generation to the next in each environment, per encoding.
pub fn heritability_series_by_environment(dataset: &Dataset, t: Trait) -> Vec<SeriesByEnvironment> {
    let mut out: Vec<SeriesByEnvironment> = Vec::new();
    for name in dataset.environment_names() {
        for s in trait_series(&dataset.in_environment(&name), t) {
            let h2 = s.get(Metric::Heritability).clone();
            match out.iter_mut().find(|e| e.encoding == s.encoding) {
                Some(e) => e.series.push((name.clone(), h2)),
                None => out.push(SeriesByEnvironment {
                    encoding: s.encoding,
                    runs: s.runs,
                    series: vec![(name.clone(), h2)],
                }),
            }
        }
    }
    out
}

/// The series as a table: one row per encoding and generation, the median over runs in each environment.
pub fn series_by_environment_table(t: Trait, results: &[SeriesByEnvironment]) -> Table {
    let names: Vec<&str> = results
        .first()
        .map(|s| s.series.iter().map(|(n, _)| n.as_str()).collect())
        .unwrap_or_default();
    let mut columns = vec!["encoding", "generation"];
    columns.extend(&names);
    let mut table = Table::new(
        &format!("heritability_by_environment_series_{}", t.name()),
        &format!(
            "h² of {t} from each generation to the next in each environment (median over runs)"
        ),
        &columns,
    );
    for s in results {
        let generations = s.series.iter().map(|(_, b)| b.len()).max().unwrap_or(0);
        for g in 0..generations {
            let mut cells = vec![Cell::text(&s.encoding), Cell::int(g as i64)];
            for (_, bands) in &s.series {
                cells.push(Cell::opt(bands.get(g).copied().flatten().map(|b| b.median)));
            }
            table.push(cells);
        }
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::environments::tests::run;

    #[test]
    fn each_environment_has_its_own_heritability_over_the_whole_pedigree_and_each_generation() {
        // Speed in "b" is a damped copy of the genetic value in "a", with the same wobble: less heritable.
        let d = Dataset {
            runs: vec![run(150, |g| 0.2 * g)],
        };
        let animal = animal_by_environment(&d, &[Trait::SPEED]).unwrap();
        assert_eq!(animal.len(), 1);
        let names: Vec<&str> = animal[0].fits.iter().map(|(n, _)| n.as_str()).collect();
        assert_eq!(names, ["a", "b"]);
        let h2: Vec<f64> = animal[0]
            .fits
            .iter()
            .map(|(_, r)| r.fit.outcome.estimate().expect("estimable").h2)
            .collect();
        assert!(h2.iter().all(|h| (0.0..=1.0).contains(h)), "{h2:?}");
        assert!(
            h2[1] < h2[0],
            "each environment is fitted to its own records: {h2:?}"
        );
        let table = animal_by_environment_table(&animal);
        assert_eq!(table.rows.len(), 1);

        let series = heritability_series_by_environment(&d, Trait::SPEED);
        assert_eq!(series.len(), 1);
        assert_eq!(series[0].series.len(), 2);
        let table = series_by_environment_table(Trait::SPEED, &series);
        assert!(!table.rows.is_empty());
    }
}
