//! Drives the runs of an experiment generation by generation, resuming from whatever the database holds.
//!
//! A generation is always written whole before any of it is dispatched, and the next generation is bred only
//! from stored results, so a stopped run continues into exactly the database an uninterrupted one produces.

use crate::config::Config;
use crate::dispatch::{Dispatcher, Job, JobResult, NoAnswer, Pool};
use crate::evolution::{Breeder, Fitness};
use crate::progress::{RunProgress, StudyProgress};
use anyhow::{Context, bail};
use lineage::{
    EnvironmentRecord, EvalRecord, ExperimentRow, Failure, FailureCode, NewExperiment,
    NewIndividual, ParentShares, Status, Store, StoredIndividual,
};
use prost::Message;
use proto::convert::{self, EvaluateJob, Outcome};
use robot::Genotype;
use robot::rng::{Purpose, stream};
use sim::Traits;
use std::collections::HashMap;
use std::sync::Arc;
use std::sync::atomic::AtomicUsize;
use std::time::{Duration, Instant};
use tokio::sync::mpsc;

/// Results are written at least this often, and in batches of at most `FLUSH_ROWS`.
const FLUSH_EVERY: Duration = Duration::from_secs(1);
const FLUSH_ROWS: usize = 200;

/// The seed of run `run` of a config: the config's seed for the first, derived streams for the others.
pub fn run_seed(config_seed: u64, run: u32) -> u64 {
    use rand::RngExt;
    if run == 0 {
        config_seed
    } else {
        stream(config_seed, Purpose::Run, 0, run.into()).random()
    }
}

/// The parts of a config that change results; two runs may share a database only if these agree.
pub fn result_defining_json(config: &Config) -> anyhow::Result<String> {
    let mut c = config.clone();
    // Where results are stored and who computes them does not change them.
    c.database = Default::default();
    c.dispatch = Default::default();
    c.runs = 1;
    Ok(serde_json::to_string(&c)?)
}

/// Whether runs a database holds may go on with this build's engine when another one evaluated them.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum EngineChange {
    /// Refuse: one experiment's results all come from one engine, as an uninterrupted run's do.
    #[default]
    Refuse,
    /// Go on (`--allow-engine-change`); a resumed run then records this build's engine.
    Allow,
}

/// Refuses a database that holds runs of a different experiment, or runs another engine evaluated (unless
/// `engine` allows it), before anything is written to it.
pub fn check_compatible(
    existing: &[ExperimentRow],
    config: &Config,
    engine: EngineChange,
) -> anyhow::Result<()> {
    let ours = result_defining_json(config)?;
    for e in existing {
        if e.name != config.name || e.config_json != ours {
            bail!(
                "the database belongs to another experiment: it holds run {} of {:?} ({} encoding) with a different \
                 config; use another --db or the config that made it",
                e.run,
                e.name,
                e.encoding
            );
        }
    }
    // Engines matter only where this command will evaluate: a run not yet finished, or one not yet begun
    // (its results join the finished ones in the experiment). A finished experiment may always be re-read.
    let work_left = (0..config.runs).any(|r| {
        existing
            .iter()
            .find(|e| e.run == r)
            .is_none_or(|e| !e.finished)
    });
    if !work_left {
        return Ok(());
    }
    for e in existing {
        let Some(theirs) = e.engine.as_deref().filter(|t| *t != sim::ENGINE) else {
            continue;
        };
        match engine {
            EngineChange::Refuse => bail!(
                "run {} of {:?} was evaluated with engine {theirs:?}, but this build's is {:?}: going on would mix the \
                 results of two simulators in one experiment, which an uninterrupted run never does; use the build \
                 that made it, or pass --allow-engine-change to go on anyway (resumed runs then record the new engine)",
                e.run,
                e.name,
                sim::ENGINE
            ),
            EngineChange::Allow => tracing::warn!(
                run = e.run,
                recorded = theirs,
                engine = sim::ENGINE,
                "going on with another engine than the one that evaluated this run (--allow-engine-change)"
            ),
        }
    }
    let unknown = existing.iter().filter(|e| e.engine.is_none()).count();
    if unknown > 0 {
        tracing::warn!(
            runs = unknown,
            engine = sim::ENGINE,
            "runs written before schema 3 record no engine, so this build cannot check it simulates as they did"
        );
    }
    Ok(())
}

/// A run of an experiment to run (or resume), its experiment row in the database created.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct PreparedRun {
    /// The run's number in the experiment.
    pub run: u32,
    /// Its row in `experiments`.
    pub experiment_id: i64,
}

/// The experiment rows of every run of `config` in the database, those missing created in run order (so
/// that their ids are those of runs run one after another); gives the runs not finished yet, in run order.
pub async fn prepare_runs(
    store: &Store,
    config: &Config,
    config_text: &str,
) -> anyhow::Result<Vec<PreparedRun>> {
    let mut runs = Vec::new();
    for run in 0..config.runs {
        let seed = run_seed(config.seed, run);
        if let Some(experiment_id) = open_experiment(store, config, config_text, run, seed).await? {
            runs.push(PreparedRun { run, experiment_id });
        }
    }
    Ok(runs)
}

/// Runs (or resumes) run `run` of the experiment on its own over `pool`, to its last generation.
pub async fn run_one(
    store: &Store,
    pool: &mut Pool,
    config: &Config,
    config_text: &str,
    run: u32,
) -> anyhow::Result<()> {
    let seed = run_seed(config.seed, run);
    let Some(experiment_id) = open_experiment(store, config, config_text, run, seed).await? else {
        return Ok(());
    };
    let flight = crate::flight::Flight {
        name: String::new(),
        store: store.clone(),
        config: Arc::new(config.clone()),
        prepared: PreparedRun { run, experiment_id },
    };
    let progress = Arc::new(StudyProgress::new("run", config.generations.into(), 0));
    crate::flight::fly(pool, vec![flight], None, progress.clone()).await?;
    progress.finish();
    Ok(())
}

/// What a run in flight reports to: the progress display, and the pool's count of workers alive.
#[derive(Clone)]
pub struct Watch {
    /// The study's (or the experiment's) progress.
    pub progress: Arc<StudyProgress>,
    /// Workers alive in the pool.
    pub alive: Arc<AtomicUsize>,
}

/// Runs (or resumes) one prepared run of the experiment to its last generation, from its last stored one,
/// handing each generation's evaluations to `dispatcher` as run `order` of those it serves, its progress on
/// `bar`.
pub async fn run_prepared(
    store: &Store,
    dispatcher: &Dispatcher,
    config: &Config,
    prepared: PreparedRun,
    order: u64,
    bar: &RunProgress,
    watch: &Watch,
) -> anyhow::Result<()> {
    let PreparedRun { run, experiment_id } = prepared;
    let seed = run_seed(config.seed, run);
    let mut breeder = Breeder::new(config, seed);
    let mut generation =
        first_generation_to_evaluate(store, &mut breeder, config, experiment_id, run).await?;
    loop {
        let individuals =
            load_whole_generation(store, config, (experiment_id, run, generation)).await?;
        evaluate_generation(
            store,
            (dispatcher, order),
            config,
            &breeder,
            (experiment_id, run, generation),
            &individuals,
            (bar, watch),
        )
        .await?;
        let next = generation + 1;
        if next >= config.generations {
            break;
        }
        breed_generation(store, &mut breeder, config, experiment_id, next).await?;
        generation = next;
    }
    store.finish_experiment(experiment_id).await?;
    Ok(())
}

/// The experiment row of run `run`, created if the database has none; none when the run is complete.
async fn open_experiment(
    store: &Store,
    config: &Config,
    config_text: &str,
    run: u32,
    seed: u64,
) -> anyhow::Result<Option<i64>> {
    let existing = store
        .experiments()
        .await?
        .into_iter()
        .find(|e| e.run == run);
    match existing {
        Some(e) if e.finished => {
            tracing::info!(run, "run already complete");
            Ok(None)
        }
        Some(e) => {
            anyhow::ensure!(
                e.seed == seed,
                "run {run} in the database has seed {}, but the config gives {seed}",
                e.seed
            );
            tracing::info!(run, experiment = e.id, "resuming run");
            // check_compatible refused a foreign engine unless the user allowed it: record who goes on.
            if e.engine.as_deref().is_some_and(|t| t != sim::ENGINE) {
                store.set_engine(e.id, sim::ENGINE).await?;
            }
            Ok(Some(e.id))
        }
        None => {
            let json = result_defining_json(config)?;
            let id = store
                .create_experiment(&NewExperiment {
                    name: &config.name,
                    encoding: config.encoding.name(),
                    run,
                    runs: config.runs,
                    seed,
                    population_size: config.population_size,
                    generations: config.generations,
                    fitness: config.fitness,
                    config_text,
                    config_json: &json,
                    engine: sim::ENGINE,
                })
                .await?;
            Ok(Some(id))
        }
    }
}

/// The last generation written, with the breeder restored to the state it was saved in after it; or
/// generation 0, written from the breeder's genesis, in a new run.
async fn first_generation_to_evaluate(
    store: &Store,
    breeder: &mut Breeder,
    config: &Config,
    experiment_id: i64,
    run: u32,
) -> anyhow::Result<u32> {
    if let Some(g) = store.last_generation(experiment_id).await? {
        let state = store.encoding_state(experiment_id, g).await?;
        breeder
            .restore(state.as_deref())
            .with_context(|| format!("resuming run {run} after generation {g}"))?;
        return Ok(g);
    }
    let t = Instant::now();
    let born: Vec<_> = (0..config.population_size)
        .map(|p| Born {
            genotype: breeder.genesis(p),
            parents: None,
            shares: None,
        })
        .collect();
    write_generation(store, breeder, experiment_id, 0, born).await?;
    store
        .add_master_seconds(experiment_id, 0, t.elapsed().as_secs_f64())
        .await?;
    Ok(0)
}

/// A stored generation, refused unless it holds the whole population in position order.
async fn load_whole_generation(
    store: &Store,
    config: &Config,
    (experiment_id, run, generation): (i64, u32, u32),
) -> anyhow::Result<Vec<StoredIndividual>> {
    let individuals = store.load_generation(experiment_id, generation).await?;
    let in_order = individuals
        .iter()
        .enumerate()
        .all(|(i, ind)| ind.position as usize == i);
    if individuals.len() != config.population_size as usize || !in_order {
        bail!(
            "generation {generation} of run {run} has {} individuals (positions in order: {in_order}), expected {}: the database is damaged",
            individuals.len(),
            config.population_size
        );
    }
    Ok(individuals)
}

/// Breeds generation `next` from the stored, evaluated generation before it and writes it.
async fn breed_generation(
    store: &Store,
    breeder: &mut Breeder,
    config: &Config,
    experiment_id: i64,
    next: u32,
) -> anyhow::Result<()> {
    let t = Instant::now();
    // Reloaded: the rows now hold the parents' fitness.
    let evaluated = store.load_generation(experiment_id, next - 1).await?;
    let parents: Vec<(Genotype, Fitness)> = evaluated
        .iter()
        .map(|p| Ok((decode_stored(p, breeder)?, p.fitness)))
        .collect::<anyhow::Result<_>>()?;
    let born: Vec<_> = breeder
        .breed(next, config.population_size, &parents)?
        .into_iter()
        .map(|o| Born {
            genotype: o.genotype,
            parents: Some((evaluated[o.parents.0].id, evaluated[o.parents.1].id)),
            shares: Some(ParentShares {
                body: o.shares.body,
                brain: o.shares.brain,
            }),
        })
        .collect();
    write_generation(store, breeder, experiment_id, next, born).await?;
    store
        .add_master_seconds(experiment_id, next, t.elapsed().as_secs_f64())
        .await?;
    Ok(())
}

fn decode_stored(p: &StoredIndividual, breeder: &Breeder) -> anyhow::Result<Genotype> {
    let message = proto::v1::Genotype::decode(p.genotype.as_slice())
        .with_context(|| format!("genotype of individual {} is not valid protobuf", p.id))?;
    convert::genotype_from_proto(&message, breeder.max_modules())
        .with_context(|| format!("genotype of individual {} is invalid", p.id))
}

/// What an evaluation of `genotype` is expected to cost, in modules: simulation time grows about linearly
/// with the body's size (docs/performance-simulation.md, "Cost by body size"). A genotype that does not
/// decode costs nothing here; its worker reports why.
fn expected_cost(genotype: &Genotype, decode: &robot::DecodeSettings) -> usize {
    genotype.decode(decode).map_or(0, |p| p.body.size())
}

/// Orders a generation's jobs largest body first, ties by database id, so that the last evaluations to
/// start are small ones and the workers finish the generation together instead of one waiting on a
/// large body that started last (the pool keeps this order within a lap, `dispatch::queue`). Results do
/// not depend on the order (each individual's random stream comes from its own seed), only the
/// generation's wall time does.
fn longest_first(jobs: &mut [Job]) {
    jobs.sort_by_key(|job| {
        (
            std::cmp::Reverse(job.cost),
            job.individual_id,
            job.environment,
        )
    });
}

/// A new individual before it is stored: parents and their shares are none in generation 0.
struct Born {
    genotype: Genotype,
    parents: Option<(i64, i64)>,
    shares: Option<ParentShares>,
}

async fn write_generation(
    store: &Store,
    breeder: &Breeder,
    experiment_id: i64,
    generation: u32,
    born: Vec<Born>,
) -> anyhow::Result<()> {
    let rows: Vec<NewIndividual> = born
        .into_iter()
        .enumerate()
        .map(|(p, b)| NewIndividual {
            position: p as u32,
            parents: b.parents,
            genotype: convert::genotype_to_proto(&b.genotype).encode_to_vec(),
            genotype_json: b.genotype.to_json(),
            eval_seed: breeder.eval_seed(generation, p as u32),
            shares: b.shares,
        })
        .collect();
    // Saved with the generation it follows, so that a resumed run breeds the next one exactly; placed, so
    // that runs writing their generations in any order give the ids of runs written one after another.
    let state = breeder.encoding_state();
    store
        .insert_placed_generation(experiment_id, generation, state.as_deref(), &rows)
        .await?;
    crate::metrics::get()
        .individuals_stored
        .add(rows.len() as u64);
    Ok(())
}

async fn evaluate_generation(
    store: &Store,
    (dispatcher, order): (&Dispatcher, u64),
    config: &Config,
    breeder: &Breeder,
    (experiment_id, run, generation): (i64, u32, u32),
    individuals: &[StoredIndividual],
    (bar, watch): (&RunProgress, &Watch),
) -> anyhow::Result<()> {
    let pending: Vec<&StoredIndividual> = individuals
        .iter()
        .filter(|i| i.status == Status::Pending)
        .collect();
    if pending.is_empty() {
        // A master stopped between storing the last result and marking the generation done.
        store
            .complete_interrupted_generation(experiment_id, generation)
            .await?;
        return Ok(());
    }
    let tally = Tally {
        fitness: individuals.iter().filter_map(|i| i.fitness).collect(),
        failed: individuals
            .iter()
            .filter(|i| i.status == Status::Failed)
            .count(),
    };
    let started = Instant::now();
    let jobs = jobs_of(&pending, breeder, config)?;
    let progress = bar.generation(generation, pending.len());
    let metrics = crate::metrics::get();
    metrics.watch_workers(watch.alive.clone());
    metrics.run.set(run.into());
    metrics.generation.set(generation.into());
    metrics.in_flight.add(jobs.len() as i64);
    let rx = dispatcher.evaluate(generation, order, jobs)?;
    let alive = &watch.alive;
    let db_seconds = store_results(store, config, rx, tally, |t: &Tally| {
        progress.advance(
            &t.fitness,
            t.failed,
            alive.load(std::sync::atomic::Ordering::Relaxed),
        )
    })
    .await?;
    let wall = started.elapsed().as_secs_f64();
    let summary = progress.finish();
    store
        .complete_generation(experiment_id, generation, wall)
        .await?;
    metrics.generations_done.inc();
    store
        .add_master_seconds(experiment_id, generation, db_seconds)
        .await?;
    watch.progress.generation_done();
    tracing::info!(
        run,
        generation,
        evaluated = pending.len(),
        failed = summary.failed,
        best = %fmt_speed(summary.best),
        median = %fmt_speed(summary.median),
        wall_s = format!("{wall:.2}"),
        evals_per_s = format!("{:.1}", pending.len() as f64 / wall.max(1e-9)),
        "generation done"
    );
    Ok(())
}

/// The generation's fitness values and failures so far, for its progress line.
struct Tally {
    fitness: Vec<f64>,
    failed: usize,
}

/// The evaluation jobs of the pending individuals, one per environment, largest body first.
fn jobs_of(
    pending: &[&StoredIndividual],
    breeder: &Breeder,
    config: &Config,
) -> anyhow::Result<Vec<Job>> {
    let decode = breeder.decode_settings();
    let settings = config.evaluation().evaluation_settings();
    let listed = !config.environments.is_empty();
    let mut jobs = Vec::with_capacity(pending.len() * settings.len());
    for i in pending {
        let genotype = decode_stored(i, breeder)?;
        let cost = expected_cost(&genotype, &decode);
        for (environment, settings) in settings.iter().enumerate() {
            let job = Job {
                individual_id: i.id,
                environment,
                cost,
                request: convert::evaluate_request(&EvaluateJob {
                    individual_id: i.id as u64,
                    seed: evaluation_seed(i.eval_seed, listed.then_some(environment)),
                    genotype: genotype.clone(),
                    decode,
                    settings: settings.clone(),
                }),
            };
            jobs.push(job);
        }
    }
    longest_first(&mut jobs);
    Ok(jobs)
}

/// The seed of an individual's evaluation: its own, or in an environment of a list a stream of its own for
/// each (individual, environment).
fn evaluation_seed(eval_seed: u64, environment: Option<usize>) -> u64 {
    use rand::RngExt;
    match environment {
        None => eval_seed,
        Some(k) => stream(eval_seed, Purpose::Environment, 0, k as u64).random(),
    }
}

/// Stores the results as they arrive, in batches of `FLUSH_ROWS` or every `FLUSH_EVERY`, until the
/// dispatcher closes the channel; `advance` sees the tally after each. Gives the seconds spent writing.
async fn store_results(
    store: &Store,
    config: &Config,
    mut rx: mpsc::UnboundedReceiver<JobResult>,
    mut tally: Tally,
    advance: impl Fn(&Tally),
) -> anyhow::Result<f64> {
    let metrics = crate::metrics::get();
    let mut batch = Vec::new();
    let mut db_seconds = 0.0;
    let mut last_flush = Instant::now();
    let mut ticker = tokio::time::interval(FLUSH_EVERY);
    let mut gather = Gather::new(config);
    loop {
        tokio::select! {
            r = rx.recv() => {
                let Some(r) = r else { break };
                metrics.in_flight.dec();
                let Some(record) = gather.add(r) else { continue };
                match record.fitness {
                    Some(f) => tally.fitness.push(f),
                    None => tally.failed += 1,
                }
                advance(&tally);
                batch.push(record);
                if batch.len() >= FLUSH_ROWS {
                    db_seconds += flush(store, &mut batch).await?;
                    last_flush = Instant::now();
                }
            },
            _ = ticker.tick() => {
                if !batch.is_empty() && last_flush.elapsed() >= FLUSH_EVERY {
                    db_seconds += flush(store, &mut batch).await?;
                    last_flush = Instant::now();
                }
            }
        }
    }
    db_seconds += flush(store, &mut batch).await?;
    Ok(db_seconds)
}

/// Writes and empties `batch`; gives the seconds it took.
async fn flush(store: &Store, batch: &mut Vec<EvalRecord>) -> anyhow::Result<f64> {
    let t = Instant::now();
    store.record_results(batch).await?;
    crate::metrics::get().stored(batch);
    batch.clear();
    Ok(t.elapsed().as_secs_f64())
}

fn fmt_speed(v: Option<f64>) -> String {
    v.map_or_else(|| "-".into(), |v| format!("{v:.3}"))
}

/// Turns job results into individuals' records: at once without a list of environments, else once an
/// individual has a result in every environment.
struct Gather<'c> {
    config: &'c Config,
    waiting: HashMap<i64, Vec<Option<EnvironmentRecord>>>,
}

impl<'c> Gather<'c> {
    fn new(config: &'c Config) -> Self {
        Gather {
            config,
            waiting: HashMap::new(),
        }
    }

    /// The record of `r`'s individual when `r` completes it.
    fn add(&mut self, r: JobResult) -> Option<EvalRecord> {
        let list = &self.config.environments;
        let fitness = self.config.fitness;
        if list.is_empty() {
            let (outcome, wall) = outcome_of(r.outcome);
            return Some(EvalRecord {
                id: r.individual_id,
                fitness: outcome.as_ref().ok().map(|t| fitness.of(t)),
                outcome,
                attempts: r.attempts,
                worker: r.worker,
                wall_seconds: wall,
                environments: Vec::new(),
            });
        }
        let id = r.individual_id;
        let index = r.environment;
        let slots = self
            .waiting
            .entry(id)
            .or_insert_with(|| vec![None; list.len()]);
        let (outcome, wall) = outcome_of(r.outcome);
        let Some(slot) = slots.get_mut(index) else {
            tracing::error!(
                individual = id,
                environment = index,
                "a result for no environment"
            );
            return None;
        };
        *slot = Some(EnvironmentRecord {
            index: index as u32,
            name: list[index].name.clone(),
            fitness: outcome.as_ref().ok().map(|t| fitness.of(t)),
            outcome,
            attempts: r.attempts,
            worker: r.worker,
            wall_seconds: wall,
        });
        if slots.iter().any(Option::is_none) {
            return None;
        }
        let environments = self.waiting.remove(&id)?.into_iter().flatten().collect();
        Some(across_environments(self.config, id, environments))
    }
}

/// An individual's record from its evaluations in every environment of the list: the mean of each trait
/// (the body's traits are the same in each), the fitness by `environment_fitness`, and the first failure
/// in list order if any environment failed.
fn across_environments(
    config: &Config,
    id: i64,
    environments: Vec<EnvironmentRecord>,
) -> EvalRecord {
    let failure = environments.iter().find_map(|e| {
        e.outcome.as_ref().err().map(|f| Failure {
            code: f.code,
            message: format!("in environment {}: {}", e.name, f.message),
        })
    });
    let outcome = match failure {
        Some(f) => Err(f),
        None => {
            let traits: Vec<&Traits> = environments
                .iter()
                .filter_map(|e| e.outcome.as_ref().ok())
                .collect();
            Ok(mean_traits(&traits))
        }
    };
    let fitness = outcome.is_ok().then(|| {
        let values: Vec<f64> = environments.iter().filter_map(|e| e.fitness).collect();
        config.environment_fitness.of(&config.environments, &values)
    });
    let mut workers: Vec<&str> = Vec::new();
    for w in environments.iter().filter_map(|e| e.worker.as_deref()) {
        if !workers.contains(&w) {
            workers.push(w);
        }
    }
    let walls: Vec<f64> = environments.iter().filter_map(|e| e.wall_seconds).collect();
    EvalRecord {
        id,
        outcome,
        fitness,
        attempts: environments.iter().map(|e| e.attempts).sum(),
        worker: (!workers.is_empty()).then(|| workers.join(", ")),
        wall_seconds: (!walls.is_empty()).then(|| walls.iter().sum()),
        environments,
    }
}

/// The body of the first (the body is the same in every environment) with the mean of each behavioural
/// trait.
fn mean_traits(traits: &[&Traits]) -> Traits {
    let n = traits.len() as f64;
    Traits {
        morphology: traits[0].morphology,
        speed: traits.iter().map(|t| t.speed).sum::<f64>() / n,
        balance: traits.iter().map(|t| t.balance).sum::<f64>() / n,
    }
}

/// The traits in a worker's answer, or why there are none, with the worker's simulation time.
fn outcome_of(
    outcome: Result<proto::v1::EvaluateResponse, NoAnswer>,
) -> (Result<Traits, Failure>, Option<f64>) {
    let failure = |code, message| Err(Failure { code, message });
    match outcome {
        Ok(resp) => {
            let wall = Some(resp.wall_seconds);
            match convert::outcome_from_proto(&resp) {
                Ok(Outcome::Evaluated(e)) => (Ok(e.traits), wall),
                Ok(Outcome::Failed(reason)) => (
                    failure(
                        FailureCode::Simulation,
                        format!("simulation failed: {reason}"),
                    ),
                    wall,
                ),
                Err(e) => (
                    failure(
                        FailureCode::InvalidResponse,
                        format!("worker sent an invalid response: {e}"),
                    ),
                    wall,
                ),
            }
        }
        Err(NoAnswer::Rejected(reason)) => (failure(FailureCode::Rejected, reason), None),
        Err(NoAnswer::GaveUp(reason)) => (failure(FailureCode::GaveUp, reason), None),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn job(cost: usize, id: i64) -> Job {
        Job {
            individual_id: id,
            environment: 0,
            cost,
            request: Default::default(),
        }
    }

    #[test]
    fn a_generation_starts_with_its_largest_bodies_and_breaks_ties_by_id() {
        let mut jobs = vec![job(3, 1), job(10, 2), job(3, 0), job(0, 5), job(10, 4)];
        longest_first(&mut jobs);
        let order: Vec<i64> = jobs.iter().map(|j| j.individual_id).collect();
        assert_eq!(order, [2, 4, 0, 1, 5]);
    }
}
