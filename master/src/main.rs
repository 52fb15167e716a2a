//! The `master` command: run or resume experiments, starting local workers when no remote one is given.

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use lineage::Store;
use master::config::Config;
use master::dispatch::Workers;
use master::flight::{Flight, fly};
use master::progress::StudyProgress;
use master::run;
use master::study::{self, Scale, StudyConfig};
use std::num::NonZeroU32;
use std::path::PathBuf;
use std::sync::Arc;

/// The version line: the crate's version and the engine identity its workers must report.
static VERSION: std::sync::LazyLock<String> =
    std::sync::LazyLock::new(|| format!("{} (engine {})", env!("CARGO_PKG_VERSION"), sim::ENGINE));

/// Evolve modular robots and record their lineage.
#[derive(Parser)]
#[command(
    version = VERSION.as_str(),
    about,
    long_about = None,
    after_help = "Remote workers (docs/remote.md):\n  master run --config C.toml --worker https://host-a:50051 --worker https://host-b:50051 --ca ca.pem --token-file token\n  master run --config C.toml --worker dns:///workers.lab.example:50051 --ca ca.pem --token-file token\nThe token may come from the HEREDITY_TOKEN environment variable instead, never from the command line."
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
    /// Serve Prometheus metrics over HTTP at http://ADDR/metrics (e.g. 0.0.0.0:9090; port 0 picks one,
    /// printed on stdout as "metrics on ADDR"). Off by default; unauthenticated, read-only.
    #[arg(long, global = true, value_name = "ADDR")]
    metrics: Option<String>,
    /// With --metrics: keep serving this many seconds after the work is done or has failed (SIGTERM or
    /// ctrl-c ends the wait), so that a scraper reads the final counts.
    #[arg(
        long,
        global = true,
        value_name = "SECONDS",
        default_value_t = 0,
        requires = "metrics"
    )]
    metrics_hold: u64,
}

#[derive(Subcommand)]
enum Command {
    /// Run an experiment from a config file (continues it if the database already holds part of it).
    Run {
        /// Experiment config (TOML).
        #[arg(long)]
        config: PathBuf,
        /// Database file; overrides the config's `database`.
        #[arg(long)]
        db: Option<PathBuf>,
        /// Independent runs to store in the database; overrides the config's `runs`. They are all in
        /// flight at once over the workers unless --concurrent-runs says otherwise; the database is the
        /// same either way.
        #[arg(long)]
        runs: Option<u32>,
        #[command(flatten)]
        flight: FlightArgs,
        #[command(flatten)]
        workers: WorkerArgs,
    },
    /// Continue a stopped experiment from its database.
    Resume {
        /// Database file of the stopped experiment.
        #[arg(long)]
        db: PathBuf,
        #[command(flatten)]
        flight: FlightArgs,
        #[command(flatten)]
        workers: WorkerArgs,
    },
    /// Run a study: every arm (experiment config) of a study file, R runs each, one database per arm in
    /// the output folder, then the analysis report in OUT/report. Every run of every arm is in flight at
    /// once over one worker pool (--concurrent-runs N caps it); the databases are those of the runs run one
    /// after another. Re-run it to finish a stopped study.
    ///
    /// Example: master study --config experiments/paper-study.toml --out study/ --scale small
    Study {
        /// Study file (TOML): a name, the runs per arm, and one [[arm]] per experiment config.
        #[arg(long)]
        config: PathBuf,
        /// Output folder: ARM.sqlite per arm, and report/.
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// How big: smoke (minutes, for CI), small (the first generation at the paper's scale), paper.
        #[arg(long, value_enum, default_value = "paper")]
        scale: Scale,
        /// Run only the arms of these encodings (comma separated, e.g. tree,lsystem).
        #[arg(long, value_delimiter = ',', value_name = "NAMES")]
        encodings: Vec<String>,
        #[command(flatten)]
        flight: FlightArgs,
        #[command(flatten)]
        workers: WorkerArgs,
    },
    /// Internal: serve as a local worker process started by a master.
    #[command(hide = true)]
    LocalWorker {
        /// Arguments for the worker.
        #[arg(trailing_var_arg = true, allow_hyphen_values = true)]
        args: Vec<String>,
    },
}

/// How many runs are in flight at once.
#[derive(Args, Clone, Copy)]
struct FlightArgs {
    /// Runs in flight at once over the worker pool (default: every run not finished yet). The next run
    /// starts, in run order, when one ends; 1 runs them one after another. Results do not depend on it.
    #[arg(long, value_name = "N", value_parser = parse_concurrent_runs)]
    concurrent_runs: Option<NonZeroU32>,
}

/// `--concurrent-runs N`: a count of at least 1.
fn parse_concurrent_runs(s: &str) -> Result<NonZeroU32, String> {
    let n: u32 = s
        .parse()
        .map_err(|e| format!("{e}: give the number of runs to keep in flight"))?;
    NonZeroU32::new(n).ok_or_else(|| {
        "with no run in flight nothing would run: give at least 1 (1 runs them one after another), or leave the \
         flag out to fly every run at once"
            .to_string()
    })
}

#[derive(Args, Clone)]
struct WorkerArgs {
    /// A remote worker (repeat for more); overrides the config's workers. http://HOST:PORT (plaintext),
    /// https://HOST:PORT (TLS, needs --ca), or dns:///NAME:PORT: every address NAME resolves to, resolved
    /// again every resolve_every seconds, so workers that join or leave mid-run are followed (TLS when --ca
    /// is given, with NAME as the server name).
    #[arg(long = "worker", value_name = "URL")]
    workers: Vec<String>,
    /// Local worker processes to start when no remote worker is given (default: one per core).
    #[arg(long)]
    local_workers: Option<u32>,
    #[command(flatten)]
    remote: RemoteArgs,
    /// Go on with runs the database holds even though another engine (another build of the simulating
    /// code, see --version) evaluated them; resumed runs then record this build's engine. Without it such a
    /// database is refused, since its results would not be an uninterrupted run's.
    #[arg(long)]
    allow_engine_change: bool,
}

/// How the master reaches remote workers; each overrides the config's `[dispatch]` key of the same name.
#[derive(Args, Clone, Default)]
struct RemoteArgs {
    /// The CA certificate (PEM) that signed the workers' certificates; workers are verified against it.
    #[arg(long, value_name = "FILE")]
    ca: Option<PathBuf>,
    /// A client certificate (PEM) for workers that require one (mutual TLS); needs --client-key.
    #[arg(long, value_name = "FILE", requires = "client_key")]
    client_cert: Option<PathBuf>,
    /// The private key (PEM) of --client-cert.
    #[arg(long, value_name = "FILE", requires = "client_cert")]
    client_key: Option<PathBuf>,
    /// The name the workers' certificates carry, if not the host of the URL or DNS name.
    #[arg(long, value_name = "NAME")]
    tls_domain: Option<String>,
    /// A file holding the shared token sent to every worker. Without it the token comes from the
    /// HEREDITY_TOKEN environment variable, if set; never from the command line.
    #[arg(long, value_name = "FILE")]
    token_file: Option<PathBuf>,
    /// Seconds between resolutions of dns:/// workers (default 5).
    #[arg(long, value_name = "SECONDS")]
    resolve_every: Option<f64>,
}

impl RemoteArgs {
    fn apply(self, d: &mut master::config::Dispatch) {
        let set = |slot: &mut Option<PathBuf>, v: Option<PathBuf>| {
            if v.is_some() {
                *slot = v;
            }
        };
        set(&mut d.ca, self.ca);
        set(&mut d.client_cert, self.client_cert);
        set(&mut d.client_key, self.client_key);
        set(&mut d.token_file, self.token_file);
        if self.tls_domain.is_some() {
            d.tls_domain = self.tls_domain;
        }
        if let Some(s) = self.resolve_every {
            d.resolve_every = s;
        }
    }
}

impl WorkerArgs {
    /// What to do with runs another engine evaluated.
    fn engine_change(&self) -> run::EngineChange {
        if self.allow_engine_change {
            run::EngineChange::Allow
        } else {
            run::EngineChange::Refuse
        }
    }

    /// The command line's workers override the config's.
    fn apply(self, dispatch: &mut master::config::Dispatch) {
        if !self.workers.is_empty() {
            dispatch.workers = self.workers;
        }
        if let Some(n) = self.local_workers {
            dispatch.local_workers = n;
        }
        self.remote.apply(dispatch);
    }
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    if let Command::LocalWorker { args } = cli.command {
        let argv = std::iter::once("worker".to_string()).chain(args);
        return match worker::run_cli(argv) {
            code if code == std::process::ExitCode::SUCCESS => Ok(()),
            _ => anyhow::bail!("local worker failed"),
        };
    }
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()),
        )
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
    let runtime = tokio::runtime::Runtime::new().context("cannot start the async runtime")?;
    runtime.block_on(async {
        let metrics = match &cli.metrics {
            Some(addr) => Some(master::metrics::serve(addr).await?),
            None => None,
        };
        let outcome = match cli.command {
            Command::Run {
                config,
                db,
                runs,
                flight,
                workers,
            } => {
                let (mut cfg, text) = Config::load(&config)?;
                if let Some(db) = db {
                    cfg.database = db;
                }
                if let Some(runs) = runs {
                    anyhow::ensure!(runs >= 1, "--runs 0: need at least one run");
                    cfg.runs = runs;
                }
                execute(cfg, text, flight, workers).await
            }
            Command::Resume {
                db,
                flight,
                workers,
            } => {
                anyhow::ensure!(db.exists(), "no database at {}", db.display());
                // Read-only: a file that holds no experiment is left exactly as it was.
                let experiments = Store::existing_experiments(&db).await?;
                let first = experiments
                    .first()
                    .with_context(|| format!("{} holds no experiment to resume", db.display()))?;
                let text = first.config_text.clone();
                let runs = experiments.iter().map(|e| e.runs).max().unwrap_or(1);
                let mut cfg = Config::parse(&text).context("the config stored in the database")?;
                cfg.database = db;
                cfg.runs = cfg.runs.max(runs);
                execute(cfg, text, flight, workers).await
            }
            Command::Study {
                config,
                out,
                scale,
                encodings,
                flight,
                workers,
            } => study(&config, &out, scale, &encodings, flight, workers).await,
            Command::LocalWorker { .. } => unreachable!("handled before the runtime starts"),
        };
        if metrics.is_some() && cli.metrics_hold > 0 {
            hold_metrics(cli.metrics_hold).await;
        }
        outcome
    })
}

/// Waits `seconds` (or until ctrl-c or SIGTERM) while the metrics endpoint keeps serving.
async fn hold_metrics(seconds: u64) {
    // Listening before saying so: a SIGTERM sent on reading the line below must end the hold, not the
    // process (the signal's default action).
    #[cfg(unix)]
    let mut term_signal =
        tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()).ok();
    tracing::info!(seconds, "serving the final metrics before exiting");
    let term = async {
        #[cfg(unix)]
        if let Some(s) = term_signal.as_mut() {
            s.recv().await;
            return;
        }
        std::future::pending::<()>().await;
    };
    tokio::select! {
        () = tokio::time::sleep(std::time::Duration::from_secs(seconds)) => {}
        _ = tokio::signal::ctrl_c() => {}
        () = term => {}
    }
}

/// Checks every arm and database, connects workers, runs what is missing, then writes the report.
async fn study(
    path: &std::path::Path,
    out: &std::path::Path,
    scale: Scale,
    encodings: &[String],
    flight: FlightArgs,
    args: WorkerArgs,
) -> anyhow::Result<()> {
    let plan = StudyConfig::load(path)?;
    let mut arms = plan.arms(path, scale, encodings, out)?;
    let engine = args.engine_change();
    for a in &mut arms {
        args.clone().apply(&mut a.config.dispatch);
        a.config.validate()?;
    }
    study::check_databases(&arms, engine).await?;
    let (total, done) = study::generations(&arms).await?;
    tracing::info!(
        study = %plan.name,
        scale = scale.name(),
        arms = arms.len(),
        runs = arms.iter().map(|a| a.config.runs).sum::<u32>(),
        concurrent_runs = %flight.shown(),
        generations = total,
        already_done = done,
        out = %out.display(),
        "starting study"
    );
    if done < total {
        let mut workers = Workers::start(&arms[0].config.dispatch).await?;
        let progress = Arc::new(StudyProgress::new("study", total, done));
        study::run_arms(
            &arms,
            &mut workers.pool,
            flight.concurrent_runs,
            progress.clone(),
        )
        .await?;
        progress.finish();
        workers.stop().await;
    }
    let report = study::write_reports(&arms, out)?;
    tracing::info!(report = %report.display(), "study complete");
    Ok(())
}

impl FlightArgs {
    /// The cap for the logs: a number, or "all".
    fn shown(self) -> String {
        self.concurrent_runs
            .map_or_else(|| "all".to_string(), |n| n.to_string())
    }
}

/// Checks the database, connects workers, then runs every run of the experiment not finished yet.
async fn execute(
    mut cfg: Config,
    text: String,
    flight: FlightArgs,
    args: WorkerArgs,
) -> anyhow::Result<()> {
    let engine = args.engine_change();
    args.apply(&mut cfg.dispatch);
    cfg.validate()?;
    // Refuse a foreign database before starting anything or writing to it.
    run::check_compatible(
        &Store::existing_experiments(&cfg.database).await?,
        &cfg,
        engine,
    )
    .with_context(|| format!("cannot use {}", cfg.database.display()))?;
    let mut workers = Workers::start(&cfg.dispatch).await?;
    let pool = &mut workers.pool;
    let store = Store::open(&cfg.database).await?;
    tracing::info!(
        experiment = %cfg.name,
        database = %cfg.database.display(),
        runs = cfg.runs,
        concurrent_runs = %flight.shown(),
        workers = pool.alive(),
        slots = pool.capacity(),
        "starting"
    );
    let prepared = run::prepare_runs(&store, &cfg, &text).await?;
    let config = Arc::new(cfg.clone());
    let flights = prepared
        .into_iter()
        .map(|prepared| Flight {
            name: String::new(),
            store: store.clone(),
            config: config.clone(),
            prepared,
        })
        .collect();
    let total = u64::from(cfg.runs) * u64::from(cfg.generations);
    // Only for the display: a database that cannot say is counted from 0.
    let done = store.completed_generations().await.unwrap_or_else(|e| {
        tracing::debug!(error = %e, "cannot count the generations done");
        0
    });
    let progress = Arc::new(StudyProgress::new("runs", total, done));
    fly(pool, flights, flight.concurrent_runs, progress.clone()).await?;
    progress.finish();
    store.close().await?;
    workers.stop().await;
    tracing::info!(database = %cfg.database.display(), "experiment complete");
    Ok(())
}
