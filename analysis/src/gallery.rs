//! The gallery: the best robot of every generation of every run, and the top ten of each run's last
//! complete generation, with their bodies decoded from the stored genotypes for pictures.

use crate::dataset::Dataset;
use crate::db::{Database, StoredGenotype, stored_genotypes};
use crate::error::Result;
use crate::traits::Trait;
use robot::Body;
use std::collections::BTreeMap;

/// How many of the last complete generation are shown.
pub const TOP_OF_LAST: usize = 10;

/// Why a robot is in the gallery.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Place {
    /// The fittest of its generation.
    BestOf,
    /// Among the fittest of its run's last complete generation, at this rank (0 the fittest).
    TopOfLast(usize),
}

/// One robot of the gallery.
#[derive(Debug, Clone)]
pub struct Entry {
    /// Index of its run in [`Dataset::runs`].
    pub run: usize,
    /// Its generation.
    pub generation: u32,
    /// Why it is shown.
    pub place: Place,
    /// Its row id.
    pub id: i64,
    /// Its body, decoded with its experiment's settings.
    pub body: Body,
    /// Its stored genotype, settings and outcome (to simulate it again).
    pub stored: StoredGenotype,
}

/// The robots of the gallery, run by run, best of each generation first, then the top of the last.
#[derive(Debug, Clone, Default)]
pub struct Gallery {
    /// Every robot shown.
    pub entries: Vec<Entry>,
    /// Robots left out, and why (a database whose config or genotypes cannot be decoded).
    pub notes: Vec<String>,
}

/// The robots to show, without their bodies: (run, generation, place, id).
pub fn choose(dataset: &Dataset) -> Vec<(usize, u32, Place, i64)> {
    let mut out = Vec::new();
    for (r, run) in dataset.runs.iter().enumerate() {
        let complete = run.complete_generations();
        let ranked = |g: usize| {
            let mut v: Vec<(f64, i64)> = run.generations[g]
                .iter()
                .filter_map(|i| i.get(Trait::FITNESS).map(|f| (f, i.id)))
                .collect();
            // Fittest first; ties go to the lower id, as everywhere in the report.
            v.sort_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
            v
        };
        for g in 0..complete {
            if let Some(&(_, id)) = ranked(g).first() {
                out.push((r, g as u32, Place::BestOf, id));
            }
        }
        if let Some(last) = complete.checked_sub(1) {
            for (k, &(_, id)) in ranked(last).iter().take(TOP_OF_LAST).enumerate() {
                out.push((r, last as u32, Place::TopOfLast(k), id));
            }
        }
    }
    out
}

/// The gallery of `dataset`: one read of each database for the chosen robots' genotypes.
pub async fn load(dataset: &Dataset) -> Result<Gallery> {
    let chosen = choose(dataset);
    let mut by_source: BTreeMap<&std::path::Path, Vec<i64>> = BTreeMap::new();
    for &(r, _, _, id) in &chosen {
        by_source
            .entry(dataset.runs[r].source.as_path())
            .or_default()
            .push(id);
    }
    let mut bodies = BTreeMap::new();
    let mut notes = Vec::new();
    for (source, ids) in by_source {
        let db = Database::open(source).await?;
        let stored = stored_genotypes(&db, &ids).await;
        db.close().await;
        // A robot that cannot be drawn leaves the gallery, not the report.
        let stored = match stored {
            Ok(s) => s,
            Err(e) => {
                notes.push(format!(
                    "The gallery leaves out the robots of {}: {e}",
                    source.display()
                ));
                continue;
            }
        };
        for (id, g) in stored {
            match g.body() {
                Ok(body) => {
                    bodies.insert((source.to_path_buf(), id), (body, g));
                }
                Err(e) => notes.push(format!(
                    "The gallery leaves out a robot of {}: {e}",
                    source.display()
                )),
            }
        }
    }
    let entries = chosen
        .into_iter()
        .filter_map(|(run, generation, place, id)| {
            let key = (dataset.runs[run].source.clone(), id);
            let (body, stored) = bodies.get(&key)?.clone();
            Some(Entry {
                run,
                generation,
                place,
                id,
                body,
                stored,
            })
        })
        .collect();
    Ok(Gallery { entries, notes })
}
