//! The rows the database holds, as Rust types.

use evaluation::{FitnessTrait, Traits};

/// Evaluation status of an individual.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Status {
    /// Written, not yet evaluated.
    Pending,
    /// Evaluated; traits stored.
    Ok,
    /// Evaluation failed; the reason is stored.
    Failed,
}

impl Status {
    /// Parses the `status` column.
    pub fn parse(s: &str) -> Option<Status> {
        match s {
            "pending" => Some(Status::Pending),
            "ok" => Some(Status::Ok),
            "failed" => Some(Status::Failed),
            _ => None,
        }
    }

    /// The column value.
    pub fn name(self) -> &'static str {
        match self {
            Status::Pending => "pending",
            Status::Ok => "ok",
            Status::Failed => "failed",
        }
    }
}

/// Why an evaluation failed, as a code failures can be grouped by (the `failure_code` column).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum FailureCode {
    /// The simulation ran and stopped without a result (non-finite state, a part through the ground...).
    Simulation,
    /// A worker looked at the request and refused it.
    Rejected,
    /// A worker answered with something that is not a valid result.
    InvalidResponse,
    /// Every attempt ended in a transport error or a deadline.
    GaveUp,
    /// A failure stored before codes existed that matches none of the above.
    Other,
}

impl FailureCode {
    /// Every code.
    pub const ALL: [FailureCode; 5] = [
        FailureCode::Simulation,
        FailureCode::Rejected,
        FailureCode::InvalidResponse,
        FailureCode::GaveUp,
        FailureCode::Other,
    ];

    /// The column value.
    pub fn name(self) -> &'static str {
        match self {
            FailureCode::Simulation => "simulation",
            FailureCode::Rejected => "rejected",
            FailureCode::InvalidResponse => "invalid_response",
            FailureCode::GaveUp => "gave_up",
            FailureCode::Other => "other",
        }
    }

    /// Parses the column value.
    pub fn parse(s: &str) -> Option<FailureCode> {
        FailureCode::ALL.into_iter().find(|c| c.name() == s)
    }
}

/// A failed evaluation: its code and the full reason.
#[derive(Debug, Clone, PartialEq)]
pub struct Failure {
    /// What kind of failure.
    pub code: FailureCode,
    /// The reason, for people.
    pub message: String,
}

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
    /// The trait the run selects on.
    pub fitness: FitnessTrait,
    /// The config file as written.
    pub config_text: &'a str,
    /// The config with every default filled in.
    pub config_json: &'a str,
    /// The engine identity its evaluations come from (`sim::ENGINE`).
    pub engine: &'a str,
}

/// An experiment run as stored.
#[derive(Debug, Clone, PartialEq)]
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
    /// Individuals per generation.
    pub population_size: u32,
    /// Generations planned.
    pub generations: u32,
    /// Name of the trait the run selected on (always speed before schema 2).
    pub fitness: String,
    /// The config file as written.
    pub config_text: String,
    /// The config with defaults, as JSON.
    pub config_json: String,
    /// The code that created the run: the package version, then the git commit (the version alone before
    /// commits were recorded).
    pub code_version: String,
    /// Whether the run reached its last generation.
    pub finished: bool,
    /// The engine identity its evaluations came from (`None` before schema 3: unknown).
    pub engine: Option<String>,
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
    /// The first parent's shares of it (none in generation 0).
    pub shares: Option<ParentShares>,
}

/// The first parent's share of a child's genes, for the body and for the brain, as crossover measured it;
/// the second parent gave the rest.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ParentShares {
    /// Of the body's genes.
    pub body: f64,
    /// Of the brain's genes.
    pub brain: f64,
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
    /// Fitness when evaluated successfully.
    pub fitness: Option<f64>,
}

/// The outcome of one individual's evaluation.
#[derive(Debug, Clone)]
pub struct EvalRecord {
    /// Row id of the individual.
    pub id: i64,
    /// Traits, or why there are none.
    pub outcome: Result<Traits, Failure>,
    /// The fitness selection reads, when evaluated.
    pub fitness: Option<f64>,
    /// Attempts it took (including the successful one).
    pub attempts: u32,
    /// The worker that answered last.
    pub worker: Option<String>,
    /// Seconds the worker spent simulating.
    pub wall_seconds: Option<f64>,
    /// Its evaluation in each environment of its experiment's list, in list order (none without a list).
    pub environments: Vec<EnvironmentRecord>,
}

/// The outcome of one individual's evaluation in one environment of its experiment's list.
#[derive(Debug, Clone)]
pub struct EnvironmentRecord {
    /// The environment's index in the list.
    pub index: u32,
    /// Its name.
    pub name: String,
    /// Traits, or why there are none.
    pub outcome: Result<Traits, Failure>,
    /// The fitness trait's value in this environment, when evaluated.
    pub fitness: Option<f64>,
    /// Attempts it took (including the successful one).
    pub attempts: u32,
    /// The worker that answered last.
    pub worker: Option<String>,
    /// Seconds the worker spent simulating.
    pub wall_seconds: Option<f64>,
}

/// A generation as stored.
#[derive(Debug, Clone, PartialEq)]
pub struct GenerationRow {
    /// Its experiment run.
    pub experiment_id: i64,
    /// Generation index.
    pub generation: u32,
    /// What the encoding needs to continue exactly (JSON), if anything.
    pub encoding_state: Option<String>,
    /// Whether every individual of it has been evaluated.
    pub completed: bool,
    /// Seconds from dispatch to its last stored result.
    pub wall_seconds: Option<f64>,
    /// Seconds the master spent on it (variation and database writes).
    pub master_seconds: Option<f64>,
}

/// Every stored column of an individual that the determinism contract covers (not timestamps, the worker or
/// wall times), for tools and tests that compare whole databases.
#[derive(Debug, Clone, PartialEq)]
pub struct IndividualRow {
    /// Row id.
    pub id: i64,
    /// Its experiment run.
    pub experiment_id: i64,
    /// Generation index.
    pub generation: u32,
    /// Index within its generation.
    pub position: u32,
    /// Parents' row ids (none in generation 0).
    pub parents: Option<(i64, i64)>,
    /// The first parent's shares of it (none in generation 0 and before schema 4).
    pub shares: Option<ParentShares>,
    /// `heredity.v1.Genotype` protobuf bytes.
    pub genotype: Vec<u8>,
    /// Seed of its evaluation.
    pub eval_seed: u64,
    /// Evaluation status.
    pub status: Status,
    /// The failure, when it failed (code `None` for rows written before schema 2 by a build without codes).
    pub failure: Option<(Option<FailureCode>, String)>,
    /// Fitness, when evaluated.
    pub fitness: Option<f64>,
    /// Trait values in [`evaluation::TRAITS`] order, when evaluated.
    pub traits: Vec<Option<f64>>,
    /// Attempts made.
    pub attempts: u32,
}

/// One individual's evaluation in one environment of its experiment's list, as stored: every column the
/// determinism contract covers.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvironmentRow {
    /// The individual's row id.
    pub individual_id: i64,
    /// The environment's index in the list.
    pub environment: u32,
    /// Its name.
    pub name: String,
    /// Evaluation status (never pending: a row is written with its result).
    pub status: Status,
    /// The failure, when it failed.
    pub failure: Option<(Option<FailureCode>, String)>,
    /// The fitness trait's value in this environment, when evaluated.
    pub fitness: Option<f64>,
    /// Trait values in [`evaluation::TRAITS`] order, when evaluated.
    pub traits: Vec<Option<f64>>,
    /// Attempts made.
    pub attempts: u32,
}
