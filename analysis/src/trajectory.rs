//! The core's path on the ground of the best robots: the fittest of each run's last complete generation (the
//! fittest ten of them when there are more runs), simulated again from their stored genotypes with their
//! experiments' settings, on every core.

use crate::dataset::Dataset;
use crate::db::{Database, StoredGenotype, stored_genotypes_each};
use crate::error::Result;
use crate::traits::Trait;
use std::collections::BTreeMap;

/// At most this many robots are drawn on the chart.
pub const MAX_ROBOTS: usize = 10;

/// Pose samples per second of the paths drawn (at least).
pub const PATH_RATE: f64 = 20.0;

/// A robot chosen for the chart.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Choice {
    /// Index of its run in [`Dataset::runs`].
    pub run: usize,
    /// Its generation (the run's last complete one).
    pub generation: u32,
    /// Its row id.
    pub id: i64,
    /// Its stored fitness.
    pub fitness: f64,
}

/// The core's path of one robot, simulated again.
#[derive(Debug, Clone, PartialEq)]
pub struct Path {
    /// The robot.
    pub choice: Choice,
    /// Its stored speed (cm/s).
    pub stored_speed: Option<f64>,
    /// The speed of this simulation (cm/s); differs from the stored one only when the physics changed.
    pub speed: f64,
    /// Simulated seconds.
    pub duration: f64,
    /// The core's (x, y) in metres at every pose sample ([`PATH_RATE`] a second), from t = 0 to the end.
    pub points: Vec<[f64; 2]>,
}

/// The paths drawn, and the robots left out with why.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Trajectories {
    /// The paths, fittest robot first.
    pub paths: Vec<Path>,
    /// Robots left out, and why (not decodable, a simulation that failed).
    pub notes: Vec<String>,
}

/// The fittest robot of each run's last complete generation, fittest first (ties: earlier run), at most
/// [`MAX_ROBOTS`].
pub fn choose(dataset: &Dataset) -> Vec<Choice> {
    let mut out: Vec<Choice> = Vec::new();
    for (r, run) in dataset.runs.iter().enumerate() {
        let Some(last) = run.complete_generations().checked_sub(1) else {
            continue;
        };
        let best = run.generations[last]
            .iter()
            .filter_map(|i| i.get(Trait::FITNESS).map(|f| (f, i.id)))
            // Fittest; ties go to the lower id, as everywhere in the report.
            .min_by(|a, b| b.0.total_cmp(&a.0).then(a.1.cmp(&b.1)));
        if let Some((fitness, id)) = best {
            out.push(Choice {
                run: r,
                generation: last as u32,
                id,
                fitness,
            });
        }
    }
    out.sort_by(|a, b| b.fitness.total_cmp(&a.fitness).then(a.run.cmp(&b.run)));
    out.truncate(MAX_ROBOTS);
    out
}

/// Reads the chosen robots' genotypes (one read of each database) and simulates them again on up to
/// `threads` threads.
pub async fn load(dataset: &Dataset, threads: usize) -> Result<Trajectories> {
    let chosen = choose(dataset);
    let mut by_source: BTreeMap<&std::path::Path, Vec<i64>> = BTreeMap::new();
    for c in &chosen {
        by_source
            .entry(dataset.runs[c.run].source.as_path())
            .or_default()
            .push(c.id);
    }
    let mut stored = BTreeMap::new();
    for (source, ids) in by_source {
        let db = Database::open(source).await?;
        let read = stored_genotypes_each(&db, &ids).await;
        db.close().await;
        for (id, g) in read? {
            stored.insert((source.to_path_buf(), id), g);
        }
    }
    let mut jobs = Vec::new();
    let mut notes = Vec::new();
    for c in chosen {
        let run = &dataset.runs[c.run];
        match stored.remove(&(run.source.clone(), c.id)) {
            Some(Ok(g)) => jobs.push((c, g)),
            Some(Err(e)) => notes.push(format!(
                "The trajectories leave out #{} of {}: {e}",
                c.id,
                run.label()
            )),
            None => notes.push(format!(
                "The trajectories leave out #{} of {}: its genotype is missing",
                c.id,
                run.label()
            )),
        }
    }
    let (paths, more) = simulate(dataset, jobs, threads);
    notes.extend(more);
    Ok(Trajectories { paths, notes })
}

/// Simulates every robot again with its trajectory recorded, on up to `threads` threads; a robot that does
/// not decode or whose simulation fails is left out with a note. Paths keep the order of `jobs`.
pub fn simulate(
    dataset: &Dataset,
    jobs: Vec<(Choice, StoredGenotype)>,
    threads: usize,
) -> (Vec<Path>, Vec<String>) {
    type Outcome = std::result::Result<Path, String>;
    let n = jobs.len();
    let threads = threads.clamp(1, n.max(1));
    let next = std::sync::atomic::AtomicUsize::new(0);
    let one = |(c, g): &(Choice, StoredGenotype)| -> Outcome {
        // Sampled at PATH_RATE (or the stored rate if higher) for a smooth path: sampling does not change
        // the physics, nor the speed, which is measured between the first and last poses.
        let mut g = g.clone();
        g.sim.sample_rate = g.sim.sample_rate.max(PATH_RATE).min(1.0 / g.sim.timestep);
        match g.simulate(true) {
            Err(e) => Err(e.to_string()),
            Ok(Err(failure)) => Err(format!("its simulation failed: {failure}")),
            Ok(Ok(evaluation)) => Ok(Path {
                choice: *c,
                stored_speed: g.outcome.value(Trait::SPEED.name()),
                speed: evaluation.traits.speed,
                duration: g.sim.duration,
                points: evaluation
                    .trajectory
                    .iter()
                    .map(|p| [p.position[0], p.position[1]])
                    .collect(),
            }),
        }
    };
    let mut results: Vec<Option<Outcome>> = vec![None; n];
    std::thread::scope(|s| {
        let workers: Vec<_> = (0..threads)
            .map(|_| {
                s.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(job) = jobs.get(k) else {
                            break;
                        };
                        done.push((k, one(job)));
                    }
                    done
                })
            })
            .collect();
        for w in workers {
            // A thread that panicked leaves its robots without a result; they get a note below.
            if let Ok(done) = w.join() {
                for (k, r) in done {
                    results[k] = Some(r);
                }
            }
        }
    });
    let mut paths = Vec::new();
    let mut notes = Vec::new();
    for ((c, _), r) in jobs.iter().zip(results) {
        let label = dataset
            .runs
            .get(c.run)
            .map_or_else(String::new, |r| r.label());
        match r {
            Some(Ok(p)) => paths.push(p),
            Some(Err(why)) => notes.push(format!(
                "The trajectories leave out #{} of {label}: {why}",
                c.id
            )),
            None => notes.push(format!(
                "The trajectories leave out #{} of {label}: its simulation stopped unexpectedly",
                c.id
            )),
        }
    }
    (paths, notes)
}
