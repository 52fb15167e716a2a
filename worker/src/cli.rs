//! Command-line arguments.

use crate::env;
use clap::{Args, Parser, Subcommand};
use std::num::NonZeroUsize;
use std::path::PathBuf;

/// The version line: the crate's version and the engine identity the master checks.
static VERSION: std::sync::LazyLock<String> =
    std::sync::LazyLock::new(|| format!("{} (engine {})", env!("CARGO_PKG_VERSION"), sim::ENGINE));

/// heredity's stateless evaluation worker: decodes genotypes, simulates the robots in rapier3d and
/// returns their traits over gRPC (heredity.v1.Worker). With no subcommand it serves.
#[derive(Debug, Parser)]
#[command(
    name = "worker",
    version = VERSION.as_str(),
    args_conflicts_with_subcommands = true,
    after_help = "Examples:\n  worker --listen 0.0.0.0:50051 --tls-cert worker.pem --tls-key worker.key --token-file token\n  worker --listen 0.0.0.0:50051 --insecure     # trusted network only\n  worker serve --listen 127.0.0.1:0 --concurrency 2\n  worker eval --body bodies/spider.json --seed 7 --json\n  worker eval --genome best.json --config experiments/quick-lsystem.toml\n\nBeyond loopback a worker needs TLS or the shared token (--token-file FILE, or the HEREDITY_TOKEN environment variable), or --insecure; the health service answers without a token. See docs/remote.md.\nLogs go to stderr; set RUST_LOG (e.g. RUST_LOG=worker=debug) for one line per evaluation."
)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Option<Command>,
    /// Serving options, when no subcommand is given.
    #[command(flatten)]
    pub serve: ServeArgs,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Serve the gRPC worker service (the default).
    Serve(ServeArgs),
    /// Evaluate one body or genome file here and print its traits.
    Eval(EvalArgs),
}

/// Options of `worker serve`.
#[derive(Debug, Clone, Args)]
pub struct ServeArgs {
    /// Address to listen on; port 0 picks a free port. The bound address is printed on stdout as
    /// "listening on ADDR".
    #[arg(long, env = env::LISTEN, default_value = "0.0.0.0:50051")]
    pub listen: String,
    /// Simulations run at once; further requests get RESOURCE_EXHAUSTED. Defaults to the number of cores.
    #[arg(long, env = env::CONCURRENCY)]
    pub concurrency: Option<NonZeroUsize>,
    /// Largest request accepted, in bytes; larger ones get INVALID_ARGUMENT.
    #[arg(long, env = env::MAX_MESSAGE_BYTES, default_value_t = crate::limits::DEFAULT_MAX_MESSAGE_BYTES)]
    pub max_message_bytes: usize,
    /// Stop (finishing in-flight work) when stdin closes: a master that starts local workers passes a pipe,
    /// so its workers never outlive it, even after a kill -9.
    #[arg(long)]
    pub exit_with_parent: bool,
    /// Seconds in-flight evaluations get to finish after SIGTERM (or ctrl-c, or a closed stdin); then they
    /// are abandoned (their callers get UNAVAILABLE and retry elsewhere) and the process exits.
    #[arg(long, env = env::GRACE_SECONDS, default_value_t = 10.0, value_parser = grace_seconds)]
    pub grace_seconds: f64,
    /// Serve Prometheus metrics over HTTP at http://ADDR/metrics (e.g. 0.0.0.0:9090; port 0 picks one,
    /// printed on stdout as "metrics on ADDR"). Off by default; unauthenticated, read-only.
    #[arg(long, env = env::METRICS, value_name = "ADDR")]
    pub metrics: Option<String>,
    /// Who may call, and over what: TLS, client certificates, the shared token.
    #[command(flatten)]
    pub security: SecurityArgs,
}

/// TLS and authentication of `worker serve`. A worker that listens on anything but loopback needs TLS or a
/// token (or `--insecure`); the health service answers without a token, for probes.
#[derive(Debug, Clone, Default, Args)]
pub struct SecurityArgs {
    /// Serve TLS with this certificate chain (PEM); needs --tls-key.
    #[arg(
        long,
        env = env::TLS_CERT,
        value_name = "FILE",
        requires = "tls_key"
    )]
    pub tls_cert: Option<PathBuf>,
    /// The private key (PEM) of --tls-cert.
    #[arg(
        long,
        env = env::TLS_KEY,
        value_name = "FILE",
        requires = "tls_cert"
    )]
    pub tls_key: Option<PathBuf>,
    /// Require a client certificate signed by this CA (PEM): mutual TLS. Needs --tls-cert.
    #[arg(
        long,
        env = env::CLIENT_CA,
        value_name = "FILE",
        requires = "tls_cert"
    )]
    pub client_ca: Option<PathBuf>,
    /// Require the shared token in this file on every call (else UNAUTHENTICATED); the token may instead
    /// come from the HEREDITY_TOKEN environment variable, never from the command line.
    #[arg(long, env = env::TOKEN_FILE, value_name = "FILE")]
    pub token_file: Option<PathBuf>,
    /// Listen on a non-loopback address without TLS and without a token (a trusted network only).
    #[arg(long)]
    pub insecure: bool,
}

/// A grace period: a finite number of seconds in [0, 3600].
fn grace_seconds(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .parse()
        .map_err(|e| format!("{s:?} is not a number: {e}"))?;
    if (0.0..=3600.0).contains(&v) {
        Ok(v)
    } else {
        Err(format!("{v} is not a number of seconds in [0, 3600]"))
    }
}

/// Options of `worker eval`.
#[derive(Debug, Clone, Args)]
#[command(group(clap::ArgGroup::new("input").required(true).args(["body", "genome"])))]
pub struct EvalArgs {
    /// A body file (see bodies/); its joints are driven by the fixed reference gait. Any valid body
    /// evaluates, a joint on a joint included: the encodings' rules are for what variation may make.
    #[arg(long, value_name = "FILE")]
    pub body: Option<PathBuf>,
    /// A genome file as the master stores it (`genotype_json`): a tree genome (the body format with an
    /// "oscillator" on every joint), an L-system genome (`grammar` and `cppn`) or a hybrid genome (`body`
    /// and `cppn`).
    #[arg(long, value_name = "FILE")]
    pub genome: Option<PathBuf>,
    /// An experiment config: decode with its settings (module limit, and for CPPN brains
    /// neighbour_distance and weight_scale) and simulate with its [sim] section instead of the defaults
    /// (the flags below override single settings); a --genome must be of its encoding. Other sections are
    /// ignored.
    #[arg(long, value_name = "FILE")]
    pub config: Option<PathBuf>,
    /// Seed of the individual (reported; the simulation itself is deterministic).
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Simulated seconds (default: the --config experiment's, else 30).
    #[arg(long, value_name = "S")]
    pub duration: Option<f64>,
    /// Physics step in seconds (default: the --config experiment's, else the simulator's).
    #[arg(long, value_name = "S")]
    pub timestep: Option<f64>,
    /// Controller updates per second (default: the --config experiment's, else 8).
    #[arg(long, value_name = "HZ")]
    pub control_rate: Option<f64>,
    /// Pose samples per second (default: the --config experiment's, else 5).
    #[arg(long, value_name = "HZ")]
    pub sample_rate: Option<f64>,
    /// Most modules the body may have (default: the --config experiment's, else 50).
    #[arg(long, value_name = "N")]
    pub max_modules: Option<usize>,
    /// Print JSON instead of a table.
    #[arg(long)]
    pub json: bool,
    /// Include the sampled core trajectory (JSON output only).
    #[arg(long, requires = "json")]
    pub trajectory: bool,
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_cli_is_well_formed() {
        Cli::command().debug_assert();
    }

    #[test]
    fn serving_is_the_default() {
        let cli = Cli::try_parse_from(["worker", "--listen", "127.0.0.1:0"]).unwrap();
        assert!(cli.command.is_none());
        assert_eq!(cli.serve.listen, "127.0.0.1:0");
        let cli = Cli::try_parse_from(["worker", "serve", "--concurrency", "3"]).unwrap();
        match cli.command {
            Some(Command::Serve(s)) => assert_eq!(s.concurrency.map(|n| n.get()), Some(3)),
            other => panic!("{other:?}"),
        }
        assert!(Cli::try_parse_from(["worker", "serve", "--concurrency", "0"]).is_err());
    }

    #[test]
    fn eval_needs_exactly_one_input() {
        let cli = Cli::try_parse_from([
            "worker", "eval", "--body", "b.json", "--seed", "7", "--json",
        ])
        .unwrap();
        match cli.command {
            Some(Command::Eval(e)) => {
                assert_eq!(e.body, Some(PathBuf::from("b.json")));
                assert_eq!((e.seed, e.json), (7, true));
            }
            other => panic!("{other:?}"),
        }
        assert!(Cli::try_parse_from(["worker", "eval"]).is_err());
        assert!(Cli::try_parse_from(["worker", "eval", "--body", "a", "--genome", "b"]).is_err());
    }
}
