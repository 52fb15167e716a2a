//! Diversity in the whole trait space: traits min-max normalised over the whole data set, then per individual
//! the mean Euclidean distance to the others of its generation, and the median over the population.

use super::series::{BandSeries, summarise};
use crate::dataset::{Dataset, Individual, Run};
use crate::stats::diversity::{MinMax, space_diversity};
use crate::table::{Cell, Table};
use crate::traits::Trait;

/// The normalised trait space.
#[derive(Debug, Clone, PartialEq)]
pub struct Space {
    /// Its axes.
    pub traits: Vec<Trait>,
    /// The normalisation of each axis.
    pub scales: Vec<MinMax>,
}

impl Space {
    /// Fits the normalisation on every evaluated individual of the data set; `None` when a trait has no value.
    pub fn fit(dataset: &Dataset, traits: &[Trait]) -> Option<Space> {
        let scales = traits
            .iter()
            .map(|&t| MinMax::fit(dataset.evaluated().filter_map(|i| i.get(t))))
            .collect::<Option<Vec<_>>>()?;
        Some(Space {
            traits: traits.to_vec(),
            scales,
        })
    }

    /// The individual's normalised point, if it has every trait.
    pub fn point(&self, i: &Individual) -> Option<Vec<f64>> {
        self.traits
            .iter()
            .zip(&self.scales)
            .map(|(&t, s)| i.get(t).map(|v| s.apply(v)))
            .collect()
    }

    /// Diversity per complete generation of one run.
    pub fn run_diversity(&self, run: &Run) -> Vec<Option<f64>> {
        run.generations[..run.complete_generations()]
            .iter()
            .map(|g| {
                let points: Vec<Vec<f64>> = g.iter().filter_map(|i| self.point(i)).collect();
                space_diversity(&points)
            })
            .collect()
    }
}

/// Overall diversity per encoding, summarised over runs.
pub fn overall_diversity(dataset: &Dataset, space: &Space) -> Vec<(String, BandSeries)> {
    dataset
        .encodings()
        .into_iter()
        .map(|e| {
            let runs: Vec<Vec<Option<f64>>> = dataset
                .runs_of(&e)
                .map(|r| space.run_diversity(r))
                .collect();
            let refs: Vec<&[Option<f64>]> = runs.iter().map(Vec::as_slice).collect();
            (e, summarise(&refs))
        })
        .collect()
}

/// The overall diversity as a table.
pub fn overall_table(series: &[(String, BandSeries)], space: &Space) -> Table {
    let axes = space
        .traits
        .iter()
        .map(|t| t.name())
        .collect::<Vec<_>>()
        .join(", ");
    let mut t = Table::new(
        "overall_diversity",
        &format!("Overall diversity in the normalised trait space ({axes})"),
        &["encoding", "generation", "runs", "diversity", "q1", "q3"],
    );
    for (encoding, bands) in series {
        for (g, b) in bands.iter().enumerate() {
            t.push(vec![
                Cell::text(encoding),
                Cell::int(g as i64),
                Cell::int(b.map_or(0, |b| b.n) as i64),
                Cell::opt(b.map(|b| b.median)),
                Cell::opt(b.map(|b| b.q1)),
                Cell::opt(b.map(|b| b.q3)),
            ]);
        }
    }
    t
}
