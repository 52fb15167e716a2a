//! Parent-offspring pairs of a trait: the offspring's value against the mean of its parents' values.

use crate::dataset::{Dataset, Run, Status};
use crate::stats::heritability::Pair;
use crate::traits::Trait;
use serde::Serialize;

/// Offspring left out of a regression, by reason.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub struct LeftOut {
    /// The offspring's or a parent's evaluation failed.
    pub failed: usize,
    /// Evaluated, but the trait has no value, or a parent is not in the run.
    pub missing: usize,
}

impl LeftOut {
    /// Adds another count.
    pub fn add(&mut self, other: LeftOut) {
        self.failed += other.failed;
        self.missing += other.missing;
    }
}

/// The pairs of one offspring generation (or a pool of them) with what was left out.
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct PairSet {
    /// Complete pairs.
    pub pairs: Vec<Pair>,
    /// Offspring left out.
    pub left_out: LeftOut,
}

impl PairSet {
    /// Appends another set.
    pub fn extend(&mut self, other: PairSet) {
        self.pairs.extend(other.pairs);
        self.left_out.add(other.left_out);
    }
}

/// The pairs of trait `t` whose offspring are in generation `offspring` of `run`; empty unless that
/// generation is complete.
pub fn offspring_pairs(run: &Run, t: Trait, offspring: usize) -> PairSet {
    offspring_pairs_with_ids(run, t, offspring).0
}

/// [`offspring_pairs`] with the row id of each pair's offspring, in the order of the pairs.
pub fn offspring_pairs_with_ids(run: &Run, t: Trait, offspring: usize) -> (PairSet, Vec<i64>) {
    let mut set = PairSet::default();
    let mut ids = Vec::new();
    if offspring == 0 || offspring >= run.complete_generations() {
        return (set, ids);
    }
    for child in &run.generations[offspring] {
        if child.parents.is_empty() {
            continue;
        }
        let parents: Vec<_> = child.parents.iter().map(|&p| run.individual(p)).collect();
        let failed = child.status == Status::Failed
            || parents
                .iter()
                .any(|p| p.is_some_and(|p| p.status == Status::Failed));
        if failed {
            set.left_out.failed += 1;
            continue;
        }
        let values: Option<Vec<f64>> = parents.iter().map(|p| p.and_then(|p| p.get(t))).collect();
        match (child.get(t), values) {
            (Some(offspring), Some(v)) => {
                set.pairs.push(Pair {
                    // A single parent (a mutation-only child) is its own midparent.
                    midparent: v.iter().sum::<f64>() / v.len() as f64,
                    offspring,
                });
                ids.push(child.id);
            }
            _ => set.left_out.missing += 1,
        }
    }
    (set, ids)
}

/// The pairs of generation `offspring` pooled over every run of `encoding`.
pub fn pooled_pairs(dataset: &Dataset, encoding: &str, t: Trait, offspring: usize) -> PairSet {
    let mut set = PairSet::default();
    for run in dataset.runs_of(encoding) {
        set.extend(offspring_pairs(run, t, offspring));
    }
    set
}
