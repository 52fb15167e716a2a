//! Where the robot to draw comes from: a body file, a genome file, or a run database.

use crate::db::{Database, stored_genotype};
use crate::error::{AnalysisError, Result};
use robot::encoding::ExperimentEncoding;
use robot::genotype::DecodeSettings;
use robot::{Body, Genotype};
use std::path::{Path, PathBuf};

/// A robot to draw.
#[derive(Debug, Clone)]
pub enum RobotSource {
    /// A body file (see bodies/).
    Body(PathBuf),
    /// A genome file, decoded with the default settings or those of an experiment config.
    Genome {
        /// The genome file.
        genome: PathBuf,
        /// The experiment config whose decode settings apply.
        config: Option<PathBuf>,
    },
    /// Individual `id` of a run database, decoded with its experiment's settings.
    Stored {
        /// The database.
        db: PathBuf,
        /// The individual's row id.
        id: i64,
    },
}

/// Why a file does not give a robot.
fn bad_file(path: &Path, reason: impl std::fmt::Display) -> AnalysisError {
    AnalysisError::BadInput {
        path: path.to_path_buf(),
        reason: reason.to_string(),
    }
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| bad_file(path, format!("cannot read it: {e}")))
}

/// The body of the robot, placed on the grid.
pub async fn body_of(source: &RobotSource) -> Result<Body> {
    match source {
        RobotSource::Body(path) => {
            let tree = robot::body::from_json(&read(path)?)
                .map_err(|e| bad_file(path, format!("not a valid body file: {e}")))?;
            Body::build(&tree).map_err(|e| bad_file(path, format!("not a valid body: {e}")))
        }
        RobotSource::Genome { genome, config } => {
            let settings = match config {
                None => DecodeSettings::default(),
                Some(c) => {
                    let e: ExperimentEncoding = toml::from_str(&read(c)?)
                        .map_err(|e| bad_file(c, format!("not an experiment config: {e}")))?;
                    e.params
                        .validate()
                        .map_err(|e| bad_file(c, format!("invalid: {e}")))?;
                    e.encoding.build(&e.params).decode_settings()
                }
            };
            let g = Genotype::from_json(&read(genome)?)
                .map_err(|e| bad_file(genome, format!("not a valid genome file: {e}")))?;
            decode_body(&g, &settings).map_err(|reason| bad_file(genome, reason))
        }
        RobotSource::Stored { db, id } => {
            let database = Database::open(db).await?;
            let stored = stored_genotype(&database, *id).await;
            database.close().await;
            stored?.body()
        }
    }
}

/// The body a genotype decodes into.
fn decode_body(g: &Genotype, settings: &DecodeSettings) -> Result<Body, String> {
    g.decode(settings)
        .map(|p| p.body)
        .map_err(|e| format!("does not decode into a robot: {e}"))
}
