//! The animal model over the runs of a data set: each run's pedigree (its complete generations) fitted per
//! trait with generation as a fixed effect, and every run of an encoding pooled with run and generation fixed.
//!
//! A run's pedigree is built strictly ([`Pedigree::new`]): generation 0 has no parents and every later
//! robot's parents are robots of the previous generation of the same run, so a parent that is not there means
//! a broken database, which is said, rather than a robot quietly made a founder (that would cut its ties to
//! the rest of the pedigree and bias h²). Robots whose evaluation failed, or that lack the trait, stay in A
//! without a record, so their relatives stay related through them.

use crate::dataset::{Dataset, Individual, Run};
use crate::error::{AnalysisError, Result};
use crate::format;
use crate::stats::animal::{
    AnimalModel, Fit, Inheritance, Observation, Outcome, Pedigree, PedigreeRecord, UnknownParents,
};
use crate::table::{Cell, Table};
use crate::traits::Trait;
use serde::Serialize;
use sim::schema::TraitKind;

/// Ids of different runs pooled in one pedigree are offset by the run's index times this, as two databases
/// can hold the same row id.
const RUN_STRIDE: u64 = 1 << 40;

/// What one fit covers.
#[derive(Debug, Clone, PartialEq, Eq, Serialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum Scope {
    /// One run, generation as a fixed effect.
    Run {
        /// The run's label (database file, experiment, run index).
        label: String,
    },
    /// Every run of the encoding, run and generation as fixed effects.
    Pooled {
        /// Runs pooled.
        runs: usize,
    },
}

impl Scope {
    /// The run's label, or "pooled (N runs)".
    pub fn label(&self) -> String {
        match self {
            Scope::Run { label } => label.clone(),
            Scope::Pooled { runs } => format!("pooled ({runs} runs)"),
        }
    }
}

/// The animal model of one trait over one scope.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct AnimalRow {
    /// Encoding.
    pub encoding: String,
    /// Trait name.
    #[serde(rename = "trait")]
    pub trait_name: String,
    /// What the relationship matrix assumes.
    pub inheritance: Inheritance,
    /// One run or the pool.
    pub scope: Scope,
    /// Complete generations in the pedigree (the largest over the pooled runs).
    pub generations: usize,
    /// Sizes and estimates, or why there are none.
    pub fit: Fit,
    /// Under mosaic inheritance, children whose shares were neither stored nor recovered, taken as half each.
    pub unknown_shares: usize,
    /// In words: why h² is not estimable, or that it is at a boundary or its interval is clipped (empty
    /// otherwise).
    pub note: String,
}

impl AnimalRow {
    fn new(
        encoding: &str,
        t: Trait,
        inheritance: Inheritance,
        (scope, generations): (Scope, usize),
        fit: Fit,
        unknown_shares: usize,
    ) -> AnimalRow {
        let mut row = AnimalRow {
            encoding: encoding.to_string(),
            trait_name: t.name().to_string(),
            inheritance,
            scope,
            generations,
            fit,
            unknown_shares,
            note: String::new(),
        };
        row.note = note(&row);
        row
    }

    /// h² with its interval, or the note saying why there is none: a line of progress.
    pub fn note_or_h2(&self) -> String {
        match self.fit.outcome.estimate() {
            Some(e) => format!(
                "h² {}{}",
                format::with_interval(e.h2, e.interval.lower, e.interval.upper),
                if self.note.is_empty() {
                    String::new()
                } else {
                    format!(" ({})", self.note)
                }
            ),
            None => self.note.clone(),
        }
    }
}

/// One run's pedigree and its number of complete generations.
struct RunPedigree {
    pedigree: Pedigree,
    generations: usize,
    /// Children whose shares were unknown and taken as half each.
    unknown_shares: usize,
}

/// Which of a child's shares weigh its parents, for a trait under mosaic inheritance: the body's for a trait
/// of the body, the mean of the body's and the brain's for one of motion (and fitness), which both build.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
enum Weighting {
    /// Half each, whatever crossover did.
    Halves,
    /// The body's shares.
    Body,
    /// The mean of the body's and the brain's shares.
    Whole,
}

impl Weighting {
    fn of(inheritance: Inheritance, t: Trait) -> Weighting {
        match (inheritance, t.descriptor().map(|d| d.kind)) {
            (Inheritance::Mendelian, _) => Weighting::Halves,
            (Inheritance::Mosaic, Some(TraitKind::Morphological)) => Weighting::Body,
            (Inheritance::Mosaic, _) => Weighting::Whole,
        }
    }

    fn inheritance(self) -> Inheritance {
        match self {
            Weighting::Halves => Inheritance::Mendelian,
            Weighting::Body | Weighting::Whole => Inheritance::Mosaic,
        }
    }

    /// The first parent's share of `individual`; `None` when it is not known (neither stored nor recovered).
    fn share(self, individual: &Individual) -> Option<f64> {
        match self {
            Weighting::Halves => Some(0.5),
            Weighting::Body => individual.shares.map(|s| s.body),
            Weighting::Whole => individual.shares.map(|s| 0.5 * (s.body + s.brain)),
        }
    }
}

/// The robots of the complete generations of `run`, as pedigree records with ids offset by `offset`, and
/// the number of children whose shares are unknown and taken as half each.
fn pedigree_records(
    run: &Run,
    offset: u64,
    weighting: Weighting,
) -> Result<(Vec<PedigreeRecord>, usize)> {
    let id = |i: i64| -> Result<u64> {
        u64::try_from(i)
            .ok()
            .filter(|&v| v < RUN_STRIDE)
            .map(|v| v + offset)
            .ok_or_else(|| bad_pedigree(run, format!("row id {i} is outside 0 to 2^40")))
    };
    let mut records = Vec::new();
    let mut unknown = 0;
    for individual in run.generations[..run.complete_generations()]
        .iter()
        .flatten()
    {
        let parents: Vec<u64> = individual
            .parents
            .iter()
            .map(|&p| id(p))
            .collect::<Result<_>>()?;
        if parents.len() > 2 {
            return Err(bad_pedigree(
                run,
                format!("robot {} has {} parents", individual.id, parents.len()),
            ));
        }
        let sire_share = if parents.is_empty() {
            0.5
        } else {
            weighting.share(individual).unwrap_or_else(|| {
                unknown += 1;
                0.5
            })
        };
        records.push(PedigreeRecord {
            id: id(individual.id)?,
            sire: parents.first().copied(),
            dam: parents.get(1).copied(),
            sire_share,
        });
    }
    Ok((records, unknown))
}

fn bad_pedigree(run: &Run, reason: String) -> AnalysisError {
    AnalysisError::Pedigree {
        run: run.label(),
        reason,
    }
}

/// The pedigree of the complete generations of `run`, ids as in the database; a parent that is not a robot of
/// the run (or a cycle, or a repeated id) is an error naming the run and the robots.
pub fn pedigree_of(run: &Run) -> Result<Pedigree> {
    pedigree_weighted(run, Weighting::Halves)
}

fn pedigree_weighted(run: &Run, weighting: Weighting) -> Result<Pedigree> {
    Ok(run_pedigree(run, weighting)?.pedigree)
}

fn run_pedigree(run: &Run, weighting: Weighting) -> Result<RunPedigree> {
    let (records, unknown_shares) = pedigree_records(run, 0, weighting)?;
    let pedigree = Pedigree::build_with(&records, UnknownParents::Refuse, weighting.inheritance())
        .map_err(|e| bad_pedigree(run, e.to_string()))?;
    Ok(RunPedigree {
        pedigree,
        generations: run.complete_generations(),
        unknown_shares,
    })
}

/// The id of robot `id` of the `k`-th run of an encoding in the pedigree of the runs pooled
/// ([`encoding_pedigree`]).
pub(crate) fn pooled_id(k: usize, id: i64) -> u64 {
    id as u64 + k as u64 * RUN_STRIDE
}

/// The pedigree of every complete generation of `runs` (one encoding's), ids by [`pooled_id`], with A for
/// `inheritance` weighted for trait `t` (its shares under mosaic inheritance); and the number of children
/// whose shares were unknown and taken as half each.
pub(crate) fn encoding_pedigree(
    runs: &[&Run],
    inheritance: Inheritance,
    t: Trait,
) -> Result<(Pedigree, usize)> {
    let weighting = Weighting::of(inheritance, t);
    let mut records = Vec::new();
    let mut unknown = 0;
    for (k, run) in runs.iter().enumerate() {
        let (r, u) = pedigree_records(run, pooled_id(k, 0), weighting)?;
        records.extend(r);
        unknown += u;
    }
    let pedigree =
        Pedigree::build_with(&records, UnknownParents::Refuse, inheritance).map_err(|e| {
            AnalysisError::Pedigree {
                run: match runs {
                    [run] => run.label(),
                    _ => format!("{} runs pooled", runs.len()),
                },
                reason: e.to_string(),
            }
        })?;
    Ok((pedigree, unknown))
}

/// The records of trait `t` in the complete generations of `run`: (robot, value), every robot evaluated
/// successfully with a value.
fn trait_records(run: &Run, t: Trait) -> impl Iterator<Item = (&Individual, f64)> {
    run.generations[..run.complete_generations()]
        .iter()
        .flatten()
        .filter_map(move |i| i.get(t).map(|v| (i, v)))
}

/// Fits the observations, reusing the model of the previous trait when the same robots have records (the
/// usual case: every trait of a successful evaluation has a value), which saves the symbolic factorisation.
struct Fitter {
    last: Option<(Vec<Observation>, AnimalModel)>,
}

impl Fitter {
    fn new() -> Fitter {
        Fitter { last: None }
    }

    fn fit(
        &mut self,
        pedigree: &Pedigree,
        observations: Vec<Observation>,
        y: &[f64],
        factors: &[&str],
    ) -> Result<Fit> {
        let reuse = matches!(&self.last, Some((o, _)) if *o == observations);
        if !reuse {
            let model = AnimalModel::new(pedigree, &observations, factors)
                .map_err(|e| AnalysisError::Model(e.to_string()))?;
            self.last = Some((observations, model));
        }
        let (_, model) = self.last.as_mut().expect("a model");
        model
            .fit(y)
            .map_err(|e| AnalysisError::Model(e.to_string()))
    }
}

/// The animal model of every trait in `traits` for every encoding, with A built for `inheritance`: each run
/// alone, then (with two runs or more) the runs pooled. `progress` is told of each fit as it is done (the
/// pooled fits of a full study take seconds each). Mosaic inheritance needs every child's shares (stored, or
/// recovered by [`crate::db::recover_shares`]).
pub fn animal_rows(
    dataset: &Dataset,
    traits: &[Trait],
    inheritance: Inheritance,
    mut progress: impl FnMut(&AnimalRow),
) -> Result<Vec<AnimalRow>> {
    let mut rows = Vec::new();
    for encoding in dataset.encodings() {
        let runs: Vec<&Run> = dataset.runs_of(&encoding).collect();
        // The traits in groups that share a relationship matrix, in their order.
        let mut groups: Vec<(Weighting, Vec<Trait>)> = Vec::new();
        for &t in traits {
            let w = Weighting::of(inheritance, t);
            match groups.iter_mut().find(|(g, _)| *g == w) {
                Some((_, ts)) => ts.push(t),
                None => groups.push((w, vec![t])),
            }
        }
        let mut by_scope: Vec<AnimalRow> = Vec::new();
        for (weighting, group) in &groups {
            by_scope.extend(encoding_rows(&encoding, &runs, group, *weighting)?);
        }
        // Runs first, then the pool, each in the order of `traits`.
        let order = |r: &AnimalRow| {
            let scope = match &r.scope {
                Scope::Run { label } => runs.iter().position(|run| run.label() == *label),
                Scope::Pooled { .. } => Some(runs.len()),
            };
            let t = traits.iter().position(|t| t.name() == r.trait_name);
            (scope, t)
        };
        by_scope.sort_by_key(order);
        for row in by_scope {
            progress(&row);
            rows.push(row);
        }
    }
    Ok(rows)
}

/// The rows of `traits` of one encoding's runs, each run and then the pool, on one relationship matrix.
fn encoding_rows(
    encoding: &str,
    runs: &[&Run],
    traits: &[Trait],
    weighting: Weighting,
) -> Result<Vec<AnimalRow>> {
    let inheritance = weighting.inheritance();
    let mut rows = Vec::new();
    let pedigrees: Vec<RunPedigree> = runs
        .iter()
        .map(|r| run_pedigree(r, weighting))
        .collect::<Result<_>>()?;
    for (run, ped) in runs.iter().zip(&pedigrees) {
        let mut fitter = Fitter::new();
        for &t in traits {
            let (observations, y): (Vec<Observation>, Vec<f64>) = trait_records(run, t)
                .map(|(i, v)| {
                    let o = Observation {
                        animal: i.id as u64,
                        levels: vec![i.generation],
                    };
                    (o, v)
                })
                .unzip();
            let fit = fitter.fit(&ped.pedigree, observations, &y, &["generation"])?;
            let scope = Scope::Run { label: run.label() };
            rows.push(AnimalRow::new(
                encoding,
                t,
                inheritance,
                (scope, ped.generations),
                fit,
                ped.unknown_shares,
            ));
        }
    }
    if runs.len() < 2 {
        return Ok(rows);
    }
    let mut records = Vec::new();
    for (k, run) in runs.iter().enumerate() {
        records.extend(pedigree_records(run, k as u64 * RUN_STRIDE, weighting)?.0);
    }
    let unknown_shares = pedigrees.iter().map(|p| p.unknown_shares).sum();
    // Each run's pedigree is valid on its own and their ids are disjoint, so the union is valid.
    let pooled =
        Pedigree::build_with(&records, UnknownParents::Refuse, inheritance).map_err(|e| {
            AnalysisError::Pedigree {
                run: format!("the runs of {encoding} pooled"),
                reason: e.to_string(),
            }
        })?;
    let generations = pedigrees.iter().map(|p| p.generations).max().unwrap_or(0);
    let mut fitter = Fitter::new();
    for &t in traits {
        let mut observations = Vec::new();
        let mut y = Vec::new();
        for (k, run) in runs.iter().enumerate() {
            for (i, v) in trait_records(run, t) {
                observations.push(Observation {
                    animal: i.id as u64 + k as u64 * RUN_STRIDE,
                    levels: vec![i.generation, k as u32],
                });
                y.push(v);
            }
        }
        let fit = fitter.fit(&pooled, observations, &y, &["generation", "run"])?;
        let scope = Scope::Pooled { runs: runs.len() };
        rows.push(AnimalRow::new(
            encoding,
            t,
            inheritance,
            (scope, generations),
            fit,
            unknown_shares,
        ));
    }
    Ok(rows)
}

/// A note on an estimate: a boundary, a clipped interval.
fn note(row: &AnimalRow) -> String {
    match &row.fit.outcome {
        Outcome::NotEstimable(why) => format!("not estimable: {why}"),
        Outcome::Estimated(e) => {
            let mut notes = Vec::new();
            match e.boundary {
                Some(crate::stats::animal::Boundary::Zero) => {
                    notes.push("at the boundary h² = 0".to_string())
                }
                Some(crate::stats::animal::Boundary::Upper) => notes.push(format!(
                    "at the upper end of the search, h² = {}",
                    crate::stats::animal::reml::H2_MAX
                )),
                None => {}
            }
            if e.interval.upper_clipped {
                notes.push("interval reaches 1".to_string());
            }
            if row.unknown_shares > 0 {
                notes.push(format!(
                    "{} children's shares unknown, taken as half each",
                    row.unknown_shares
                ));
            }
            notes.join("; ")
        }
    }
}

/// The rows as a table.
pub fn animal_table(rows: &[AnimalRow]) -> Table {
    let mut t = Table::new(
        "animal_model",
        "Heritability by the animal model (REML over the whole pedigree)",
        &[
            "encoding",
            "trait",
            "inheritance",
            "scope",
            "generations",
            "animals",
            "base",
            "records",
            "h2",
            "se",
            "ci_low",
            "ci_high",
            "sigma2_a",
            "sigma2_e",
            "loglik",
            "note",
        ],
    );
    for r in rows {
        let c = r.fit.counts;
        let mut cells = vec![
            Cell::text(&r.encoding),
            Cell::text(&r.trait_name),
            Cell::text(r.inheritance.name()),
            Cell::text(r.scope.label()),
            Cell::int(r.generations as i64),
            Cell::int(c.animals as i64),
            Cell::int(c.base_animals as i64),
            Cell::int(c.records as i64),
        ];
        match r.fit.outcome.estimate() {
            Some(e) => {
                let d = format::decimals_for(e.interval.upper - e.interval.lower);
                cells.extend([
                    Cell::rounded(e.h2, d),
                    Cell::opt_rounded(e.se, d),
                    Cell::rounded(e.interval.lower, d),
                    Cell::rounded(e.interval.upper, d),
                    Cell::num(e.sigma2_a),
                    Cell::num(e.sigma2_e),
                    Cell::num(e.log_likelihood),
                ]);
            }
            None => cells.extend(std::iter::repeat_n(Cell::Empty, 7)),
        }
        cells.push(Cell::text(&r.note));
        t.push(cells);
    }
    t
}
