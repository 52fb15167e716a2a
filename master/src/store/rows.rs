//! The rows the store reads and writes.

use sim::Traits;
use sqlx::Row;
use sqlx::sqlite::{SqliteArguments, SqliteRow};

/// A new experiment run.
#[derive(Debug)]
pub struct NewExperiment<'a> {
    /// Experiment name from the config.
    pub name: &'a str,
    /// Encoding name.
    pub encoding: &'a str,
    /// Index of this run.
    pub run: u32,
    /// Runs planned in this database.
    pub runs: u32,
    /// The run's seed.
    pub seed: u64,
    /// Individuals per generation.
    pub population_size: u32,
    /// Generations in the run.
    pub generations: u32,
    /// The config file as written.
    pub config_text: &'a str,
    /// The config with every default filled in.
    pub config_json: &'a str,
}

/// An experiment run as stored.
#[derive(Debug, Clone)]
pub struct ExperimentRow {
    /// Row id.
    pub id: i64,
    /// Experiment name.
    pub name: String,
    /// Encoding name.
    pub encoding: String,
    /// Index of the run.
    pub run: u32,
    /// Runs planned when it was created.
    pub runs: u32,
    /// The run's seed.
    pub seed: u64,
    /// The config with defaults, as JSON.
    pub config_json: String,
    /// Whether the run reached its last generation.
    pub finished: bool,
}

impl ExperimentRow {
    pub(super) fn from_row(r: &SqliteRow) -> anyhow::Result<Self> {
        Ok(ExperimentRow {
            id: r.try_get("id")?,
            name: r.try_get("name")?,
            encoding: r.try_get("encoding")?,
            run: r.try_get::<i64, _>("run")? as u32,
            runs: r.try_get::<i64, _>("runs")? as u32,
            seed: r.try_get::<i64, _>("seed")? as u64,
            config_json: r.try_get("config_json")?,
            finished: r.try_get::<Option<String>, _>("finished_at")?.is_some(),
        })
    }
}

/// An individual about to be written, before evaluation.
#[derive(Debug, Clone)]
pub struct NewIndividual {
    /// Index within its generation.
    pub position: u32,
    /// Row ids of the two parents (none in generation 0).
    pub parents: Option<(i64, i64)>,
    /// `heredity.v1.Genotype` protobuf bytes.
    pub genotype: Vec<u8>,
    /// The genotype as JSON, for people and other tools.
    pub genotype_json: String,
    /// Seed sent with its evaluation.
    pub eval_seed: u64,
}

/// An individual read back for selection or for resuming.
#[derive(Debug, Clone)]
pub struct StoredIndividual {
    /// Row id.
    pub id: i64,
    /// Index within its generation.
    pub position: u32,
    /// `heredity.v1.Genotype` protobuf bytes.
    pub genotype: Vec<u8>,
    /// Seed of its evaluation.
    pub eval_seed: u64,
    /// Evaluation outcome so far.
    pub status: Status,
    /// Speed when evaluated successfully.
    pub fitness: Option<f64>,
}

/// Evaluation status of an individual.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Written, not yet evaluated.
    Pending,
    /// Evaluated; traits stored.
    Ok,
    /// Evaluation failed; the reason is stored.
    Failed,
}

impl Status {
    fn parse(s: &str) -> anyhow::Result<Status> {
        match s {
            "pending" => Ok(Status::Pending),
            "ok" => Ok(Status::Ok),
            "failed" => Ok(Status::Failed),
            other => anyhow::bail!("unknown status {other:?} in the database"),
        }
    }
}

impl StoredIndividual {
    pub(super) fn from_row(r: &SqliteRow) -> anyhow::Result<Self> {
        Ok(StoredIndividual {
            id: r.try_get("id")?,
            position: r.try_get::<i64, _>("position")? as u32,
            genotype: r.try_get("genotype")?,
            eval_seed: r.try_get::<i64, _>("eval_seed")? as u64,
            status: Status::parse(r.try_get::<&str, _>("status")?)?,
            fitness: r.try_get("fitness")?,
        })
    }
}

/// The outcome of one individual's evaluation.
#[derive(Debug, Clone)]
pub struct EvalRecord {
    /// Row id of the individual.
    pub id: i64,
    /// Traits, or why there are none.
    pub outcome: Result<Traits, String>,
    /// Attempts it took (including the successful one).
    pub attempts: u32,
    /// The worker that answered last.
    pub worker: Option<String>,
    /// Seconds the worker spent simulating.
    pub wall_seconds: Option<f64>,
}

pub(super) const UPDATE_RESULT: &str = "UPDATE individuals SET
    status = ?, failure = ?, fitness = ?, speed = ?, balance = ?, size = ?, joints = ?, bricks = ?,
    extent_x = ?, extent_y = ?, extent_z = ?, proportion = ?, coverage = ?, limbs = ?, symmetry = ?,
    branching = ?, attempts = ?, worker = ?, wall_seconds = ?,
    evaluated_at = strftime('%Y-%m-%dT%H:%M:%fZ', 'now')
    WHERE id = ?";

type Query<'q> = sqlx::query::Query<'q, sqlx::Sqlite, SqliteArguments>;

impl EvalRecord {
    pub(super) fn bind_update<'q>(&'q self, q: Query<'q>) -> Query<'q> {
        let t = self.outcome.as_ref().ok();
        let m = t.map(|t| &t.morphology);
        q.bind(if t.is_some() { "ok" } else { "failed" })
            .bind(self.outcome.as_ref().err())
            .bind(t.map(|t| t.speed))
            .bind(t.map(|t| t.speed))
            .bind(t.map(|t| t.balance))
            .bind(m.map(|m| m.size))
            .bind(m.map(|m| m.joints))
            .bind(m.map(|m| m.bricks))
            .bind(m.map(|m| m.extent[0]))
            .bind(m.map(|m| m.extent[1]))
            .bind(m.map(|m| m.extent[2]))
            .bind(m.map(|m| m.proportion))
            .bind(m.map(|m| m.coverage))
            .bind(m.map(|m| m.limbs))
            .bind(m.map(|m| m.symmetry))
            .bind(m.map(|m| m.branching))
            .bind(self.attempts)
            .bind(self.worker.as_deref())
            .bind(self.wall_seconds)
            .bind(self.id)
    }
}
