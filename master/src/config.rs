//! The experiment config (TOML): what to evolve, how, and where to store it. Unknown keys are errors.

use anyhow::{Context, bail};
use robot::{LSystemParams, TreeParams};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Which genetic encoding an experiment evolves.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Encoding {
    /// The direct tree encoding.
    Tree,
    /// The indirect encoding: L-system body grammar and HyperNEAT CPPN brain.
    LSystem,
}

impl Encoding {
    /// The name stored in the database.
    pub fn name(self) -> &'static str {
        match self {
            Encoding::Tree => "tree",
            Encoding::LSystem => "lsystem",
        }
    }
}

/// One experiment: the evolutionary setup, the encoding's variation parameters and the simulation settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Name of the experiment, stored with every run.
    pub name: String,
    /// The genetic encoding.
    pub encoding: Encoding,
    /// Seed of the first run; further runs derive theirs from it.
    pub seed: u64,
    /// Individuals per generation.
    #[serde(default = "defaults::population_size")]
    pub population_size: u32,
    /// Generations, generation 0 included.
    #[serde(default = "defaults::generations")]
    pub generations: u32,
    /// Individuals per parent-selection tournament.
    #[serde(default = "defaults::tournament_size")]
    pub tournament_size: u32,
    /// The trait selection maximises (a trait name; the paper's `speed` by default), stored with every run.
    // Left out of the stored config JSON when it is speed, so configs from before it was a setting still match
    // their databases on resume.
    #[serde(default, skip_serializing_if = "is_speed")]
    pub fitness: sim::FitnessTrait,
    /// Independent runs of this config stored in one database.
    #[serde(default = "defaults::runs")]
    pub runs: u32,
    /// SQLite database file, relative to the working directory.
    pub database: PathBuf,
    /// Variation parameters of the tree encoding.
    #[serde(default)]
    pub tree: TreeParams,
    /// Variation and decoding parameters of the L-system encoding.
    #[serde(default)]
    pub lsystem: LSystemParams,
    /// Simulation settings sent with every evaluation.
    #[serde(default)]
    pub sim: sim::Settings,
    /// Where evaluations run.
    #[serde(default)]
    pub dispatch: Dispatch,
}

/// Worker pool settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Dispatch {
    /// Remote workers, e.g. `http://10.0.0.5:50051`. When empty, local workers are started.
    pub workers: Vec<String>,
    /// Local worker processes to start when no remote worker is given; 0 means one per core.
    pub local_workers: u32,
    /// Seconds one evaluation attempt may take before it is given to another worker.
    pub deadline: f64,
    /// Attempts per evaluation before it is stored as failed.
    pub max_attempts: u32,
}

impl Default for Dispatch {
    fn default() -> Self {
        Dispatch {
            workers: Vec::new(),
            local_workers: 0,
            deadline: 300.0,
            max_attempts: 3,
        }
    }
}

fn is_speed(f: &sim::FitnessTrait) -> bool {
    *f == sim::FitnessTrait::speed()
}

mod defaults {
    pub fn population_size() -> u32 {
        100
    }
    pub fn generations() -> u32 {
        50
    }
    pub fn tournament_size() -> u32 {
        2
    }
    pub fn runs() -> u32 {
        1
    }
}

impl Config {
    /// Reads and validates a config file.
    pub fn load(path: &Path) -> anyhow::Result<(Config, String)> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read config {}", path.display()))?;
        let config =
            Config::parse(&text).with_context(|| format!("in config {}", path.display()))?;
        Ok((config, text))
    }

    /// Parses and validates config text.
    pub fn parse(text: &str) -> anyhow::Result<Config> {
        let config: Config = toml::from_str(text).map_err(|e| anyhow::anyhow!("{e}"))?;
        config.validate()?;
        Ok(config)
    }

    /// Checks every value a run depends on, naming the key at fault.
    pub fn validate(&self) -> anyhow::Result<()> {
        if self.name.trim().is_empty() {
            bail!("name: must not be empty");
        }
        if self.population_size < 2 {
            bail!(
                "population_size = {}: need at least 2 (every child has two distinct parents)",
                self.population_size
            );
        }
        if self.generations < 1 {
            bail!("generations = 0: need at least generation 0");
        }
        if self.tournament_size < 1 || self.tournament_size > self.population_size - 1 {
            bail!(
                "tournament_size = {}: must be between 1 and population_size - 1 = {} (the second parent is drawn without the first)",
                self.tournament_size,
                self.population_size - 1
            );
        }
        if self.runs < 1 {
            bail!("runs = 0: need at least one run");
        }
        self.sim
            .validate()
            .map_err(|e| anyhow::anyhow!("sim.{e}"))?;
        validate_tree(&self.tree)?;
        validate_lsystem(&self.lsystem)?;
        let d = &self.dispatch;
        if !(d.deadline.is_finite() && d.deadline > 0.0) {
            bail!(
                "dispatch.deadline = {}: must be a positive number of seconds",
                d.deadline
            );
        }
        if d.max_attempts < 1 {
            bail!("dispatch.max_attempts = 0: need at least one attempt");
        }
        for w in &d.workers {
            if !(w.starts_with("http://") || w.starts_with("https://")) {
                bail!("dispatch.workers: {w:?} is not a URL like http://host:50051");
            }
        }
        Ok(())
    }
}

fn validate_tree(p: &TreeParams) -> anyhow::Result<()> {
    let prob = |name: &str, v: f64| -> anyhow::Result<()> {
        if (0.0..=1.0).contains(&v) {
            Ok(())
        } else {
            bail!("tree.{name} = {v}: a probability must be in [0, 1]")
        }
    };
    prob("p_delete_subtree", p.p_delete_subtree)?;
    prob("p_add_module", p.p_add_module)?;
    prob("p_duplicate_subtree", p.p_duplicate_subtree)?;
    prob("p_swap_subtrees", p.p_swap_subtrees)?;
    prob("p_perturb_oscillators", p.p_perturb_oscillators)?;
    prob("p_perturb_joint", p.p_perturb_joint)?;
    if p.max_modules < 1 || p.max_modules > 1000 {
        bail!("tree.max_modules = {}: must be in [1, 1000]", p.max_modules);
    }
    if p.min_modules > p.max_modules {
        bail!(
            "tree.min_modules = {} is larger than tree.max_modules = {}",
            p.min_modules,
            p.max_modules
        );
    }
    if !(p.oscillator_sigma.is_finite() && p.oscillator_sigma >= 0.0) {
        bail!(
            "tree.oscillator_sigma = {}: must be >= 0",
            p.oscillator_sigma
        );
    }
    if !(p.random_size_mean.is_finite() && p.random_size_sd.is_finite() && p.random_size_sd >= 0.0)
    {
        bail!("tree.random_size_mean / random_size_sd must be finite, sd >= 0");
    }
    if p.slot_weights.iter().any(|w| !(w.is_finite() && *w >= 0.0))
        || p.slot_weights.iter().sum::<f64>() <= 0.0
    {
        bail!(
            "tree.slot_weights = {:?}: need non-negative weights with a positive sum",
            p.slot_weights
        );
    }
    Ok(())
}

fn validate_lsystem(p: &LSystemParams) -> anyhow::Result<()> {
    if !(0.0..=1.0).contains(&p.p_mutation) {
        bail!(
            "lsystem.p_mutation = {}: a probability must be in [0, 1]",
            p.p_mutation
        );
    }
    if !(1..=333).contains(&p.max_segments) {
        bail!(
            "lsystem.max_segments = {}: must be in [1, 333] (a rule holds at most 1000 symbols)",
            p.max_segments
        );
    }
    if p.max_modules > 1000 {
        bail!(
            "lsystem.max_modules = {}: must be in [1, 1000]",
            p.max_modules
        );
    }
    p.decode_settings()
        .validate()
        .map_err(|e| anyhow::anyhow!("lsystem.{} = {}: must be {}", e.name, e.value, e.expected))?;
    let c = &p.cppn;
    let weights = [
        ("p_add_node", c.p_add_node),
        ("p_add_link", c.p_add_link),
        ("p_remove_link", c.p_remove_link),
        ("p_perturb_weights", c.p_perturb_weights),
        ("p_change_activation", c.p_change_activation),
    ];
    for (name, w) in weights {
        if !(w.is_finite() && w >= 0.0) {
            bail!("lsystem.cppn.{name} = {w}: a roulette weight must be finite and >= 0");
        }
    }
    if weights.iter().map(|(_, w)| w).sum::<f64>() <= 0.0 {
        bail!("lsystem.cppn: the p_* roulette weights must have a positive sum");
    }
    if !(c.weight_sigma.is_finite() && c.weight_sigma >= 0.0) {
        bail!(
            "lsystem.cppn.weight_sigma = {}: must be >= 0",
            c.weight_sigma
        );
    }
    if !(c.max_weight > 0.0 && c.max_weight <= robot::cppn::MAX_WEIGHT) {
        bail!(
            "lsystem.cppn.max_weight = {}: must be in (0, 8]",
            c.max_weight
        );
    }
    if !(c.initial_weight >= 0.0 && c.initial_weight <= c.max_weight) {
        bail!(
            "lsystem.cppn.initial_weight = {}: must be in [0, max_weight]",
            c.initial_weight
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    const MINIMAL: &str = "name = \"t\"\nencoding = \"tree\"\nseed = 3\ndatabase = \"t.sqlite\"\n";

    #[test]
    fn defaults_are_the_papers() {
        let c = Config::parse(MINIMAL).unwrap();
        assert_eq!(
            (c.population_size, c.generations, c.tournament_size),
            (100, 50, 2)
        );
        assert_eq!(c.sim.duration, 30.0);
        assert_eq!(c.tree, TreeParams::default());
        let l = Config::parse(&MINIMAL.replace("\"tree\"", "\"lsystem\"")).unwrap();
        assert_eq!(l.encoding, Encoding::LSystem);
        assert_eq!(l.encoding.name(), "lsystem");
        assert_eq!(l.lsystem, LSystemParams::default());
        assert_eq!((l.lsystem.p_mutation, l.lsystem.max_segments), (0.59, 3));
        assert_eq!(
            (l.lsystem.neighbour_distance, l.lsystem.weight_scale),
            (2, 3.0)
        );
    }

    #[test]
    fn the_lsystem_experiments_parse_with_the_papers_values() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments");
        let (paper, _) = Config::load(&dir.join("paper-lsystem.toml")).unwrap();
        assert_eq!(paper.encoding, Encoding::LSystem);
        assert_eq!(paper.lsystem, LSystemParams::default());
        assert_eq!((paper.population_size, paper.generations), (100, 50));
        let (quick, _) = Config::load(&dir.join("quick-lsystem.toml")).unwrap();
        assert_eq!(quick.encoding, Encoding::LSystem);
    }

    fn error(extra: &str) -> String {
        format!(
            "{:#}",
            Config::parse(&format!("{MINIMAL}{extra}")).unwrap_err()
        )
    }

    #[test]
    fn bad_values_name_their_key() {
        assert!(error("colour = 1\n").contains("colour"));
        assert!(error("population_size = \"many\"\n").contains("population_size"));
        assert!(error("population_size = 0\n").contains("population_size"));
        assert!(error("population_size = 4\ntournament_size = 5\n").contains("tournament_size"));
        assert!(
            error("[sim]\nduration = 0.0\n").contains("sim.")
                && error("[sim]\nduration = 0.0\n").contains("duration")
        );
        assert!(error("[tree]\nwings = 2\n").contains("wings"));
        assert!(error("[tree]\np_add_module = 2.0\n").contains("tree.p_add_module"));
        assert!(error("[dispatch]\nworkers = [\"localhost:1\"]\n").contains("dispatch.workers"));
        assert!(error("[lsystem]\nwings = 2\n").contains("wings"));
        assert!(error("[lsystem]\np_mutation = 1.5\n").contains("lsystem.p_mutation"));
        assert!(
            error("[lsystem]\nneighbour_distance = 0\n").contains("lsystem.neighbour_distance")
        );
        assert!(error("[lsystem]\nweight_scale = -1.0\n").contains("lsystem.weight_scale"));
        assert!(error("[lsystem.cppn]\np_add_link = -0.1\n").contains("lsystem.cppn.p_add_link"));
        assert!(error("[lsystem.cppn]\nmax_weight = 9.0\n").contains("lsystem.cppn.max_weight"));
        let dna = MINIMAL.replace("\"tree\"", "\"dna\"");
        let e = format!("{:#}", Config::parse(&dna).unwrap_err());
        assert!(e.contains("dna") && e.contains("tree"), "{e}");
    }
}
