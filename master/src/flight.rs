//! Every run of an experiment (`master run --runs R`, `master resume`) or of a study (every run of every
//! arm) in flight at once over one worker pool, or at most `--concurrent-runs N` of them, the next starting
//! in run order as one ends. Each run goes through its generations in order, resuming from its last stored
//! one, and hands each generation's evaluations to the pool as one batch; the pool orders what waits by lap
//! (the generation) and then largest body first across runs (`dispatch::queue`). Results do not depend on how
//! many runs fly at once: every random stream is named by (seed, purpose, generation, position), and each
//! generation is written at the ids a database written one run after another gives it
//! (`lineage::Store::insert_placed_generation`), the runs' experiment rows created up front in run order
//! (`run::prepare_runs`).

use crate::config::Config;
use crate::dispatch::{Dispatcher, Pool};
use crate::progress::StudyProgress;
use crate::run::{self, PreparedRun, Watch};
use anyhow::Context;
use lineage::Store;
use std::num::NonZeroU32;
use std::sync::Arc;
use std::time::Instant;
use tokio::task::JoinSet;

/// One run to fly.
pub struct Flight {
    /// The arm it belongs to in a study; empty for the runs of one experiment.
    pub name: String,
    /// Its database (shared with the other runs of its experiment).
    pub store: Store,
    /// Its experiment's config.
    pub config: Arc<Config>,
    /// The run, its experiment row created.
    pub prepared: PreparedRun,
}

impl Flight {
    fn describe(&self) -> String {
        match self.name.as_str() {
            "" => format!("run {}", self.prepared.run),
            arm => format!("arm {arm:?}, run {}", self.prepared.run),
        }
    }
}

/// Flies `flights` (in the order given, the order of runs one after another) over `pool`: all at once, or
/// at most `concurrent` at a time. The first run that fails stops the others where they are (as a kill
/// would: each resumes exactly) and gives its error.
pub async fn fly(
    pool: &mut Pool,
    flights: Vec<Flight>,
    concurrent: Option<NonZeroU32>,
    progress: Arc<StudyProgress>,
) -> anyhow::Result<()> {
    let cap = concurrent.map_or(flights.len(), |n| n.get() as usize);
    let (dispatcher, intake) = Dispatcher::new();
    let watch = Watch {
        progress,
        alive: pool.alive_counter(),
    };
    let metrics = crate::metrics::get();
    let mut waiting = flights.into_iter().enumerate();
    let mut flying: JoinSet<anyhow::Result<()>> = JoinSet::new();
    for (order, flight) in waiting.by_ref().take(cap) {
        launch(&mut flying, flight, order, &dispatcher, &watch);
    }
    let in_flight = |n: usize| {
        metrics.runs_in_flight.set(n as i64);
        watch.progress.set_runs_in_flight(n);
    };
    in_flight(flying.len());
    let serve = pool.serve(intake);
    tokio::pin!(serve);
    while !flying.is_empty() {
        tokio::select! {
            biased;
            Some(done) = flying.join_next() => {
                match done {
                    Ok(Ok(())) => {}
                    Ok(Err(e)) => {
                        in_flight(0);
                        return Err(e);
                    }
                    Err(e) if e.is_panic() => std::panic::resume_unwind(e.into_panic()),
                    Err(e) => anyhow::bail!("a run in flight was stopped: {e}"),
                }
                if let Some((order, flight)) = waiting.next() {
                    launch(&mut flying, flight, order, &dispatcher, &watch);
                }
                in_flight(flying.len());
            }
            // Never first: this function holds a dispatcher until every run has landed.
            () = &mut serve => anyhow::bail!("the worker pool stopped with runs in flight"),
        }
    }
    drop(dispatcher);
    // Every batch is answered: this only reaps the attempts cancelled by the last answers.
    serve.await;
    Ok(())
}

fn launch(
    flying: &mut JoinSet<anyhow::Result<()>>,
    flight: Flight,
    order: usize,
    dispatcher: &Dispatcher,
    watch: &Watch,
) {
    let dispatcher = dispatcher.clone();
    let watch = watch.clone();
    // Made here, so that the bars of the runs in flight stand in run order.
    let bar = watch
        .progress
        .run(&flight.name, flight.prepared.run, flight.config.generations);
    flying.spawn(async move {
        let started = Instant::now();
        let what = flight.describe();
        run::run_prepared(
            &flight.store,
            &dispatcher,
            &flight.config,
            flight.prepared,
            order as u64,
            &bar,
            &watch,
        )
        .await
        .with_context(|| what.clone())?;
        drop((dispatcher, bar));
        landed(&flight, started, &watch).await.with_context(|| what)
    });
}

/// The line a finished run logs: its last generation's best and median fitness.
async fn landed(flight: &Flight, started: Instant, watch: &Watch) -> anyhow::Result<()> {
    let config = &flight.config;
    let last = flight
        .store
        .load_generation(flight.prepared.experiment_id, config.generations - 1)
        .await?;
    let fitness: Vec<f64> = last.iter().filter_map(|i| i.fitness).collect();
    let fmt = |v: Option<f64>| v.map_or_else(|| "-".to_string(), |v| format!("{v:.3}"));
    tracing::info!(
        arm = %flight.name,
        run = flight.prepared.run,
        best = %fmt(fitness.iter().copied().max_by(f64::total_cmp)),
        median = %fmt(crate::progress::median(&fitness)),
        fitness = %config.fitness,
        wall_s = format!("{:.1}", started.elapsed().as_secs_f64()),
        eta_s = format!("{:.0}", watch.progress.eta_seconds()),
        "run done"
    );
    Ok(())
}
