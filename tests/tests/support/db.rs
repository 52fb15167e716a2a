//! Reading a run database in end-to-end tests, through the lineage crate's snapshot API.

use lineage::{EnvironmentRow, ExperimentRow, GenerationRow, IndividualRow, Reader, Status};
use std::path::Path;

/// What a database holds, read through the lineage crate's snapshot API.
pub struct Contents {
    /// Every experiment run.
    pub experiments: Vec<ExperimentRow>,
    /// Every generation.
    pub generations: Vec<GenerationRow>,
    /// Every individual.
    pub individuals: Vec<IndividualRow>,
    /// Every evaluation in an environment of a list.
    pub environment_results: Vec<EnvironmentRow>,
}

/// Runs a future to completion on a fresh single-threaded runtime.
pub fn block_on<F: std::future::Future>(f: F) -> F::Output {
    tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .unwrap()
        .block_on(f)
}

/// Everything the database holds, from one snapshot.
pub fn read(db: &Path) -> lineage::Result<Contents> {
    block_on(async {
        let reader = Reader::open(db).await?;
        let mut snapshot = reader.snapshot().await?;
        let contents = Contents {
            experiments: snapshot.experiments().await?,
            generations: snapshot.generations().await?,
            individuals: snapshot.individuals().await?,
            environment_results: snapshot.environment_results().await?,
        };
        drop(snapshot);
        reader.close().await;
        Ok(contents)
    })
}

pub fn individuals(db: &Path) -> Vec<IndividualRow> {
    read(db).unwrap().individuals
}

/// The encoding state stored with each generation.
pub fn encoding_states(db: &Path) -> Vec<(u32, Option<String>)> {
    read(db)
        .unwrap()
        .generations
        .into_iter()
        .map(|g| (g.generation, g.encoding_state))
        .collect()
}

/// Everything the determinism contract covers, per individual in id order, every trait of the schema
/// included, then each evaluation in an environment of a list; floats as bits.
pub fn contents(db: &Path) -> Vec<String> {
    let bits = |v: Option<f64>| v.map(f64::to_bits);
    let c = read(db).unwrap();
    let per_environment = c.environment_results.iter().map(|r| {
        format!(
            "environment {} {} {} {} {:?} {:?} {:?}",
            r.individual_id,
            r.environment,
            r.name,
            r.status.name(),
            r.failure,
            bits(r.fitness),
            r.traits.iter().map(|v| bits(*v)).collect::<Vec<_>>(),
        )
    });
    c.individuals
        .iter()
        .map(|r| {
            format!(
                "{} {} {} {} {:?} {:?} {:?} {} {} {:?} {:?} {:?}",
                r.id,
                r.experiment_id,
                r.generation,
                r.position,
                r.parents,
                r.shares.map(|s| (s.body.to_bits(), s.brain.to_bits())),
                r.genotype,
                r.eval_seed,
                r.status.name(),
                r.failure,
                bits(r.fitness),
                r.traits.iter().map(|v| bits(*v)).collect::<Vec<_>>(),
            )
        })
        .chain(per_environment)
        .collect()
}

/// Individuals whose evaluation is stored (ok or failed); none while the database is not readable yet.
pub fn evaluated(db: &Path) -> i64 {
    read(db).map_or(0, |c| {
        c.individuals
            .iter()
            .filter(|i| i.status != Status::Pending)
            .count() as i64
    })
}
