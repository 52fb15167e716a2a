//! The extremes of a parent-offspring scatter plot: the offspring with the highest and lowest values and
//! those with the highest and lowest midparent values, so that a reader sees which bodies sit at its ends.

use super::pairs::offspring_pairs_with_ids;
use crate::dataset::Dataset;
use crate::traits::Trait;

/// Which end of the plot a point is at.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum End {
    /// The highest offspring value.
    HighestOffspring,
    /// The lowest offspring value.
    LowestOffspring,
    /// The highest midparent value.
    HighestMidparent,
    /// The lowest midparent value.
    LowestMidparent,
}

impl End {
    /// Every end, in the order they are labelled.
    pub const ALL: [End; 4] = [
        End::HighestOffspring,
        End::LowestOffspring,
        End::HighestMidparent,
        End::LowestMidparent,
    ];

    /// A few words for a caption.
    pub fn describe(self) -> &'static str {
        match self {
            End::HighestOffspring => "highest offspring",
            End::LowestOffspring => "lowest offspring",
            End::HighestMidparent => "highest midparent",
            End::LowestMidparent => "lowest midparent",
        }
    }
}

/// One labelled point: an offspring at one or more ends of the plot.
#[derive(Debug, Clone, PartialEq)]
pub struct Extreme {
    /// Index of its run in [`Dataset::runs`].
    pub run: usize,
    /// The offspring's row id.
    pub id: i64,
    /// Its parents' mean value.
    pub midparent: f64,
    /// Its value.
    pub offspring: f64,
    /// The ends it is at.
    pub ends: Vec<End>,
}

/// The extremes of trait `t` among the offspring of generation `offspring` of every run of `encoding`, as
/// pooled for the heritability estimate; ties go to the earlier run, then the lower id. One offspring at
/// several ends is one point.
pub fn extremes(dataset: &Dataset, encoding: &str, t: Trait, offspring: usize) -> Vec<Extreme> {
    let mut points: Vec<(usize, i64, f64, f64)> = Vec::new();
    for (r, run) in dataset.runs.iter().enumerate() {
        if run.encoding != encoding {
            continue;
        }
        let (set, ids) = offspring_pairs_with_ids(run, t, offspring);
        points.extend(
            set.pairs
                .iter()
                .zip(ids)
                .map(|(p, id)| (r, id, p.midparent, p.offspring)),
        );
    }
    points.sort_by_key(|p| (p.0, p.1));
    let mut out: Vec<Extreme> = Vec::new();
    for end in End::ALL {
        let value = |p: &(usize, i64, f64, f64)| match end {
            End::HighestOffspring | End::LowestOffspring => p.3,
            End::HighestMidparent | End::LowestMidparent => p.2,
        };
        let highest = matches!(end, End::HighestOffspring | End::HighestMidparent);
        // Points are in run then id order, so the first best one wins a tie.
        let chosen = points.iter().fold(
            None,
            |best: Option<&(usize, i64, f64, f64)>, p| match best {
                Some(b)
                    if (highest && value(p) <= value(b)) || (!highest && value(p) >= value(b)) =>
                {
                    Some(b)
                }
                _ => Some(p),
            },
        );
        let Some(&(run, id, midparent, offspring)) = chosen else {
            continue;
        };
        match out.iter_mut().find(|e| e.run == run && e.id == id) {
            Some(e) => e.ends.push(end),
            None => out.push(Extreme {
                run,
                id,
                midparent,
                offspring,
                ends: vec![end],
            }),
        }
    }
    out
}

/// Every (run, id) that labels a first-generation scatter plot of one of `traits`, for loading their bodies.
pub fn first_generation_ids(dataset: &Dataset, traits: &[Trait]) -> Vec<(usize, i64)> {
    let mut out = Vec::new();
    for encoding in dataset.encodings() {
        for &t in traits {
            for e in extremes(dataset, &encoding, t, 1) {
                out.push((e.run, e.id));
            }
        }
    }
    out.sort_unstable();
    out.dedup();
    out
}
