//! Analysis of heredity run databases: heritability (offspring on midparent regression with bootstrap
//! intervals), diversity, evolutionary dynamics and the breeder's equation, lineage queries, tables, plots and
//! an HTML/Markdown report.
//!
//! Databases are only read, each from one snapshot, so a run still being written is read consistently.

pub mod ancestry;
pub mod dataset;
pub mod db;
pub mod error;
pub mod format;
pub mod gallery;
pub mod model;
pub mod plots;
pub mod render;
pub mod replay;
pub mod report;
pub mod robots;
pub mod stats;
pub mod study;
pub mod table;
pub mod traits;
pub mod trajectory;

pub use dataset::{Dataset, Individual, Run, Status};
pub use error::{AnalysisError, Result};
pub use traits::Trait;
