//! The experiment config (TOML): what to evolve, how, and where to store it. Unknown keys are errors.

use crate::dispatch::Target;
use anyhow::{Context, bail};
use robot::{EncodingKind, EncodingParams, HybridParams, LSystemParams, TreeParams};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// One experiment: the evolutionary setup, the encoding's variation parameters and the simulation settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Config {
    /// Name of the experiment, stored with every run.
    pub name: String,
    /// The genetic encoding.
    pub encoding: EncodingKind,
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
    /// Variation and decoding parameters of the hybrid encoding. Optional so that configs of the other
    /// encodings serialise (and are stored) exactly as they were before the hybrid existed;
    /// [`Config::encoding_params`] fills in its defaults.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub hybrid: Option<HybridParams>,
    /// How the fitness is made from the environments' when there is a list (the mean by default).
    // New keys are left out of the stored config at their defaults, so stored config texts stay as they were.
    #[serde(default, skip_serializing_if = "sim::EnvironmentFitness::is_default")]
    pub environment_fitness: sim::EnvironmentFitness,
    /// Simulation settings sent with every evaluation.
    #[serde(default)]
    pub sim: sim::Settings,
    /// The environments every individual is evaluated in, each under its name; none: `[sim]`'s one.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub environments: Vec<sim::NamedEnvironment>,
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
    /// Seconds one evaluation attempt may take before it is given to another worker, whatever else: the
    /// hard bound. A hung worker is found sooner, by `unresponsive_after`.
    pub deadline: f64,
    /// Attempts per evaluation before it is stored as failed.
    pub max_attempts: u32,
    /// Seconds between resolutions of the `dns:///` names among the workers.
    // New keys are left out of the serialised config at their defaults, so stored config texts stay as
    // they were.
    #[serde(skip_serializing_if = "is_default_resolve_every")]
    pub resolve_every: f64,
    /// Seconds a worker with evaluations in flight may leave its Info probe (sent every second)
    /// unanswered before it is set aside and its evaluations go to other workers too.
    #[serde(skip_serializing_if = "is_default_unresponsive_after")]
    pub unresponsive_after: f64,
    /// The CA (PEM) that signed the workers' certificates: https:// workers, and dns:/// workers over TLS.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub ca: Option<PathBuf>,
    /// A client certificate (PEM) to show the workers (mutual TLS); needs `client_key` and `ca`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub client_cert: Option<PathBuf>,
    /// The private key (PEM) of `client_cert`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub client_key: Option<PathBuf>,
    /// The name the workers' certificates carry, when it is not the host of their URL or DNS name.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub tls_domain: Option<String>,
    /// A file holding the shared token sent to every worker (else the `HEREDITY_TOKEN` variable, if set).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub token_file: Option<PathBuf>,
}

/// The default of `dispatch.resolve_every`, in seconds.
pub const DEFAULT_RESOLVE_EVERY: f64 = 5.0;
/// The shortest interval between resolutions of a name (s).
pub const MIN_RESOLVE_EVERY: f64 = 0.05;
/// The longest interval between resolutions of a name (s): an hour.
pub const MAX_RESOLVE_EVERY: f64 = 3600.0;

fn is_default_resolve_every(v: &f64) -> bool {
    *v == DEFAULT_RESOLVE_EVERY
}

/// The default of `dispatch.unresponsive_after`, in seconds: over twenty times the longest Info round trip
/// measured from busy workers on a loaded machine (docs/remote.md, "A worker that stops answering").
pub const DEFAULT_UNRESPONSIVE_AFTER: f64 = 2.0;
/// The shortest `dispatch.unresponsive_after` (s).
pub const MIN_UNRESPONSIVE_AFTER: f64 = 0.1;
/// The longest `dispatch.unresponsive_after` (s): an hour.
pub const MAX_UNRESPONSIVE_AFTER: f64 = 3600.0;

fn is_default_unresponsive_after(v: &f64) -> bool {
    *v == DEFAULT_UNRESPONSIVE_AFTER
}

impl Default for Dispatch {
    fn default() -> Self {
        Dispatch {
            workers: Vec::new(),
            local_workers: 0,
            deadline: 300.0,
            max_attempts: 3,
            resolve_every: DEFAULT_RESOLVE_EVERY,
            unresponsive_after: DEFAULT_UNRESPONSIVE_AFTER,
            ca: None,
            client_cert: None,
            client_key: None,
            tls_domain: None,
            token_file: None,
        }
    }
}

fn is_speed(f: &sim::FitnessTrait) -> bool {
    *f == sim::FitnessTrait::speed()
}

/// The most runs one database (or one study arm) may hold.
pub const MAX_RUNS: u32 = 10_000;
/// The largest population: a thousand times the paper's, and a generation still fits in memory.
pub const MAX_POPULATION: u32 = 100_000;
/// The most generations a run may have.
pub const MAX_GENERATIONS: u32 = 100_000;
/// The longest deadline of one evaluation attempt (s): a day.
pub const MAX_DEADLINE: f64 = 86_400.0;
/// The most attempts per evaluation.
pub const MAX_ATTEMPTS: u32 = 100;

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
    /// The sections of every encoding, the hybrid's with its defaults if the config has none.
    pub fn encoding_params(&self) -> EncodingParams {
        EncodingParams {
            tree: self.tree.clone(),
            lsystem: self.lsystem.clone(),
            hybrid: self.hybrid.clone().unwrap_or_default(),
        }
    }

    /// What this config says about decoding and simulating robots, as workers and analysis read it.
    pub fn evaluation(&self) -> sim::EvaluationConfig {
        sim::EvaluationConfig {
            encoding: self.encoding,
            params: self.encoding_params(),
            sim: self.sim.clone(),
            environments: self.environments.clone(),
            environment_fitness: self.environment_fitness.clone(),
        }
    }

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
        let mut config: Config = toml::from_str(text).map_err(|e| anyhow::anyhow!("{e}"))?;
        // A hybrid run stores the section it runs with even when the file leaves it to the defaults.
        if config.encoding == EncodingKind::Hybrid {
            config.hybrid.get_or_insert_default();
        }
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
        if self.population_size > MAX_POPULATION {
            bail!(
                "population_size = {}: must be at most {MAX_POPULATION}",
                self.population_size
            );
        }
        if !(1..=MAX_GENERATIONS).contains(&self.generations) {
            bail!(
                "generations = {}: must be in [1, {MAX_GENERATIONS}] (generation 0 included)",
                self.generations
            );
        }
        if self.tournament_size < 1 || self.tournament_size > self.population_size - 1 {
            bail!(
                "tournament_size = {}: must be between 1 and population_size - 1 = {} (the second parent is drawn without the first)",
                self.tournament_size,
                self.population_size - 1
            );
        }
        if !(1..=MAX_RUNS).contains(&self.runs) {
            bail!("runs = {}: must be in [1, {MAX_RUNS}]", self.runs);
        }
        self.evaluation().validate()?;
        let d = &self.dispatch;
        if !(d.deadline > 0.0 && d.deadline <= MAX_DEADLINE) {
            bail!(
                "dispatch.deadline = {}: must be a number of seconds in (0, {MAX_DEADLINE}]",
                d.deadline
            );
        }
        if !(1..=MAX_ATTEMPTS).contains(&d.max_attempts) {
            bail!(
                "dispatch.max_attempts = {}: must be in [1, {MAX_ATTEMPTS}]",
                d.max_attempts
            );
        }
        if !(MIN_RESOLVE_EVERY..=MAX_RESOLVE_EVERY).contains(&d.resolve_every) {
            bail!(
                "dispatch.resolve_every = {}: must be a number of seconds in [{MIN_RESOLVE_EVERY}, {MAX_RESOLVE_EVERY}]",
                d.resolve_every
            );
        }
        if !(MIN_UNRESPONSIVE_AFTER..=MAX_UNRESPONSIVE_AFTER).contains(&d.unresponsive_after) {
            bail!(
                "dispatch.unresponsive_after = {}: must be a number of seconds in [{MIN_UNRESPONSIVE_AFTER}, {MAX_UNRESPONSIVE_AFTER}]",
                d.unresponsive_after
            );
        }
        for w in &d.workers {
            let target = Target::parse(w).map_err(|e| anyhow::anyhow!("dispatch.workers: {e}"))?;
            if let Target::Url(u) = &target {
                if u.starts_with("https://") && d.ca.is_none() {
                    bail!(
                        "dispatch.workers: {u} uses TLS: give the CA that signed its certificate (dispatch.ca or --ca)"
                    );
                }
                if u.starts_with("http://") && d.ca.is_some() {
                    bail!(
                        "dispatch.workers: {u} is plaintext but a CA is given: write https:// (or drop the CA)"
                    );
                }
            }
        }
        if d.client_cert.is_some() != d.client_key.is_some() {
            bail!(
                "dispatch.client_cert and dispatch.client_key go together (--client-cert, --client-key)"
            );
        }
        if d.client_cert.is_some() && d.ca.is_none() {
            bail!("dispatch.client_cert: a client certificate needs TLS: give dispatch.ca (--ca)");
        }
        if d.tls_domain.as_deref().is_some_and(|t| t.trim().is_empty()) {
            bail!("dispatch.tls_domain: must not be empty");
        }
        Ok(())
    }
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
        assert_eq!(l.encoding, EncodingKind::LSystem);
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
        assert_eq!(paper.encoding, EncodingKind::LSystem);
        assert_eq!(paper.lsystem, LSystemParams::default());
        assert_eq!((paper.population_size, paper.generations), (100, 50));
        let (quick, _) = Config::load(&dir.join("quick-lsystem.toml")).unwrap();
        assert_eq!(quick.encoding, EncodingKind::LSystem);
    }

    #[test]
    fn the_hybrid_experiment_parses_and_only_it_stores_a_hybrid_section() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments");
        let (quick, _) = Config::load(&dir.join("quick-hybrid.toml")).unwrap();
        assert_eq!(quick.encoding, EncodingKind::Hybrid);
        assert_eq!(quick.hybrid, Some(HybridParams::default()));
        let tree = Config::parse(MINIMAL).unwrap();
        assert!(!serde_json::to_string(&tree).unwrap().contains("hybrid"));
        let h = Config::parse(&format!(
            "{}[hybrid]\nweight_scale = 2.0\n[hybrid.body]\nmax_modules = 20\n[hybrid.cppn]\np_add_node = 0.5\n",
            MINIMAL.replace("\"tree\"", "\"hybrid\"")
        ))
        .unwrap();
        let p = h.encoding_params().hybrid;
        assert_eq!(
            (p.weight_scale, p.body.max_modules, p.cppn.p_add_node),
            (2.0, 20, 0.5)
        );
    }

    #[test]
    fn the_paper_profiles_are_the_defaults() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments");
        let (tree, _) = Config::load(&dir.join("paper-tree.toml")).unwrap();
        assert_eq!(tree.tree, TreeParams::default());
        assert_eq!(tree.sim, sim::Settings::default());
        let (hybrid, _) = Config::load(&dir.join("paper-hybrid.toml")).unwrap();
        assert_eq!(hybrid.encoding, EncodingKind::Hybrid);
        assert_eq!(hybrid.hybrid, Some(HybridParams::default()));
        assert_eq!(hybrid.sim, sim::Settings::default());
        assert_eq!((hybrid.population_size, hybrid.generations), (100, 50));
    }

    #[test]
    fn the_revolve_profiles_parse_with_the_original_codes_choices() {
        use robot::cppn::{InitialWeights, WeightPerturbation};
        use robot::{NeighbourRule, WeightMapping};
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments");
        let original_sim = |s: &sim::Settings| {
            assert_eq!(s.servo_speed_limit, 1.0);
            assert_eq!(
                (s.duration, s.control_rate, s.sample_rate),
                (30.0, 8.0, 5.0)
            );
        };
        let (tree, _) = Config::load(&dir.join("paper-tree-revolve.toml")).unwrap();
        assert_eq!(tree.encoding, EncodingKind::Tree);
        assert!(tree.tree.allow_joint_on_joint);
        assert_eq!(tree.tree.random_size_mean, 11.0);
        assert!(tree.encoding_params().validate().is_ok());
        let d = EncodingKind::Tree
            .build(&tree.encoding_params())
            .decode_settings();
        assert!(d.allow_joint_on_joint);
        original_sim(&tree.sim);

        let (l, _) = Config::load(&dir.join("paper-lsystem-revolve.toml")).unwrap();
        assert_eq!(l.encoding, EncodingKind::LSystem);
        assert_eq!(l.lsystem.neighbour_rule, NeighbourRule::RevolvePlanar);
        assert_eq!(l.lsystem.weight_mapping, WeightMapping::RevolveAffine);
        assert_eq!(l.lsystem.cppn.initial_weights, InitialWeights::Zero);
        assert_eq!(
            l.lsystem.cppn.weight_perturbation,
            WeightPerturbation::MultiNeat
        );
        assert_eq!(l.sim.cpg_output, sim::CpgOutput::FourTanhPositionMotor);
        original_sim(&l.sim);
        let d = EncodingKind::LSystem
            .build(&l.encoding_params())
            .decode_settings();
        assert_eq!(
            (d.neighbour_rule, d.weight_mapping),
            (NeighbourRule::RevolvePlanar, WeightMapping::RevolveAffine)
        );

        let (h, _) = Config::load(&dir.join("paper-hybrid-revolve.toml")).unwrap();
        let p = h.encoding_params().hybrid;
        assert!(p.body.allow_joint_on_joint);
        assert_eq!(p.neighbour_rule, NeighbourRule::Manhattan);
        assert_eq!(p.weight_mapping, WeightMapping::RevolveAffine);
        assert_eq!(p.cppn.initial_weights, InitialWeights::Zero);
        assert_eq!(p.cppn.weight_perturbation, WeightPerturbation::MultiNeat);
        assert_eq!(h.sim.cpg_output, sim::CpgOutput::FourTanhPositionMotor);
        original_sim(&h.sim);
        let d = EncodingKind::Hybrid
            .build(&h.encoding_params())
            .decode_settings();
        assert!(d.allow_joint_on_joint);
    }

    #[test]
    fn configs_without_the_new_keys_store_the_json_they_always_stored() {
        // The stored config of a default tree and L-system run, as written before the fidelity settings.
        let tree = serde_json::to_value(Config::parse(MINIMAL).unwrap()).unwrap();
        let keys = |v: &serde_json::Value, section: &str| -> Vec<String> {
            v[section].as_object().unwrap().keys().cloned().collect()
        };
        let tree_keys = keys(&tree, "tree");
        assert!(!tree_keys.contains(&"allow_joint_on_joint".to_string()));
        assert_eq!(tree_keys.len(), 13, "{tree_keys:?}");
        assert_eq!(
            keys(&tree, "sim"),
            [
                "control_rate",
                "duration",
                "record_trajectory",
                "sample_rate",
                "timestep"
            ]
        );
        let l = Config::parse(&MINIMAL.replace("\"tree\"", "\"lsystem\"")).unwrap();
        let l = serde_json::to_value(l).unwrap();
        assert_eq!(keys(&l, "lsystem").len(), 6);
        assert_eq!(l["lsystem"]["cppn"].as_object().unwrap().len(), 8);
        // Setting a new key to its default stores the same JSON.
        let explicit = Config::parse(&format!(
            "{MINIMAL}[tree]\nallow_joint_on_joint = false\n[sim]\ncpg_output = \"clamp\"\nservo_speed_limit = 5.24\n[lsystem]\nneighbour_rule = \"manhattan\"\n[lsystem.cppn]\ninitial_weights = \"uniform\"\n"
        ))
        .unwrap();
        assert_eq!(serde_json::to_value(explicit).unwrap(), tree);
    }

    #[test]
    fn the_remote_dispatch_keys_parse_and_leave_the_stored_text_alone_at_their_defaults() {
        let c = Config::parse(&format!(
            "{MINIMAL}[dispatch]\nworkers = [\"dns:///workers.lab:50051\", \"https://h:1\"]\nresolve_every = 0.5\n\
             ca = \"ca.pem\"\nclient_cert = \"c.pem\"\nclient_key = \"k.pem\"\ntls_domain = \"w.lab\"\n\
             token_file = \"token\"\nunresponsive_after = 5.0\n"
        ))
        .unwrap();
        assert_eq!(c.dispatch.resolve_every, 0.5);
        assert_eq!(c.dispatch.unresponsive_after, 5.0);
        assert_eq!(c.dispatch.ca, Some(PathBuf::from("ca.pem")));
        assert_eq!(c.dispatch.tls_domain.as_deref(), Some("w.lab"));
        let plain = toml::to_string(&Config::parse(MINIMAL).unwrap().dispatch).unwrap();
        assert_eq!(
            plain,
            "workers = []\nlocal_workers = 0\ndeadline = 300.0\nmax_attempts = 3\n"
        );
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
        assert!(error("population_size = 20000000\n").contains("at most 100000"));
        assert!(error("generations = 4294967295\n").contains("generations"));
        assert!(error("runs = 20000\n").contains("runs = 20000"));
        assert!(error("[dispatch]\ndeadline = 1e300\n").contains("dispatch.deadline"));
        assert!(error("[dispatch]\ndeadline = nan\n").contains("dispatch.deadline"));
        assert!(error("[dispatch]\nmax_attempts = 1000\n").contains("dispatch.max_attempts"));
        assert_eq!(
            error("[sim]\nduration = nan\n"),
            "sim.duration = NaN: 0 < duration <= 600 s"
        );
        assert!(error("population_size = 4\ntournament_size = 5\n").contains("tournament_size"));
        assert!(
            error("[sim]\nduration = 0.0\n").contains("sim.")
                && error("[sim]\nduration = 0.0\n").contains("duration")
        );
        assert!(error("[tree]\nwings = 2\n").contains("wings"));
        assert!(error("[tree]\np_add_module = 2.0\n").contains("tree.p_add_module"));
        assert!(error("[dispatch]\nworkers = [\"localhost:1\"]\n").contains("dispatch.workers"));
        assert!(error("[dispatch]\nworkers = [\"dns:///w\"]\n").contains("port is missing"));
        assert!(error("[dispatch]\nworkers = [\"https://w:1\"]\n").contains("dispatch.ca"));
        assert!(
            error("[dispatch]\nworkers = [\"http://w:1\"]\nca = \"ca.pem\"\n")
                .contains("plaintext")
        );
        assert!(error("[dispatch]\nresolve_every = 0.0\n").contains("dispatch.resolve_every"));
        assert!(error("[dispatch]\nresolve_every = 1e9\n").contains("dispatch.resolve_every"));
        assert!(
            error("[dispatch]\nunresponsive_after = 0.0\n").contains("dispatch.unresponsive_after")
        );
        assert!(
            error("[dispatch]\nunresponsive_after = nan\n").contains("dispatch.unresponsive_after")
        );
        assert!(error("[dispatch]\nclient_cert = \"c.pem\"\n").contains("client_key"));
        assert!(
            error("[dispatch]\nclient_cert = \"c.pem\"\nclient_key = \"k.pem\"\n")
                .contains("dispatch.ca")
        );
        assert!(error("[dispatch]\ntls_domain = \" \"\n").contains("tls_domain"));
        assert!(error("[lsystem]\nwings = 2\n").contains("wings"));
        assert!(error("[lsystem]\np_mutation = 1.5\n").contains("lsystem.p_mutation"));
        assert!(
            error("[lsystem]\nneighbour_distance = 0\n").contains("lsystem.neighbour_distance")
        );
        assert!(error("[lsystem]\nweight_scale = -1.0\n").contains("lsystem.weight_scale"));
        assert!(error("[lsystem.cppn]\np_add_link = -0.1\n").contains("lsystem.cppn.p_add_link"));
        assert!(error("[lsystem.cppn]\nmax_weight = 9.0\n").contains("lsystem.cppn.max_weight"));
        assert!(error("[hybrid.body]\np_add_module = 2.0\n").contains("hybrid.body.p_add_module"));
        assert!(error("[hybrid.cppn]\nmax_weight = 9.0\n").contains("hybrid.cppn.max_weight"));
        assert!(error("[hybrid]\nneighbour_distance = 0\n").contains("hybrid.neighbour_distance"));
        assert!(error("[hybrid]\nwings = 2\n").contains("wings"));
        assert!(error("[sim]\nservo_speed_limit = 9.0\n").contains("servo_speed_limit"));
        assert!(error("[sim]\ncpg_output = \"sine\"\n").contains("cpg_output"));
        let steep = error("[sim.environment]\nkind = \"slope\"\nangle = 60.0\n");
        assert!(steep.contains("sim.environment.angle = 60"), "{steep}");
        let bumpy =
            error("[sim.environment]\nkind = \"rough\"\namplitude = -0.1\nwavelength = 1.0\n");
        assert!(bumpy.contains("sim.environment.amplitude"), "{bumpy}");
        let icy = error("[sim.environment]\nkind = \"ice\"\n");
        assert!(icy.contains("ice") && icy.contains("slope"), "{icy}");
        let misplaced = error("[sim.environment]\nkind = \"slope\"\nangle = 5.0\ndepth = 0.3\n");
        assert!(misplaced.contains("environment.depth"), "{misplaced}");
        let hill = "[[environments]]\nname = \"flat\"\n[[environments]]\nname = \"hill\"\nkind = \"slope\"\n";
        let e = error(&format!("{hill}angle = 50.0\n"));
        assert!(
            e.contains("environments[1] (hill): setting environment.angle = 50"),
            "{e}"
        );
        let e = error(&format!(
            "{hill}angle = 5.0\n[[environments]]\nname = \"flat\"\n"
        ));
        assert!(e.contains("environments[2].name = \"flat\""), "{e}");
        let e = error("[[environments]]\nkind = \"flat\"\n");
        assert!(e.contains("needs a name"), "{e}");
        let e = Config::parse(&format!(
            "environment_fitness = \"best\"\n{MINIMAL}{hill}angle = 5.0\n"
        ));
        let e = format!("{:#}", e.unwrap_err());
        assert!(e.contains("environment_fitness = \"best\""), "{e}");
        assert!(error("[lsystem]\nneighbour_rule = \"far\"\n").contains("neighbour_rule"));
        assert!(error("[tree]\nallow_joint_on_joint = 1\n").contains("allow_joint_on_joint"));
        let dna = MINIMAL.replace("\"tree\"", "\"dna\"");
        let e = format!("{:#}", Config::parse(&dna).unwrap_err());
        assert!(e.contains("dna") && e.contains("tree"), "{e}");
    }
}
