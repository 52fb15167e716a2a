//! Helpers shared by the integration tests.
#![allow(dead_code)]

pub mod breeding;
pub mod cli;
pub mod synthetic;

use std::path::PathBuf;

/// A temporary directory that lives as long as the returned guard.
pub fn temp_dir() -> tempfile::TempDir {
    tempfile::tempdir().expect("temp dir")
}

/// `name` inside `dir`.
pub fn path_in(dir: &tempfile::TempDir, name: &str) -> PathBuf {
    dir.path().join(name)
}
