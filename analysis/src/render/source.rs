//! Where the robot to draw comes from: a body file, a genome file, or a run database.

use crate::db::{Database, StoredGenotype, stored_genotype};
use crate::error::{AnalysisError, Result};
use robot::genotype::DecodeSettings;
use robot::{Body, Genotype, Phenotype};
use sim::EvaluationConfig;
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
        RobotSource::Body(path) => read_body(path),
        RobotSource::Genome { genome, config } => {
            let (g, settings, _) = read_genome(genome, config.as_deref())?;
            decode_body(&g, &settings).map_err(|reason| bad_file(genome, reason))
        }
        RobotSource::Stored { db, id } => stored(db, *id).await?.body(),
    }
}

/// The body of the robot and the environment it is evaluated in: a stored individual's experiment's, a
/// genome's config's, flat ground for a body file or a genome without a config.
pub async fn pictured(source: &RobotSource) -> Result<(Body, sim::Environment)> {
    match source {
        RobotSource::Body(path) => Ok((read_body(path)?, sim::Environment::default())),
        RobotSource::Genome { genome, config } => {
            let (g, decode, settings) = read_genome(genome, config.as_deref())?;
            let body = decode_body(&g, &decode).map_err(|reason| bad_file(genome, reason))?;
            Ok((body, settings.environment))
        }
        RobotSource::Stored { db, id } => {
            let g = stored(db, *id).await?;
            Ok((g.body()?, g.sim.environment))
        }
    }
}

/// A robot to simulate: its body and brain, and the simulation settings that apply.
#[derive(Debug, Clone)]
pub enum Simulated {
    /// A body file with the reference gait, or a genome file, simulated with the default settings or
    /// those of its experiment config.
    File {
        /// What it is, for people.
        title: String,
        /// Body and brain.
        phenotype: Phenotype,
        /// How it is simulated.
        settings: sim::Settings,
    },
    /// A stored individual, with its experiment's settings and its stored outcome.
    Stored(Box<StoredGenotype>),
}

/// The robot of `source`, ready to simulate: a body file gets the reference gait (as `worker eval --body`).
pub async fn simulated(source: &RobotSource) -> Result<Simulated> {
    match source {
        RobotSource::Body(path) => {
            let body = read_body(path)?;
            let joints = body.joint_count();
            Ok(Simulated::File {
                title: format!("{} with the reference gait", path.display()),
                phenotype: Phenotype {
                    body,
                    brain: robot::Brain::Oscillators(robot::brain::reference_gait(joints)),
                },
                settings: sim::Settings::default(),
            })
        }
        RobotSource::Genome { genome, config } => {
            let (g, decode, settings) = read_genome(genome, config.as_deref())?;
            let phenotype = g
                .decode(&decode)
                .map_err(|e| bad_file(genome, format!("does not decode into a robot: {e}")))?;
            Ok(Simulated::File {
                title: genome.display().to_string(),
                phenotype,
                settings,
            })
        }
        RobotSource::Stored { db, id } => Ok(Simulated::Stored(Box::new(stored(db, *id).await?))),
    }
}

async fn stored(db: &Path, id: i64) -> Result<StoredGenotype> {
    let database = Database::open(db).await?;
    let stored = stored_genotype(&database, id).await;
    database.close().await;
    stored
}

fn read_body(path: &Path) -> Result<Body> {
    let tree = robot::body::from_json(&read(path)?)
        .map_err(|e| bad_file(path, format!("not a valid body file: {e}")))?;
    Body::build(&tree).map_err(|e| bad_file(path, format!("not a valid body: {e}")))
}

/// A genome file with the decode and simulation settings of `config` (the defaults without one).
fn read_genome(
    genome: &Path,
    config: Option<&Path>,
) -> Result<(Genotype, DecodeSettings, sim::Settings)> {
    let (decode, settings) = match config {
        None => (DecodeSettings::default(), sim::Settings::default()),
        Some(c) => {
            let e = EvaluationConfig::parse(&read(c)?).map_err(|e| bad_file(c, e))?;
            (e.decode_settings(), e.sim)
        }
    };
    let g = Genotype::from_json(&read(genome)?)
        .map_err(|e| bad_file(genome, format!("not a valid genome file: {e}")))?;
    Ok((g, decode, settings))
}

/// The body a genotype decodes into.
fn decode_body(g: &Genotype, settings: &DecodeSettings) -> Result<Body, String> {
    g.decode(settings)
        .map(|p| p.body)
        .map_err(|e| format!("does not decode into a robot: {e}"))
}
