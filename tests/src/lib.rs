//! Helpers for the end-to-end tests in `tests/`: the workspace's binaries, and worker processes started on
//! loopback and stopped when dropped.

pub mod binaries;
pub mod worker_process;

pub use binaries::workspace_binary;
pub use worker_process::WorkerProcess;
