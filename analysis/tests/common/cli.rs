//! Running the `analysis` binary and reading what it printed.

use super::path_in;
use super::synthetic::{self, Spec};
use serde_json::Value;
use std::process::{Command, Output};

/// Runs `analysis` with `args`, with backtraces on so that a panic says where.
pub fn analysis(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_analysis"))
        .args(args)
        .env("RUST_BACKTRACE", "1")
        .output()
        .expect("run analysis")
}

/// Bytes it printed, as text.
pub fn text(o: &[u8]) -> String {
    String::from_utf8_lossy(o).into_owned()
}

/// What it printed on stderr.
pub fn stderr(o: &Output) -> String {
    text(&o.stderr)
}

/// The JSON it printed on stdout, after checking it succeeded.
pub fn json(o: &Output) -> Value {
    assert!(o.status.success(), "{}", text(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("JSON on stdout")
}

/// A synthetic tree database `name` in `dir`: two runs of 16 robots over `generations` generations.
pub async fn tree_database(dir: &tempfile::TempDir, name: &str, generations: u32) -> String {
    let path = path_in(dir, name);
    let spec = Spec {
        population: 16,
        generations,
        ..Spec::tree(2)
    };
    synthetic::write_database(&path, &[spec]).await;
    path.to_string_lossy().into_owned()
}
