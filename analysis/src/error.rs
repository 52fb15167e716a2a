//! What can go wrong when reading run databases and writing reports.

use std::path::PathBuf;

/// An error of the analysis library.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// A trait name that is not a column of `individuals`.
    #[error("unknown trait {name:?}; the known traits are: {known}")]
    UnknownTrait {
        /// What the user typed.
        name: String,
        /// Every known trait name.
        known: String,
    },
    /// A database that cannot be read: missing, not heredity's, newer, damaged.
    #[error(transparent)]
    Database(#[from] lineage::Error),
    /// Writing an output file failed.
    #[error("cannot write {}: {source}", path.display())]
    Write {
        /// The file being written.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// Drawing a figure failed.
    #[error("cannot draw {}: {reason}", path.display())]
    Plot {
        /// The figure file.
        path: PathBuf,
        /// What plotters said.
        reason: String,
    },
    /// An input file that does not give what was asked for.
    #[error("{}: {reason}", path.display())]
    BadInput {
        /// The file.
        path: PathBuf,
        /// Why.
        reason: String,
    },
    /// Writing a picture failed.
    #[error(transparent)]
    Render(#[from] crate::render::RenderError),
    /// No individual has the id asked for.
    #[error("{} holds no individual with id {id}", path.display())]
    NoIndividual {
        /// The id asked for.
        id: i64,
        /// The database.
        path: PathBuf,
    },
    /// A stored individual that cannot be decoded.
    #[error("individual {id} cannot be decoded: {reason}")]
    BadIndividual {
        /// Its id.
        id: i64,
        /// Why.
        reason: String,
    },
    /// An argument outside the range it may take.
    #[error("{0}")]
    Argument(String),
    /// A stored individual that cannot be replayed.
    #[error("cannot replay individual {id}: {reason}")]
    Replay {
        /// Its id.
        id: i64,
        /// Why.
        reason: String,
    },
    /// Nothing to analyse.
    #[error("no data: {0}")]
    NoData(String),
    /// A run whose parents do not form a pedigree (a parent missing from the run, a cycle, a repeated id).
    #[error("the pedigree of {run} is broken: {reason}")]
    Pedigree {
        /// The run (its label) or the pool.
        run: String,
        /// What is wrong, naming the robots.
        reason: String,
    },
    /// Records the animal model cannot take, or equations it cannot factor.
    #[error("animal model: {0}")]
    Model(String),
}

/// Result with [`AnalysisError`].
pub type Result<T, E = AnalysisError> = std::result::Result<T, E>;
