//! The `master` command: run or resume experiments, starting local workers when no remote one is given.

use anyhow::Context;
use clap::{Args, Parser, Subcommand};
use lineage::Store;
use master::config::Config;
use master::dispatch::{LocalWorkers, Policy, Pool};
use master::run;
use std::path::PathBuf;
use std::time::Duration;

/// Evolve modular robots and record their lineage.
#[derive(Parser)]
#[command(version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Command,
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
        /// Independent runs to store in the database; overrides the config's `runs`.
        #[arg(long)]
        runs: Option<u32>,
        #[command(flatten)]
        workers: WorkerArgs,
    },
    /// Continue a stopped experiment from its database.
    Resume {
        /// Database file of the stopped experiment.
        #[arg(long)]
        db: PathBuf,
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

#[derive(Args)]
struct WorkerArgs {
    /// A remote worker, e.g. http://10.0.0.5:50051 (repeat for more); overrides the config's workers.
    #[arg(long = "worker", value_name = "URL")]
    workers: Vec<String>,
    /// Local worker processes to start when no remote worker is given (default: one per core).
    #[arg(long)]
    local_workers: Option<u32>,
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
        match cli.command {
            Command::Run {
                config,
                db,
                runs,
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
                execute(cfg, text, workers).await
            }
            Command::Resume { db, workers } => {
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
                execute(cfg, text, workers).await
            }
            Command::LocalWorker { .. } => unreachable!("handled before the runtime starts"),
        }
    })
}

/// Checks the database, connects workers, then runs every run of the experiment.
async fn execute(mut cfg: Config, text: String, workers: WorkerArgs) -> anyhow::Result<()> {
    if !workers.workers.is_empty() {
        cfg.dispatch.workers = workers.workers;
    }
    if let Some(n) = workers.local_workers {
        cfg.dispatch.local_workers = n;
    }
    cfg.validate()?;
    // Refuse a foreign database before starting anything or writing to it.
    run::check_compatible(&Store::existing_experiments(&cfg.database).await?, &cfg)
        .with_context(|| format!("cannot use {}", cfg.database.display()))?;
    let policy = Policy {
        deadline: Duration::from_secs_f64(cfg.dispatch.deadline),
        max_attempts: cfg.dispatch.max_attempts,
        connect_timeout: Duration::from_secs(5),
    };
    let mut local = None;
    let urls = if cfg.dispatch.workers.is_empty() {
        let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
        let n = match cfg.dispatch.local_workers {
            0 => cores,
            n => n as usize,
        };
        let exe = std::env::current_exe().context("cannot find the master executable")?;
        let args = [
            "local-worker",
            "serve",
            "--listen",
            "127.0.0.1:0",
            "--exit-with-parent",
        ]
        .map(String::from);
        let started = LocalWorkers::start(n, exe, &args, 1).await?;
        tracing::info!(workers = n, "started local workers");
        let urls = started.urls().to_vec();
        local = Some(started);
        urls
    } else {
        cfg.dispatch.workers.clone()
    };
    let mut pool = Pool::connect(&urls, policy).await?;
    let store = Store::open(&cfg.database).await?;
    tracing::info!(
        experiment = %cfg.name,
        database = %cfg.database.display(),
        runs = cfg.runs,
        workers = pool.alive(),
        slots = pool.capacity(),
        "starting"
    );
    for r in 0..cfg.runs {
        run::run_one(&store, &mut pool, &cfg, &text, r).await?;
    }
    store.close().await?;
    if let Some(l) = local {
        l.stop().await;
    }
    tracing::info!(database = %cfg.database.display(), "experiment complete");
    Ok(())
}
