//! Several environments per individual: the named list every robot is evaluated in, and how its fitness
//! is made from theirs.
//!
//! Read from a config's top level:
//!
//! ```toml
//! environment_fitness = "mean"   # mean | min | the name of one environment
//!
//! [[environments]]
//! name = "flat"
//!
//! [[environments]]
//! name = "slope"
//! kind = "slope"
//! angle = 10.0
//! ```
//!
//! Each entry is an environment table (as `[sim.environment]`) with a name. Without a list an individual is
//! evaluated once, in `[sim.environment]`, as before lists existed.

use crate::environment::{Environment, EnvironmentTable};
use serde::{Deserialize, Serialize};
use thiserror::Error;

/// The most environments one individual is evaluated in.
pub const MAX_ENVIRONMENTS: usize = 16;

/// One entry of a list of environments.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(try_from = "EnvironmentTable", into = "EnvironmentTable")]
pub struct NamedEnvironment {
    /// What its traits are stored and reported under.
    pub name: String,
    /// The ground and its friction.
    pub environment: Environment,
}

impl TryFrom<EnvironmentTable> for NamedEnvironment {
    type Error = String;

    fn try_from(mut t: EnvironmentTable) -> Result<Self, String> {
        let name = t
            .name
            .take()
            .ok_or("environments: every entry needs a name")?;
        Ok(NamedEnvironment {
            name,
            environment: Environment::try_from(t)?,
        })
    }
}

impl From<NamedEnvironment> for EnvironmentTable {
    fn from(e: NamedEnvironment) -> Self {
        let mut t = EnvironmentTable::from(e.environment);
        t.name = Some(e.name);
        t
    }
}

/// How an individual's fitness is made from its fitness in each environment.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub enum EnvironmentFitness {
    /// The mean over the environments.
    #[default]
    Mean,
    /// The lowest: a robot is as fit as it is in its worst environment.
    Min,
    /// The fitness in the environment of this name; the others are measured and stored only.
    Only(String),
}

impl EnvironmentFitness {
    /// Whether it is the default, left out of a stored config.
    pub fn is_default(&self) -> bool {
        *self == EnvironmentFitness::Mean
    }

    /// The fitness of an individual whose fitness in the environments of `list` is `values`, in list order.
    pub fn of(&self, list: &[NamedEnvironment], values: &[f64]) -> f64 {
        match self {
            EnvironmentFitness::Mean => values.iter().sum::<f64>() / values.len() as f64,
            EnvironmentFitness::Min => values.iter().copied().fold(f64::INFINITY, f64::min),
            EnvironmentFitness::Only(name) => list
                .iter()
                .zip(values)
                .find(|(e, _)| e.name == *name)
                .map_or(f64::NAN, |(_, v)| *v),
        }
    }

    fn name(&self) -> &str {
        match self {
            EnvironmentFitness::Mean => "mean",
            EnvironmentFitness::Min => "min",
            EnvironmentFitness::Only(name) => name,
        }
    }
}

impl Serialize for EnvironmentFitness {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(self.name())
    }
}

impl<'de> Deserialize<'de> for EnvironmentFitness {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        Ok(match String::deserialize(d)?.as_str() {
            "mean" => EnvironmentFitness::Mean,
            "min" => EnvironmentFitness::Min,
            name => EnvironmentFitness::Only(name.to_string()),
        })
    }
}

/// A list of environments that cannot be used, naming the entry and the key.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum EnvironmentsError {
    /// More entries than [`MAX_ENVIRONMENTS`].
    #[error("environments: {0} entries, at most {MAX_ENVIRONMENTS}")]
    TooMany(usize),
    /// A name that is empty or not made of letters, digits, `_` and `-` (it becomes file and column names).
    #[error(
        "environments[{index}].name = {name:?}: use letters, digits, '_' and '-' (up to 32), not 'mean' or 'min'"
    )]
    BadName {
        /// The entry.
        index: usize,
        /// Its name.
        name: String,
    },
    /// Two entries with one name.
    #[error("environments[{index}].name = {name:?}: another entry has that name")]
    Duplicate {
        /// The second entry.
        index: usize,
        /// The name.
        name: String,
    },
    /// A parameter out of range.
    #[error("environments[{index}] ({name}): {source}")]
    Setting {
        /// The entry.
        index: usize,
        /// Its name.
        name: String,
        /// The parameter.
        source: crate::SettingsError,
    },
    /// `environment_fitness` names no entry.
    #[error("environment_fitness = {0:?}: not mean, min or the name of an entry of environments")]
    UnknownFitness(String),
    /// `environment_fitness` without a list.
    #[error("environment_fitness is set but there is no environments list")]
    FitnessWithoutList,
    /// A list beside a `[sim.environment]` that is not the default.
    #[error("environments and [sim.environment] are both set: give each ground in the list")]
    BesideSingle,
}

/// Checks a list and its fitness rule beside the single environment of `[sim]`: names unique and usable,
/// every parameter in range, and no ground given twice.
pub fn validate(
    list: &[NamedEnvironment],
    fitness: &EnvironmentFitness,
    single: &Environment,
) -> Result<(), EnvironmentsError> {
    if !list.is_empty() && !single.is_default() {
        return Err(EnvironmentsError::BesideSingle);
    }
    if list.len() > MAX_ENVIRONMENTS {
        return Err(EnvironmentsError::TooMany(list.len()));
    }
    for (index, e) in list.iter().enumerate() {
        let name = e.name.clone();
        if !usable_name(&e.name) {
            return Err(EnvironmentsError::BadName { index, name });
        }
        if list[..index].iter().any(|o| o.name == e.name) {
            return Err(EnvironmentsError::Duplicate { index, name });
        }
        e.environment
            .validate()
            .map_err(|source| EnvironmentsError::Setting {
                index,
                name,
                source,
            })?;
    }
    match fitness {
        _ if list.is_empty() && !fitness.is_default() => Err(EnvironmentsError::FitnessWithoutList),
        EnvironmentFitness::Only(name) if !list.iter().any(|e| e.name == *name) => {
            Err(EnvironmentsError::UnknownFitness(name.clone()))
        }
        _ => Ok(()),
    }
}

fn usable_name(name: &str) -> bool {
    (1..=32).contains(&name.len())
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
        && name != "mean"
        && name != "min"
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Ground;

    fn flat() -> Environment {
        Environment::default()
    }

    fn list(text: &str) -> Result<Vec<NamedEnvironment>, String> {
        serde_json::from_str(text).map_err(|e| e.to_string())
    }

    #[test]
    fn entries_read_their_name_and_ground_and_round_trip() {
        let l = list(r#"[{"name": "flat"}, {"name": "hill", "kind": "slope", "angle": 10.0}]"#)
            .unwrap();
        assert_eq!(l[0].environment, Environment::default());
        assert_eq!(
            l[1].environment.ground,
            Ground::Slope {
                angle: 10.0,
                direction: 0.0
            }
        );
        let text = serde_json::to_string(&l).unwrap();
        assert_eq!(list(&text).unwrap(), l, "{text}");
        assert!(validate(&l, &EnvironmentFitness::Only("hill".into()), &flat()).is_ok());
    }

    #[test]
    fn the_fitness_rules_combine_the_environments_values() {
        let l = list(r#"[{"name": "a"}, {"name": "b"}, {"name": "c"}]"#).unwrap();
        let v = [3.0, 1.0, 2.0];
        assert_eq!(EnvironmentFitness::Mean.of(&l, &v), 2.0);
        assert_eq!(EnvironmentFitness::Min.of(&l, &v), 1.0);
        assert_eq!(EnvironmentFitness::Only("c".into()).of(&l, &v), 2.0);
        for rule in ["mean", "min", "b"] {
            let parsed: EnvironmentFitness = serde_json::from_str(&format!("{rule:?}")).unwrap();
            assert_eq!(serde_json::to_string(&parsed).unwrap(), format!("{rule:?}"));
        }
    }

    #[test]
    fn bad_lists_are_errors_that_name_the_entry_and_key() {
        let e = list(r#"[{"kind": "flat"}]"#).unwrap_err();
        assert!(e.contains("every entry needs a name"), "{e}");
        let e = serde_json::from_str::<Environment>(r#"{"name": "x"}"#).unwrap_err();
        assert!(e.to_string().contains("environment.name"), "{e}");
        let mean = EnvironmentFitness::Mean;
        let twice = list(r#"[{"name": "a"}, {"name": "a"}]"#).unwrap();
        assert!(matches!(
            validate(&twice, &mean, &flat()),
            Err(EnvironmentsError::Duplicate { index: 1, .. })
        ));
        let spaced = list(r#"[{"name": "a b"}]"#).unwrap();
        assert!(matches!(
            validate(&spaced, &mean, &flat()),
            Err(EnvironmentsError::BadName { index: 0, .. })
        ));
        let steep =
            list(r#"[{"name": "a"}, {"name": "s", "kind": "slope", "angle": 60.0}]"#).unwrap();
        let e = validate(&steep, &mean, &flat()).unwrap_err().to_string();
        assert!(e.starts_with("environments[1] (s): "), "{e}");
        assert!(e.contains("environment.angle = 60"), "{e}");
        let e = validate(&twice[..1], &EnvironmentFitness::Only("z".into()), &flat()).unwrap_err();
        assert_eq!(e, EnvironmentsError::UnknownFitness("z".into()));
        let e = validate(&[], &EnvironmentFitness::Min, &flat()).unwrap_err();
        assert_eq!(e, EnvironmentsError::FitnessWithoutList);
        let icy = Environment {
            friction: 0.1,
            ..flat()
        };
        let e = validate(&twice[..1], &mean, &icy).unwrap_err();
        assert_eq!(e, EnvironmentsError::BesideSingle);
    }
}
