//! The heredity master: experiment config, the evolutionary loop (selection and variation), the worker pool,
//! and the SQLite lineage store. The master never simulates; workers do.

pub mod config;
pub mod dispatch;
pub mod evolution;
pub mod progress;
pub mod run;
pub mod store;
