//! The heredity master: experiment config, the evolutionary loop (selection and variation), the worker pool,
//! and the runs' bookkeeping in the lineage database (the `lineage` crate). The master never simulates; workers do.

pub mod config;
pub mod dispatch;
pub mod evolution;
pub mod flight;
pub mod metrics;
pub mod progress;
pub mod run;
pub mod study;
