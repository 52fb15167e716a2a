//! What an experiment config says about turning a genotype into traits: the encoding with its parameters (how
//! genotypes decode) and the `[sim]` section (how robots are simulated).
//!
//! The one reader of those parts of a config: the master validates its configs through it, and the worker
//! (`worker eval --config`) and analysis (genome files with a config, stored individuals) read config files
//! and stored config texts with it, ignoring every other key.

use crate::{Settings, SettingsError};
use evaluation::environments::{self, EnvironmentFitness, EnvironmentsError, NamedEnvironment};
use robot::encoding::ExperimentEncoding;
use robot::{DecodeSettings, EncodingKind, EncodingParams, ParamsError};
use thiserror::Error;

/// The encoding, its parameters and the simulation settings of one experiment.
#[derive(Debug, Clone, PartialEq)]
pub struct EvaluationConfig {
    /// The genetic encoding.
    pub encoding: EncodingKind,
    /// The sections of every encoding (the one in use decides how genotypes decode).
    pub params: EncodingParams,
    /// How every robot is simulated.
    pub sim: Settings,
    /// The environments each robot is evaluated in, when more than `[sim]`'s one (top-level
    /// `environments`).
    pub environments: Vec<NamedEnvironment>,
    /// How the fitness is made from the environments' (top-level `environment_fitness`).
    pub environment_fitness: EnvironmentFitness,
}

/// Why a config's encoding or `[sim]` part cannot be used; each names the key at fault.
#[derive(Debug, Error, Clone, PartialEq)]
pub enum ConfigError {
    /// The text is not TOML, or a section has the wrong shape.
    #[error("not an experiment config: {0}")]
    Parse(String),
    /// An encoding parameter out of range.
    #[error(transparent)]
    Params(#[from] ParamsError),
    /// A simulation setting out of range (the message names it as the config does: `sim.duration`).
    #[error("sim.{} = {}: {}", .0.name, .0.value, .0.expected)]
    Sim(SettingsError),
    /// A list of environments that cannot be used.
    #[error(transparent)]
    Environments(#[from] EnvironmentsError),
}

// Not `#[from]`, which would make the setting's own message a source and say it twice.
impl From<SettingsError> for ConfigError {
    fn from(e: SettingsError) -> Self {
        ConfigError::Sim(e)
    }
}

/// The `[sim]` section and the list of environments (other keys are ignored).
#[derive(serde::Deserialize)]
struct SimSection {
    #[serde(default)]
    sim: Settings,
    #[serde(default)]
    environments: Vec<NamedEnvironment>,
    #[serde(default)]
    environment_fitness: EnvironmentFitness,
}

impl EvaluationConfig {
    /// Reads and validates the encoding and `[sim]` parts of a config's TOML text.
    pub fn parse(text: &str) -> Result<EvaluationConfig, ConfigError> {
        let bad = |e: toml::de::Error| ConfigError::Parse(e.to_string().trim_end().to_string());
        let encoding: ExperimentEncoding = toml::from_str(text).map_err(bad)?;
        let section: SimSection = toml::from_str(text).map_err(bad)?;
        let config = EvaluationConfig {
            encoding: encoding.encoding,
            params: encoding.params,
            sim: section.sim,
            environments: section.environments,
            environment_fitness: section.environment_fitness,
        };
        config.validate()?;
        Ok(config)
    }

    /// Checks every encoding parameter and simulation setting.
    pub fn validate(&self) -> Result<(), ConfigError> {
        self.sim.validate()?;
        environments::validate(
            &self.environments,
            &self.environment_fitness,
            &self.sim.environment,
        )?;
        self.params.validate()?;
        Ok(())
    }

    /// The settings of each evaluation of one robot: one per environment of the list, in its order, or
    /// `[sim]`'s alone.
    pub fn evaluation_settings(&self) -> Vec<Settings> {
        if self.environments.is_empty() {
            return vec![self.sim.clone()];
        }
        self.environments
            .iter()
            .map(|e| Settings {
                environment: e.environment,
                ..self.sim.clone()
            })
            .collect()
    }

    /// How this experiment's genotypes decode.
    pub fn decode_settings(&self) -> DecodeSettings {
        self.encoding.build(&self.params).decode_settings()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    const TREE: &str = "name = \"t\"\nencoding = \"tree\"\nseed = 3\ndatabase = \"t.sqlite\"\n";

    #[test]
    fn reads_the_encoding_and_sim_parts_and_ignores_the_rest() {
        let c = EvaluationConfig::parse(&format!(
            "{TREE}[sim]\nduration = 5.0\ncontrol_rate = 30.0\n[dispatch]\nlocal_workers = 2\n[tree]\nmax_modules = 12\n"
        ))
        .unwrap();
        assert_eq!(c.encoding, EncodingKind::Tree);
        assert_eq!((c.sim.duration, c.sim.control_rate), (5.0, 30.0));
        assert_eq!(c.decode_settings().max_modules, 12);
        let d = EvaluationConfig::parse(TREE).unwrap();
        assert_eq!(d.sim, Settings::default());
        assert_eq!(d.evaluation_settings(), [Settings::default()]);
    }

    #[test]
    fn a_list_of_environments_gives_one_evaluation_in_each() {
        let c = EvaluationConfig::parse(&format!(
            "environment_fitness = \"min\"\n{TREE}[sim]\nduration = 5.0\n\
             [[environments]]\nname = \"flat\"\n\
             [[environments]]\nname = \"hill\"\nkind = \"slope\"\nangle = 10.0\n"
        ))
        .unwrap();
        assert_eq!(c.environment_fitness, EnvironmentFitness::Min);
        let settings = c.evaluation_settings();
        assert_eq!(settings.len(), 2);
        assert!(settings.iter().all(|s| s.duration == 5.0));
        assert_eq!(settings[0].environment, c.environments[0].environment);
        assert_eq!(settings[1].environment, c.environments[1].environment);
        let e = EvaluationConfig::parse(&format!(
            "{TREE}[sim.environment]\nfriction = 0.5\n[[environments]]\nname = \"flat\"\n"
        ))
        .unwrap_err();
        assert!(e.to_string().contains("both set"), "{e}");
    }

    #[test]
    fn errors_name_the_key() {
        let e = EvaluationConfig::parse(&format!("{TREE}[sim]\ntimestep = -1.0\n")).unwrap_err();
        assert!(e.to_string().starts_with("sim.timestep = -1"), "{e}");
        let e =
            EvaluationConfig::parse(&format!("{TREE}[tree]\np_add_module = 2.0\n")).unwrap_err();
        assert!(e.to_string().contains("tree.p_add_module"), "{e}");
        let e = EvaluationConfig::parse("encoding = \"wings\"\n").unwrap_err();
        assert!(
            matches!(e, ConfigError::Parse(_)) && e.to_string().contains("wings"),
            "{e}"
        );
        assert!(matches!(
            EvaluationConfig::parse("not = [toml"),
            Err(ConfigError::Parse(_))
        ));
    }
}
