//! heredity's stateless evaluation worker: a gRPC server around `robot` (decoding) and `sim` (physics),
//! plus `worker eval` to evaluate one file from the shell. The `worker` binary is [`run_cli`]; a master
//! runs the same entry point to start local worker processes.

pub mod auth;
mod cli;
pub mod env;
mod eval_cmd;
mod evaluate;
mod limits;
pub mod local;
mod metrics;
pub mod secret;
mod serve;
mod service;

pub use limits::{MAX_DECODE_WORK, MAX_SIM_WORK};

use anyhow::{Context, Result};
use clap::Parser;
use cli::{Cli, Command};
use std::process::ExitCode;

/// Parses `args` (program name first) and runs the worker command they give.
pub fn run_cli<I, T>(args: I) -> ExitCode
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let cli = Cli::parse_from(args);
    init_logging();
    match run(cli) {
        Ok(code) => code,
        Err(e) => {
            eprintln!("worker: {e:#}");
            ExitCode::FAILURE
        }
    }
}

fn run(cli: Cli) -> Result<ExitCode> {
    match cli.command {
        Some(Command::Eval(args)) => eval_cmd::eval(&args),
        Some(Command::Serve(args)) => serve_blocking(&args),
        None => serve_blocking(&cli.serve),
    }
}

fn serve_blocking(args: &cli::ServeArgs) -> Result<ExitCode> {
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .context("cannot start the async runtime")?;
    runtime.block_on(serve::serve(args))?;
    Ok(ExitCode::SUCCESS)
}

/// Logs to stderr (stdout carries the bound address and eval output), filtered by RUST_LOG, info by default.
fn init_logging() {
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new("info"));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .init();
}
