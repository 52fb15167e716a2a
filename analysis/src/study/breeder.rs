//! The breeder's equation R = h^2 S per generation, a check the paper does not make: the selection
//! differential of fitness, the response it predicts, and the response the run realised.

use super::pairs::offspring_pairs;
use super::series::summarise;
use crate::dataset::{Dataset, Run, Status};
use crate::stats::heritability::{self, Heritability};
use crate::stats::summary::{Band, mean};
use crate::table::{Cell, Table};
use crate::traits::Trait;

/// The breeder's equation for parents in generation `generation` of one run and their offspring.
#[derive(Debug, Clone, PartialEq)]
pub struct BreederRow {
    /// Which run.
    pub run: String,
    /// Encoding.
    pub encoding: String,
    /// Parent generation g (offspring in g+1).
    pub generation: usize,
    /// Mean fitness of generation g.
    pub population_mean: f64,
    /// Mean fitness of the selected parents, each counted once per child it parented.
    pub selected_mean: f64,
    /// S = selected mean - population mean.
    pub selection_differential: f64,
    /// h^2 of fitness from g to g+1, when defined.
    pub h2: Option<f64>,
    /// h^2 S, when h^2 is defined.
    pub predicted: Option<f64>,
    /// Mean fitness of generation g+1 minus that of g.
    pub realised: f64,
    /// The sample variances of fitness in generations g and g+1 (zero with fewer than two values).
    pub variances: [f64; 2],
    /// Robots with a fitness in generations g and g+1.
    pub counts: [usize; 2],
    /// How unevenly generation g's robots were used as parents: Σ w_i² − 1/n over its n robots with a
    /// fitness, w_i the share of the parent slots robot i filled (0 when every robot is used equally).
    pub concentration: f64,
}

/// The sample variance of `values` (zero for fewer than two, which have no spread to measure).
fn variance(values: &[f64]) -> f64 {
    match mean(values) {
        Some(m) if values.len() > 1 => {
            values.iter().map(|v| (v - m).powi(2)).sum::<f64>() / (values.len() - 1) as f64
        }
        _ => 0.0,
    }
}

/// The rows of one run, for every parent generation whose offspring generation is complete.
pub fn run_rows(run: &Run) -> Vec<BreederRow> {
    let complete = run.complete_generations();
    let fitness = |i: &crate::dataset::Individual| i.get(Trait::FITNESS);
    let mut rows = Vec::new();
    for g in 0..complete.saturating_sub(1) {
        let parents: Vec<f64> = run.generations[g].iter().filter_map(fitness).collect();
        let children: Vec<f64> = run.generations[g + 1].iter().filter_map(fitness).collect();
        let selected_robots: Vec<&crate::dataset::Individual> = run.generations[g + 1]
            .iter()
            .flat_map(|c| c.parents.iter())
            .filter_map(|&p| run.individual(p))
            .filter(|p| p.status == Status::Ok && fitness(p).is_some())
            .collect();
        let selected: Vec<f64> = selected_robots.iter().filter_map(|p| fitness(p)).collect();
        // Ordered, so that the sum below is the same in every run of the program.
        let mut uses: std::collections::BTreeMap<i64, usize> = Default::default();
        for p in &selected_robots {
            *uses.entry(p.id).or_default() += 1;
        }
        let slots = selected_robots.len().max(1) as f64;
        let concentration = uses
            .values()
            .map(|&c| (c as f64 / slots).powi(2))
            .sum::<f64>()
            - 1.0 / parents.len().max(1) as f64;
        let (Some(population_mean), Some(selected_mean), Some(offspring_mean)) =
            (mean(&parents), mean(&selected), mean(&children))
        else {
            continue;
        };
        let s = selected_mean - population_mean;
        let h2 = match heritability::estimate(
            &offspring_pairs(run, Trait::FITNESS, g + 1).pairs,
            None,
        ) {
            Heritability::Defined(e) => Some(e.h2()),
            Heritability::Undefined(_) => None,
        };
        rows.push(BreederRow {
            run: run.label(),
            encoding: run.encoding.clone(),
            generation: g,
            population_mean,
            selected_mean,
            selection_differential: s,
            h2,
            predicted: h2.map(|h| h * s),
            realised: offspring_mean - population_mean,
            variances: [variance(&parents), variance(&children)],
            counts: [parents.len(), children.len()],
            concentration,
        });
    }
    rows
}

/// Every run's rows.
pub fn all_rows(dataset: &Dataset) -> Vec<BreederRow> {
    dataset.runs.iter().flat_map(run_rows).collect()
}

/// Medians over runs of S, h^2 S and R per encoding and parent generation.
#[derive(Debug, Clone, PartialEq)]
pub struct BreederSummary {
    /// Encoding.
    pub encoding: String,
    /// Per parent generation: (S, predicted, realised) bands over runs.
    pub generations: Vec<[Option<Band>; 3]>,
}

/// Summarises rows per encoding.
pub fn summarise_rows(dataset: &Dataset, rows: &[BreederRow]) -> Vec<BreederSummary> {
    dataset
        .encodings()
        .into_iter()
        .map(|encoding| {
            let mine: Vec<&BreederRow> = rows.iter().filter(|r| r.encoding == encoding).collect();
            let len = mine.iter().map(|r| r.generation + 1).max().unwrap_or(0);
            let column = |f: &dyn Fn(&BreederRow) -> Option<f64>| -> Vec<Option<Band>> {
                let mut by_run: std::collections::BTreeMap<&str, Vec<Option<f64>>> =
                    Default::default();
                for r in &mine {
                    let v = by_run.entry(&r.run).or_insert_with(|| vec![None; len]);
                    v[r.generation] = f(r);
                }
                let refs: Vec<&[Option<f64>]> = by_run.values().map(Vec::as_slice).collect();
                let mut s = summarise(&refs);
                s.resize(len, None);
                s
            };
            let s = column(&|r| Some(r.selection_differential));
            let p = column(&|r| r.predicted);
            let q = column(&|r| Some(r.realised));
            BreederSummary {
                encoding,
                generations: (0..len).map(|g| [s[g], p[g], q[g]]).collect(),
            }
        })
        .collect()
}

/// Per-run rows as a table.
pub fn runs_table(rows: &[BreederRow]) -> Table {
    let mut t = Table::new(
        "breeders_equation_runs",
        "Breeder's equation per run: S, predicted response h² S and realised response R of fitness",
        &[
            "run",
            "encoding",
            "generation",
            "population_mean",
            "selected_mean",
            "S",
            "h2",
            "predicted_R",
            "realised_R",
        ],
    );
    for r in rows {
        t.push(vec![
            Cell::text(&r.run),
            Cell::text(&r.encoding),
            Cell::int(r.generation as i64),
            Cell::num(r.population_mean),
            Cell::num(r.selected_mean),
            Cell::num(r.selection_differential),
            Cell::opt(r.h2),
            Cell::opt(r.predicted),
            Cell::num(r.realised),
        ]);
    }
    t
}

/// The summary as a table (medians over runs).
pub fn summary_table(summary: &[BreederSummary]) -> Table {
    let mut t = Table::new(
        "breeders_equation",
        "Breeder's equation per encoding (medians over runs): S, predicted h² S and realised R of fitness",
        &[
            "encoding",
            "generation",
            "runs",
            "S",
            "predicted_R",
            "realised_R",
        ],
    );
    for s in summary {
        for (g, [sel, pred, real]) in s.generations.iter().enumerate() {
            let runs = [sel, pred, real]
                .iter()
                .filter_map(|b| b.map(|b| b.n))
                .max()
                .unwrap_or(0);
            t.push(vec![
                Cell::text(&s.encoding),
                Cell::int(g as i64),
                Cell::int(runs as i64),
                Cell::opt(sel.map(|b| b.median)),
                Cell::opt(pred.map(|b| b.median)),
                Cell::opt(real.map(|b| b.median)),
            ]);
        }
    }
    t
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dataset::{Individual, Run};

    fn ind(id: i64, generation: u32, parents: &[i64], fitness: Option<f64>) -> Individual {
        let mut traits = [None; Trait::COUNT];
        traits[Trait::FITNESS.index()] = fitness;
        Individual {
            id,
            generation,
            position: id as u32,
            parents: parents.to_vec(),
            shares: None,
            status: if fitness.is_some() {
                Status::Ok
            } else {
                Status::Failed
            },
            traits,
        }
    }

    #[test]
    fn the_breeders_equation_by_hand() {
        // Generation 0: fitness 1, 2, 3, 4, mean 2.5. Generation 1: children of (4, 3), (4, 2), (4, 3), (3, 1)
        // with fitness 3.5, 3, 4 and a failed evaluation.
        // Selected parents, once per child: 4, 3, 4, 2, 4, 3, 3, 1 -> 24 / 8 = 3, so S = 3 - 2.5 = 0.5.
        // Realised: offspring mean (3.5 + 3 + 4) / 3 = 3.5, minus 2.5 = 1.
        // h^2: pairs (3.5, 3.5), (3, 3), (3.5, 4); x mean 10/3, dx = 1/6, -1/3, 1/6, Sxx = 1/6;
        // y mean 3.5, dy = 0, -0.5, 0.5, Sxy = 1/6 + 1/12 = 1/4; slope = 1.5; predicted = 1.5 * 0.5 = 0.75.
        let individuals = vec![
            ind(1, 0, &[], Some(1.0)),
            ind(2, 0, &[], Some(2.0)),
            ind(3, 0, &[], Some(3.0)),
            ind(4, 0, &[], Some(4.0)),
            ind(5, 1, &[4, 3], Some(3.5)),
            ind(6, 1, &[4, 2], Some(3.0)),
            ind(7, 1, &[4, 3], Some(4.0)),
            ind(8, 1, &[3, 1], None),
        ];
        let run = Run::new(
            "t.sqlite".into(),
            1,
            "t".into(),
            "tree".into(),
            "speed".into(),
            0,
            1,
            4,
            2,
            true,
            individuals,
        );
        let rows = run_rows(&run);
        assert_eq!(rows.len(), 1);
        let r = &rows[0];
        assert_eq!((r.population_mean, r.selected_mean), (2.5, 3.0));
        assert_eq!(r.selection_differential, 0.5);
        assert_eq!(r.realised, 1.0);
        // Generation 0: squares 2.25 + 0.25 + 0.25 + 2.25 = 5 over 3; generation 1: mean 3.5, squares
        // 0 + 0.25 + 0.25 over 2.
        assert!((r.variances[0] - 5.0 / 3.0).abs() < 1e-12);
        assert!((r.variances[1] - 0.25).abs() < 1e-12);
        assert_eq!(r.counts, [4, 3]);
        // Parent slots: robot 4 three times, 3 three times, 2 once, 1 once, of 8: shares 3/8, 3/8, 1/8, 1/8,
        // squares (9 + 9 + 1 + 1) / 64 = 20/64, less 1/4.
        assert!((r.concentration - (20.0 / 64.0 - 0.25)).abs() < 1e-12);
        let h2 = r.h2.unwrap();
        assert!((h2 - 1.5).abs() < 1e-12, "{h2}");
        assert!((r.predicted.unwrap() - 0.75).abs() < 1e-12);
        let pairs = crate::study::pairs::offspring_pairs(&run, Trait::FITNESS, 1);
        assert_eq!(
            (
                pairs.pairs.len(),
                pairs.left_out.failed,
                pairs.left_out.missing
            ),
            (3, 1, 0)
        );
    }
}
