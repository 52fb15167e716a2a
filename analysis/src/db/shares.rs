//! The parents' shares of children bred before the master stored them (schema 4), recovered by breeding
//! every child again from its stored parents with the run's own random streams and saved encoding state,
//! and kept only where the child comes out byte for byte as stored: a build whose operators differ from
//! the one that bred the run recovers nothing rather than something wrong.

use super::Database;
use crate::dataset::{Dataset, Run};
use crate::error::Result;
use lineage::{GenerationRow, IndividualRow};
use prost::Message;
use robot::encoding::{Encoding, breed_at};
use robot::{Genotype, Shares};
use sim::EvaluationConfig;
use std::collections::HashMap;
use std::path::PathBuf;

/// What recovering the shares of one run found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Recovery {
    /// The run's label.
    pub run: String,
    /// Children bred again exactly as stored, whose shares are now known.
    pub recovered: usize,
    /// Children that came out differently (another build's operators), or whose parents could not be
    /// read: their shares stay unknown.
    pub differed: usize,
    /// Why none could be bred again (the run's config does not read), if so.
    pub problem: Option<String>,
}

/// Fills in the shares of every child without stored ones, in every run of `dataset`, by breeding it again;
/// one [`Recovery`] per run that needed it. Each database is read once, whatever the number of its runs.
pub async fn recover_shares(dataset: &mut Dataset) -> Result<Vec<Recovery>> {
    let mut sources: Vec<PathBuf> = Vec::new();
    for run in dataset.runs.iter().filter(|r| lacks_shares(r)) {
        if !sources.contains(&run.source) {
            sources.push(run.source.clone());
        }
    }
    let mut out = Vec::new();
    for source in sources {
        let db = Database::open(&source).await?;
        let mut snapshot = db.snapshot().await?;
        let rows = snapshot.individuals().await?;
        let generations = snapshot.generations().await?;
        drop(snapshot);
        db.close().await;
        for run in dataset
            .runs
            .iter_mut()
            .filter(|r| r.source == source && lacks_shares(r))
        {
            let own = |id: i64| id == run.experiment_id;
            let rows: Vec<&IndividualRow> = rows.iter().filter(|r| own(r.experiment_id)).collect();
            let generations: Vec<&GenerationRow> = generations
                .iter()
                .filter(|g| own(g.experiment_id))
                .collect();
            let outcome = breed_again(run, &rows, &generations);
            out.push(fill_in(run, outcome));
        }
    }
    Ok(out)
}

/// Gives the children of `run` without shares those bred again, and says how many were and were not.
fn fill_in(run: &mut Run, outcome: std::result::Result<HashMap<i64, Shares>, String>) -> Recovery {
    let (shares, problem) = match outcome {
        Ok(shares) => (shares, None),
        Err(problem) => (HashMap::new(), Some(problem)),
    };
    let mut recovery = Recovery {
        run: run.label(),
        recovered: 0,
        differed: 0,
        problem,
    };
    for individual in run.generations.iter_mut().flatten() {
        if individual.parents.is_empty() || individual.shares.is_some() {
            continue;
        }
        match shares.get(&individual.id) {
            Some(s) => {
                individual.shares = Some(*s);
                recovery.recovered += 1;
            }
            None => recovery.differed += 1,
        }
    }
    recovery
}

/// Whether some child of `run` has parents but no shares.
pub fn lacks_shares(run: &Run) -> bool {
    run.generations
        .iter()
        .flatten()
        .any(|i| !i.parents.is_empty() && i.shares.is_none())
}

/// The shares of every child of the run that breeds again exactly as stored, by id, or why none can be.
///
/// Children of a generation are bred in position order from the state saved with the generation before, as
/// the master bred them, since a CPPN's innovation registry changes from one child to the next.
fn breed_again(
    run: &Run,
    rows: &[&IndividualRow],
    generations: &[&GenerationRow],
) -> std::result::Result<HashMap<i64, Shares>, String> {
    let experiment = EvaluationConfig::parse(&run.config)
        .map_err(|e| format!("its config does not name an encoding with valid settings: {e}"))?;
    let mut encoding = experiment.encoding.build(&experiment.params);
    let max_modules = encoding.decode_settings().max_modules;
    let by_id: HashMap<i64, &IndividualRow> = rows.iter().map(|r| (r.id, *r)).collect();
    let mut by_generation: Vec<Vec<&IndividualRow>> = Vec::new();
    for &r in rows {
        let g = r.generation as usize;
        if by_generation.len() <= g {
            by_generation.resize(g + 1, Vec::new());
        }
        by_generation[g].push(r);
    }
    let state: HashMap<u32, Option<&str>> = generations
        .iter()
        .map(|g| (g.generation, g.encoding_state.as_deref()))
        .collect();
    let mut decoded: HashMap<i64, Option<Genotype>> = HashMap::new();
    let mut shares = HashMap::new();
    for (g, children) in by_generation.iter_mut().enumerate().skip(1) {
        children.sort_by_key(|r| r.position);
        let previous = state.get(&(g as u32 - 1)).copied().flatten();
        if encoding.restore(previous).is_err() {
            continue;
        }
        encoding.begin_generation();
        for child in children.iter() {
            if let Some(s) = breed_one(
                encoding.as_mut(),
                run.seed,
                child,
                &by_id,
                &mut decoded,
                max_modules,
            ) {
                shares.insert(child.id, s);
            }
        }
    }
    Ok(shares)
}

/// The shares of `child` if breeding it again from its stored parents gives its stored genotype.
fn breed_one(
    encoding: &mut dyn Encoding,
    seed: u64,
    child: &IndividualRow,
    by_id: &HashMap<i64, &IndividualRow>,
    decoded: &mut HashMap<i64, Option<Genotype>>,
    max_modules: usize,
) -> Option<Shares> {
    let (first, second) = child.parents?;
    let mut parent = |id: i64| -> Option<(Genotype, Option<f64>)> {
        let row = by_id.get(&id)?;
        let genotype = decoded
            .entry(id)
            .or_insert_with(|| decode(row, max_modules))
            .clone()?;
        Some((genotype, row.fitness))
    };
    let (a, fa) = parent(first)?;
    let (b, fb) = parent(second)?;
    let bred = breed_at(
        encoding,
        seed,
        (child.generation, child.position),
        (&a, fa),
        (&b, fb),
    )
    .ok()?;
    let bytes = proto::convert::genotype_to_proto(&bred.genotype).encode_to_vec();
    (bytes == child.genotype).then_some(bred.shares)
}

fn decode(row: &IndividualRow, max_modules: usize) -> Option<Genotype> {
    let message = proto::v1::Genotype::decode(row.genotype.as_slice()).ok()?;
    proto::convert::genotype_from_proto(&message, max_modules).ok()
}
