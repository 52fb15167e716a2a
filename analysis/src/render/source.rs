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
        /// The environment of the config's list it is simulated in (none: the list's first).
        environment: Option<String>,
    },
    /// Individual `id` of a run database, decoded with its experiment's settings.
    Stored {
        /// The database.
        db: PathBuf,
        /// The individual's row id.
        id: i64,
        /// The environment of its experiment's list whose evaluation it stands for (none: the list's
        /// first).
        environment: Option<String>,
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
        RobotSource::Genome { genome, config, .. } => {
            let (g, settings, _) = read_genome(genome, config.as_deref(), None)?;
            decode_body(&g, &settings).map_err(|reason| bad_file(genome, reason))
        }
        RobotSource::Stored { db, id, .. } => stored(db, *id, None).await?.body(),
    }
}

/// The body of the robot and the environment it is evaluated in: a stored individual's experiment's, a
/// genome's config's, flat ground for a body file or a genome without a config.
pub async fn pictured(source: &RobotSource) -> Result<(Body, sim::Environment)> {
    Ok(match simulated(source).await? {
        Simulated::File {
            phenotype,
            settings,
            ..
        } => (phenotype.body, settings.environment),
        Simulated::Stored(g) => (g.body()?, g.sim.environment),
    })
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
        RobotSource::Genome {
            genome,
            config,
            environment,
        } => {
            let (g, decode, settings) =
                read_genome(genome, config.as_deref(), environment.as_deref())?;
            let phenotype = g
                .decode(&decode)
                .map_err(|e| bad_file(genome, format!("does not decode into a robot: {e}")))?;
            Ok(Simulated::File {
                title: genome.display().to_string(),
                phenotype,
                settings,
            })
        }
        RobotSource::Stored {
            db,
            id,
            environment,
        } => Ok(Simulated::Stored(Box::new(
            stored(db, *id, environment.as_deref()).await?,
        ))),
    }
}

/// Stored individual `id`, as evaluated in the environment `environment` of its experiment's list (none:
/// the list's first).
async fn stored(db: &Path, id: i64, environment: Option<&str>) -> Result<StoredGenotype> {
    let database = Database::open(db).await?;
    let stored = stored_genotype(&database, id).await;
    database.close().await;
    match environment {
        Some(name) => stored?.in_environment(name),
        None => stored,
    }
}

fn read_body(path: &Path) -> Result<Body> {
    let tree = robot::body::from_json(&read(path)?)
        .map_err(|e| bad_file(path, format!("not a valid body file: {e}")))?;
    Body::build(&tree).map_err(|e| bad_file(path, format!("not a valid body: {e}")))
}

/// A genome file with the decode and simulation settings of `config` (the defaults without one), in the
/// environment `environment` of its list (none: the list's first).
fn read_genome(
    genome: &Path,
    config: Option<&Path>,
    environment: Option<&str>,
) -> Result<(Genotype, DecodeSettings, sim::Settings)> {
    let (decode, settings) = match config {
        None if environment.is_some() => {
            return Err(AnalysisError::Argument(
                "--environment chooses an environment of an experiment's list: give the genome's \
                 --config"
                    .into(),
            ));
        }
        None => (DecodeSettings::default(), sim::Settings::default()),
        Some(c) => {
            let e = EvaluationConfig::parse(&read(c)?).map_err(|e| bad_file(c, e))?;
            let settings = settings_in(&e, environment).map_err(|e| bad_file(c, e))?;
            (e.decode_settings(), settings)
        }
    };
    let g = Genotype::from_json(&read(genome)?)
        .map_err(|e| bad_file(genome, format!("not a valid genome file: {e}")))?;
    Ok((g, decode, settings))
}

/// The settings of an evaluation in the environment `name` of the config's list (none: the list's first, or
/// `[sim]`'s alone without a list).
fn settings_in(config: &EvaluationConfig, name: Option<&str>) -> Result<sim::Settings, String> {
    let names: Vec<&str> = config
        .environments
        .iter()
        .map(|e| e.name.as_str())
        .collect();
    let k = match name {
        None => 0,
        Some(_) if names.is_empty() => {
            return Err(
                "it evaluates every robot in its [sim] environment alone, not in a list of them, so \
                 --environment has nothing to choose"
                    .into(),
            );
        }
        Some(n) => names.iter().position(|&m| m == n).ok_or_else(|| {
            format!(
                "it has no environment {n:?}; its environments are {}",
                names.join(", ")
            )
        })?,
    };
    Ok(config.evaluation_settings().swap_remove(k))
}

/// The body a genotype decodes into.
fn decode_body(g: &Genotype, settings: &DecodeSettings) -> Result<Body, String> {
    g.decode(settings)
        .map(|p| p.body)
        .map_err(|e| format!("does not decode into a robot: {e}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    const TREE: &str = "name = \"t\"\nencoding = \"tree\"\nseed = 3\ndatabase = \"t.sqlite\"\n";

    #[test]
    fn a_genome_is_simulated_in_the_environment_of_the_list_that_is_named() {
        let listed = EvaluationConfig::parse(&format!(
            "{TREE}[[environments]]\nname = \"flat\"\n\
             [[environments]]\nname = \"hill\"\nkind = \"slope\"\nangle = 10.0\n"
        ))
        .unwrap();
        let [flat, hill] = [0, 1].map(|k| listed.environments[k].environment);
        assert_eq!(settings_in(&listed, None).unwrap().environment, flat);
        assert_eq!(
            settings_in(&listed, Some("hill")).unwrap().environment,
            hill
        );
        assert_eq!(
            settings_in(&listed, Some("crater")).unwrap_err(),
            "it has no environment \"crater\"; its environments are flat, hill"
        );
        let alone = EvaluationConfig::parse(TREE).unwrap();
        assert_eq!(settings_in(&alone, None).unwrap(), alone.sim);
        assert!(
            settings_in(&alone, Some("flat"))
                .unwrap_err()
                .contains("--environment has nothing to choose")
        );
    }
}
