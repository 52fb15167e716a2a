//! The runs of one or more databases, read into memory from one consistent snapshot each.

use crate::stats::scale::{self, NotLoggable};
use crate::traits::Trait;
use robot::Shares;
use std::collections::HashMap;
use std::path::PathBuf;

pub use lineage::Status;

/// One individual with its traits.
#[derive(Debug, Clone, PartialEq)]
pub struct Individual {
    /// Row id (unique within its database).
    pub id: i64,
    /// Generation index.
    pub generation: u32,
    /// Index within its generation.
    pub position: u32,
    /// Row ids of its parents (none in generation 0).
    pub parents: Vec<i64>,
    /// The first parent's shares of it: stored by the master since schema 4, or recovered by breeding it
    /// again ([`crate::db::recover_shares`]); none in generation 0.
    pub shares: Option<Shares>,
    /// Evaluation status.
    pub status: Status,
    /// Trait values by [`Trait::index`]; `None` when not evaluated, failed, or not finite.
    pub traits: [Option<f64>; Trait::COUNT],
}

impl Individual {
    /// The value of a trait, only for a successfully evaluated individual.
    pub fn get(&self, t: Trait) -> Option<f64> {
        if self.status == Status::Ok {
            self.traits[t.index()]
        } else {
            None
        }
    }
}

/// One run of an experiment (a row of `experiments`) with every individual written so far.
#[derive(Debug, Clone)]
pub struct Run {
    /// The database it came from.
    pub source: PathBuf,
    /// Row id of the experiment in that database.
    pub experiment_id: i64,
    /// Experiment name.
    pub name: String,
    /// Genetic encoding.
    pub encoding: String,
    /// The trait the run selected on, stored with it.
    pub fitness: String,
    /// Index of the run among the config's runs.
    pub run: u32,
    /// The run's seed.
    pub seed: u64,
    /// Individuals per generation, as configured.
    pub population_size: u32,
    /// Generations planned.
    pub generations_planned: u32,
    /// Whether the master marked the run finished.
    pub finished: bool,
    /// The engine identity (`sim::ENGINE`) its evaluations came from; `None` when the database
    /// predates its recording.
    pub engine: Option<String>,
    /// The code that created the run (`lineage::code_version`: version and commit); empty when unknown.
    pub code_version: String,
    /// The config file the run was created from, as written.
    pub config: String,
    /// Individuals by generation, each in position order; index = generation number.
    pub generations: Vec<Vec<Individual>>,
    /// Each individual's evaluation in each environment of the run's list (none without a list).
    pub environments: Environments,
    by_id: HashMap<i64, (usize, usize)>,
}

/// The environments of a run's list and every individual's traits in each.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Environments {
    /// The environments' names, in list order.
    pub names: Vec<String>,
    /// By individual id: its traits in each environment, in list order; `None` where it failed there.
    pub values: HashMap<i64, Vec<Option<[Option<f64>; Trait::COUNT]>>>,
}

impl Environments {
    /// Whether the run had no list.
    pub fn is_empty(&self) -> bool {
        self.names.is_empty()
    }
}

impl Run {
    /// A run from its metadata and individuals (any order).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        source: PathBuf,
        experiment_id: i64,
        name: String,
        encoding: String,
        fitness: String,
        run: u32,
        seed: u64,
        population_size: u32,
        generations_planned: u32,
        finished: bool,
        mut individuals: Vec<Individual>,
    ) -> Run {
        individuals.sort_by_key(|i| (i.generation, i.position, i.id));
        let count = individuals.last().map_or(0, |i| i.generation as usize + 1);
        let mut generations: Vec<Vec<Individual>> = vec![Vec::new(); count];
        for i in individuals {
            generations[i.generation as usize].push(i);
        }
        let by_id = generations
            .iter()
            .enumerate()
            .flat_map(|(g, v)| v.iter().enumerate().map(move |(k, i)| (i.id, (g, k))))
            .collect();
        Run {
            source,
            experiment_id,
            name,
            encoding,
            fitness,
            run,
            seed,
            population_size,
            generations_planned,
            finished,
            engine: None,
            code_version: String::new(),
            config: String::new(),
            generations,
            environments: Environments::default(),
            by_id,
        }
    }

    /// The ground its robots are pictured on: the first environment it evaluated them in (its only one
    /// without a list of environments), from its stored config; flat ground when that does not parse.
    pub fn pictured_ground(&self) -> sim::Environment {
        sim::EvaluationConfig::parse(&self.config)
            .ok()
            .and_then(|c| c.evaluation_settings().first().map(|s| s.environment))
            .unwrap_or_default()
    }

    /// The run as evaluated in its environment `name` alone: each individual's traits are those it had
    /// there (failed where it failed there); none when the run's list has no such environment.
    pub fn in_environment(&self, name: &str) -> Option<Run> {
        let k = self.environments.names.iter().position(|n| n == name)?;
        let mut out = self.clone();
        out.environments = Environments::default();
        for i in out.generations.iter_mut().flatten() {
            if i.status == Status::Pending {
                continue;
            }
            match self.environments.values.get(&i.id).and_then(|v| v.get(k)) {
                Some(Some(traits)) => {
                    i.traits = *traits;
                    i.status = Status::Ok;
                }
                _ => {
                    i.traits = [None; Trait::COUNT];
                    i.status = Status::Failed;
                }
            }
        }
        Some(out)
    }

    /// The individual with row id `id`, if it belongs to this run.
    pub fn individual(&self, id: i64) -> Option<&Individual> {
        self.by_id.get(&id).map(|&(g, k)| &self.generations[g][k])
    }

    /// Whether every individual of generation `g` has been evaluated (successfully or not).
    pub fn is_complete(&self, g: usize) -> bool {
        self.generations
            .get(g)
            .is_some_and(|v| !v.is_empty() && v.iter().all(|i| i.status != Status::Pending))
    }

    /// The number of leading generations that are complete: the part of a run still being written that the
    /// analysis uses.
    pub fn complete_generations(&self) -> usize {
        (0..self.generations.len())
            .take_while(|&g| self.is_complete(g))
            .count()
    }

    /// Individuals per status, over the whole run.
    pub fn status_counts(&self) -> (usize, usize, usize) {
        let all = self.generations.iter().flatten();
        let count = |s| all.clone().filter(|i| i.status == s).count();
        (
            count(Status::Ok),
            count(Status::Failed),
            count(Status::Pending),
        )
    }

    /// A label for this run in tables: database file name, experiment name and run index.
    pub fn label(&self) -> String {
        let file = self.source.file_name().map_or_else(
            || self.source.display().to_string(),
            |f| f.to_string_lossy().into_owned(),
        );
        format!("{file}:{}#{}", self.name, self.run)
    }
}

/// Every run read from the databases given.
#[derive(Debug, Clone, Default)]
pub struct Dataset {
    /// The runs, in the order of the databases and then of their experiment ids.
    pub runs: Vec<Run>,
}

/// One trait's log scale in a data set: its offset c, or why it has none.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct LogScale {
    /// The trait.
    #[serde(rename = "trait", serialize_with = "trait_name")]
    pub trait_: Trait,
    /// The offset c of log(x + c), or why there is none.
    pub offset: Result<f64, NotLoggable>,
}

fn trait_name<S: serde::Serializer>(t: &Trait, s: S) -> std::result::Result<S::Ok, S::Error> {
    s.serialize_str(t.name())
}

impl Dataset {
    /// The same data set with every trait value on the log scale ([`crate::stats::scale`]): log(x + c), with c
    /// one hundredth of the trait's median over every evaluated robot of every run (one c for all encodings,
    /// so that they stay comparable). A trait without a log scale is left without values; the returned
    /// scales say which and why.
    pub fn on_log_scale(&self) -> (Dataset, Vec<LogScale>) {
        let scales: Vec<LogScale> = Trait::ALL
            .iter()
            .map(|&t| {
                let values: Vec<f64> = self
                    .runs
                    .iter()
                    .flat_map(|r| r.generations.iter().flatten())
                    .filter_map(|i| i.get(t))
                    .collect();
                LogScale {
                    trait_: t,
                    offset: scale::log_offset(&values),
                }
            })
            .collect();
        let mut out = self.clone();
        for i in out
            .runs
            .iter_mut()
            .flat_map(|r| r.generations.iter_mut().flatten())
        {
            for s in &scales {
                let v = &mut i.traits[s.trait_.index()];
                *v = match s.offset {
                    Ok(c) => v.and_then(|x| scale::log(x, c)),
                    Err(_) => None,
                };
            }
        }
        (out, scales)
    }

    /// The environments of the runs' lists, in the order the runs list them first.
    pub fn environment_names(&self) -> Vec<String> {
        let mut names: Vec<String> = Vec::new();
        for n in self.runs.iter().flat_map(|r| &r.environments.names) {
            if !names.contains(n) {
                names.push(n.clone());
            }
        }
        names
    }

    /// The runs that were evaluated in environment `name`, as evaluated there alone
    /// ([`Run::in_environment`]).
    pub fn in_environment(&self, name: &str) -> Dataset {
        Dataset {
            runs: self
                .runs
                .iter()
                .filter_map(|r| r.in_environment(name))
                .collect(),
        }
    }

    /// The encodings present, sorted by name.
    pub fn encodings(&self) -> Vec<String> {
        let mut e: Vec<String> = self.runs.iter().map(|r| r.encoding.clone()).collect();
        e.sort();
        e.dedup();
        e
    }

    /// The runs of one encoding.
    pub fn runs_of<'a>(&'a self, encoding: &'a str) -> impl Iterator<Item = &'a Run> + 'a {
        self.runs.iter().filter(move |r| r.encoding == encoding)
    }

    /// Every successfully evaluated individual of the complete generations of every run.
    pub fn evaluated(&self) -> impl Iterator<Item = &Individual> {
        self.runs.iter().flat_map(|r| {
            r.generations[..r.complete_generations()]
                .iter()
                .flatten()
                .filter(|i| i.status == Status::Ok)
        })
    }

    /// The traits with at least one value in the complete generations.
    pub fn traits_present(&self) -> Vec<Trait> {
        Trait::ALL
            .into_iter()
            .filter(|&t| self.evaluated().any(|i| i.get(t).is_some()))
            .collect()
    }

    /// Whether every run selected on speed (the paper's setup, as each run's stored config says), so that the
    /// fitness and speed columns are the same and one of them can be left out of a report.
    pub fn fitness_is_speed(&self) -> bool {
        self.runs.iter().all(|r| r.fitness == Trait::SPEED.name())
    }

    /// The unit of the fitness: that of the trait every run selected on (none when runs differ).
    pub fn fitness_unit(&self) -> Option<&'static str> {
        let first = self.runs.first()?;
        if self.runs.iter().any(|r| r.fitness != first.fitness) {
            return None;
        }
        first.fitness.parse::<Trait>().ok()?.unit()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn run_with_config(config: &str) -> Run {
        let mut run = Run::new(
            PathBuf::from("x.sqlite"),
            1,
            "x".into(),
            "tree".into(),
            "speed".into(),
            0,
            1,
            2,
            1,
            true,
            Vec::new(),
        );
        run.config = format!("encoding = \"tree\"\nseed = 1\n{config}");
        run
    }

    #[test]
    fn a_run_is_pictured_on_the_first_ground_it_was_evaluated_on() {
        use sim::Ground;
        assert!(run_with_config("").pictured_ground().is_default());
        let steps =
            run_with_config("[sim.environment]\nkind = \"steps\"\nheight = 0.03\ndepth = 0.2\n");
        assert_eq!(
            steps.pictured_ground().ground,
            Ground::Steps {
                height: 0.03,
                depth: 0.2
            }
        );
        let list = run_with_config(
            "[[environments]]\nname = \"hill\"\nkind = \"slope\"\nangle = 10.0\n\
             [[environments]]\nname = \"flat\"\n",
        );
        assert_eq!(
            list.pictured_ground().ground,
            Ground::Slope {
                angle: 10.0,
                direction: 0.0
            }
        );
        assert!(run_with_config("[sim\n").pictured_ground().is_default());
    }
}
