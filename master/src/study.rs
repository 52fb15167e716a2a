//! A study: several experiment configs (the arms: one per encoding, and per profile for a sensitivity study),
//! R runs each, one database per arm in an output folder, then the analysis report. Every run of every arm is
//! in flight at once over one worker pool (or at most `--concurrent-runs N`, `flight`); the databases are
//! those of the runs run one after another. Re-running a stopped study finishes only what is missing, and
//! gives the databases an uninterrupted study gives.

use crate::config::Config;
use anyhow::{Context, bail};
use serde::Deserialize;
use std::path::{Path, PathBuf};

/// The study file (TOML).
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct StudyConfig {
    /// Name of the study.
    pub name: String,
    /// Runs per arm at the paper scale.
    #[serde(default = "default_runs")]
    pub runs: u32,
    /// The experiments of the study.
    #[serde(rename = "arm")]
    pub arms: Vec<ArmConfig>,
}

fn default_runs() -> u32 {
    10
}

/// One experiment of a study.
#[derive(Debug, Clone, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArmConfig {
    /// Name of the arm: its database is `<name>.sqlite` in the output folder.
    pub name: String,
    /// Its experiment config, relative to the study file.
    pub config: PathBuf,
    /// The named set of settings it belongs to; arms of one profile are reported together, and a study with
    /// several profiles compares their first-generation heritability side by side.
    #[serde(default = "default_profile")]
    pub profile: String,
}

/// The profile of an arm that names none.
pub const DEFAULT_PROFILE: &str = "default";

fn default_profile() -> String {
    DEFAULT_PROFILE.to_string()
}

/// How big a study to run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Scale {
    /// A few minutes on a laptop, for CI: 16 robots, 2 generations, 3 runs of 2 simulated seconds.
    Smoke,
    /// The first generation at the paper's scale (100 robots, generations 0 and 1, 10 runs of 30 s): what
    /// first-generation heritability needs, in about 20 minutes on 2 cores.
    Small,
    /// Every config as written, with the study's runs: the paper's 100 robots x 50 generations x 10 runs.
    Paper,
}

impl Scale {
    /// The scale's name, stored in the effective config of every arm.
    pub fn name(self) -> &'static str {
        match self {
            Scale::Smoke => "smoke",
            Scale::Small => "small",
            Scale::Paper => "paper",
        }
    }

    /// Applies the scale to an arm's config.
    fn apply(self, config: &mut Config, study_runs: u32) {
        match self {
            Scale::Smoke => {
                config.population_size = 16;
                config.generations = 2;
                config.runs = 3;
                config.sim.duration = 2.0;
            }
            Scale::Small => {
                config.population_size = 100;
                config.generations = 2;
                config.runs = study_runs;
            }
            Scale::Paper => config.runs = study_runs,
        }
    }
}

/// An arm ready to run: its effective config (scale applied, database in the output folder) and that config
/// as the text stored with its runs.
#[derive(Debug, Clone)]
pub struct Arm {
    /// Arm name.
    pub name: String,
    /// Profile.
    pub profile: String,
    /// The effective config.
    pub config: Config,
    /// The effective config as TOML, stored with every run so that `master resume` continues it as it is.
    pub text: String,
}

impl StudyConfig {
    /// Reads a study file.
    pub fn load(path: &Path) -> anyhow::Result<StudyConfig> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read study {}", path.display()))?;
        let study: StudyConfig = toml::from_str(&text)
            .map_err(|e| anyhow::anyhow!("{e}"))
            .with_context(|| format!("in study {}", path.display()))?;
        if study.arms.is_empty() {
            bail!("study {}: no [[arm]]", path.display());
        }
        if !(1..=crate::config::MAX_RUNS).contains(&study.runs) {
            bail!(
                "study {}: runs = {} must be in [1, {}]",
                path.display(),
                study.runs,
                crate::config::MAX_RUNS
            );
        }
        for (k, a) in study.arms.iter().enumerate() {
            let ok = |s: &str| {
                !s.is_empty()
                    && s.chars()
                        .all(|c| c.is_ascii_alphanumeric() || c == '-' || c == '_')
            };
            if !ok(&a.name) || !ok(&a.profile) {
                bail!(
                    "study {}: arm {:?} (profile {:?}): names may hold only letters, digits, '-' and '_'",
                    path.display(),
                    a.name,
                    a.profile
                );
            }
            if study.arms[..k].iter().any(|b| b.name == a.name) {
                bail!("study {}: two arms are called {:?}", path.display(), a.name);
            }
        }
        Ok(study)
    }

    /// The arms to run at `scale` into `out`, only those of the given encodings when some are given.
    pub fn arms(
        &self,
        study_path: &Path,
        scale: Scale,
        encodings: &[String],
        out: &Path,
    ) -> anyhow::Result<Vec<Arm>> {
        let dir = study_path.parent().unwrap_or(Path::new(""));
        let mut arms = Vec::new();
        for a in &self.arms {
            let path = dir.join(&a.config);
            let (mut config, _) =
                Config::load(&path).with_context(|| format!("arm {:?} of the study", a.name))?;
            if !encodings.is_empty() && !encodings.iter().any(|e| e == config.encoding.name()) {
                continue;
            }
            scale.apply(&mut config, self.runs);
            config.database = out.join(format!("{}.sqlite", a.name));
            config
                .validate()
                .with_context(|| format!("arm {:?} at scale {}", a.name, scale.name()))?;
            let text = format!(
                "# Arm {:?} (profile {:?}) of study {:?} at scale {}, from {}.\n{}",
                a.name,
                a.profile,
                self.name,
                scale.name(),
                path.display(),
                toml::to_string(&config).context("cannot write the effective config")?
            );
            arms.push(Arm {
                name: a.name.clone(),
                profile: a.profile.clone(),
                config,
                text,
            });
        }
        if arms.is_empty() {
            bail!(
                "no arm of the study has one of the encodings {}",
                encodings.join(", ")
            );
        }
        check_distinct_databases(&arms)
            .with_context(|| format!("study {}", study_path.display()))?;
        Ok(arms)
    }
}

/// Refuses, before anything is written, an output folder whose databases belong to other experiments.
pub async fn check_databases(arms: &[Arm], engine: crate::run::EngineChange) -> anyhow::Result<()> {
    for a in arms {
        let db = &a.config.database;
        let existing = lineage::Store::existing_experiments(db).await?;
        crate::run::check_compatible(&existing, &a.config, engine)
            .with_context(|| format!("arm {:?}: cannot use {}", a.name, db.display()))?;
    }
    Ok(())
}

/// Generations in the whole study, and how many of them the databases already hold evaluated.
pub async fn generations(arms: &[Arm]) -> anyhow::Result<(u64, u64)> {
    let mut total = 0;
    let mut done = 0;
    for a in arms {
        total += u64::from(a.config.runs) * u64::from(a.config.generations);
        if a.config.database.exists() {
            let reader = lineage::Reader::open(&a.config.database).await?;
            let rows = reader.snapshot().await?.generations().await?;
            reader.close().await;
            done += rows.iter().filter(|g| g.completed).count() as u64;
        }
    }
    Ok((total, done))
}

/// Runs every run of every arm that is not finished yet, all in flight at once over `pool` or at most
/// `concurrent` at a time (in the order of arms and runs), one line per finished run.
pub async fn run_arms(
    arms: &[Arm],
    pool: &mut crate::dispatch::Pool,
    concurrent: Option<std::num::NonZeroU32>,
    progress: std::sync::Arc<crate::progress::StudyProgress>,
) -> anyhow::Result<()> {
    check_distinct_databases(arms)?;
    let mut stores = Vec::with_capacity(arms.len());
    let mut flights = Vec::new();
    for a in arms {
        let store = lineage::Store::open(&a.config.database).await?;
        let config = std::sync::Arc::new(a.config.clone());
        for prepared in crate::run::prepare_runs(&store, &a.config, &a.text)
            .await
            .with_context(|| format!("arm {:?}", a.name))?
        {
            flights.push(crate::flight::Flight {
                name: a.name.clone(),
                store: store.clone(),
                config: config.clone(),
                prepared,
            });
        }
        stores.push(store);
    }
    crate::flight::fly(pool, flights, concurrent, progress).await?;
    for store in stores {
        store.close().await?;
    }
    Ok(())
}

/// Refuses arms that would write one database file: the same path, the same existing file under two
/// paths, or paths that differ only in case (one file where file names ignore case, as on macOS and
/// Windows). Runs of two arms in one database would be two experiments in one file, which `master` refuses.
pub fn check_distinct_databases(arms: &[Arm]) -> anyhow::Result<()> {
    let key = |p: &Path| {
        let p = std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf());
        p.to_string_lossy().to_lowercase()
    };
    for (k, a) in arms.iter().enumerate() {
        let mine = key(&a.config.database);
        if let Some(b) = arms[..k].iter().find(|b| key(&b.config.database) == mine) {
            bail!(
                "arms {:?} and {:?} would share one database file ({} and {}): give every arm a name of its own, \
                 different in more than letter case",
                b.name,
                a.name,
                b.config.database.display(),
                a.config.database.display()
            );
        }
    }
    Ok(())
}

/// The `analysis report` arguments that report the study into `out/report`: every arm's database under its
/// profile (one profile's report in `out/report`; several get one each and a side-by-side table).
pub fn report_args(arms: &[Arm], out: &Path) -> Vec<std::ffi::OsString> {
    let mut args: Vec<std::ffi::OsString> =
        vec!["report".into(), "--out".into(), out.join("report").into()];
    for a in arms {
        let mut profile = std::ffi::OsString::from(format!("{}=", a.profile));
        profile.push(&a.config.database);
        args.push("--profile".into());
        args.push(profile);
    }
    args
}

/// The analysis program: `HEREDITY_ANALYSIS` if set, else the `analysis` binary beside this one (cargo
/// builds them into one folder), else `analysis` on the PATH.
fn analysis_program() -> PathBuf {
    if let Some(p) = std::env::var_os("HEREDITY_ANALYSIS") {
        return PathBuf::from(p);
    }
    let name = format!("analysis{}", std::env::consts::EXE_SUFFIX);
    std::env::current_exe()
        .ok()
        .map(|exe| exe.with_file_name(&name))
        .filter(|p| p.is_file())
        .unwrap_or_else(|| PathBuf::from(name))
}

/// Writes the study's report into `out/report` with the analysis program (`analysis report`, so the report
/// is the one `analysis report` writes of the same databases, and the master does not carry the plotting
/// code). Without the program, the study's databases stand and the error says how to write the report.
pub fn write_reports(arms: &[Arm], out: &Path) -> anyhow::Result<PathBuf> {
    let program = analysis_program();
    let args = report_args(arms, out);
    let shown: Vec<String> = args
        .iter()
        .map(|a| a.to_string_lossy().into_owned())
        .collect();
    let command = format!("analysis {}", shown.join(" "));
    let status = std::process::Command::new(&program)
        .args(&args)
        .status()
        .with_context(|| {
            format!(
                "the study's databases are complete, but the report needs the analysis program ({}): \
                 build it (cargo build --release -p analysis) and run: {command}",
                program.display()
            )
        })?;
    anyhow::ensure!(
        status.success(),
        "the study's databases are complete, but `{command}` failed ({status})"
    );
    Ok(out.join("report"))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn experiments() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments")
    }

    #[test]
    fn the_gxe_study_evaluates_every_encoding_on_three_grounds() {
        for (file, runs) in [("gxe-study.toml", 10), ("gxe-study-one-run.toml", 1)] {
            let path = experiments().join(file);
            let study = StudyConfig::load(&path).unwrap();
            let arms = study
                .arms(&path, Scale::Small, &[], Path::new("out"))
                .unwrap();
            let kinds: Vec<_> = arms.iter().map(|a| a.config.encoding).collect();
            assert_eq!(kinds, robot::EncodingKind::ALL, "{file}");
            for a in &arms {
                let names: Vec<&str> = a
                    .config
                    .environments
                    .iter()
                    .map(|e| e.name.as_str())
                    .collect();
                assert_eq!(names, ["flat", "slope", "rough"], "{file}");
                assert_eq!((a.config.population_size, a.config.runs), (100, runs));
                assert_eq!(a.config.environment_fitness, sim::EnvironmentFitness::Mean);
            }
        }
    }

    #[test]
    fn the_paper_study_has_every_encoding_and_scales_apply() {
        let path = experiments().join("paper-study.toml");
        let study = StudyConfig::load(&path).unwrap();
        assert_eq!(study.runs, 10);
        let out = Path::new("out");
        let paper = study.arms(&path, Scale::Paper, &[], out).unwrap();
        let kinds: Vec<_> = paper.iter().map(|a| a.config.encoding).collect();
        assert_eq!(kinds, robot::EncodingKind::ALL);
        for a in &paper {
            assert_eq!(
                (
                    a.config.population_size,
                    a.config.generations,
                    a.config.runs
                ),
                (100, 50, 10)
            );
            assert_eq!(a.config.database, out.join(format!("{}.sqlite", a.name)));
        }
        let small = study.arms(&path, Scale::Small, &[], out).unwrap();
        assert!(small.iter().all(|a| (
            a.config.population_size,
            a.config.generations,
            a.config.runs
        ) == (100, 2, 10)
            && a.config.sim.duration == 30.0));
        let smoke = study
            .arms(&path, Scale::Smoke, &["lsystem".to_string()], out)
            .unwrap();
        assert_eq!(smoke.len(), 1);
        assert_eq!(smoke[0].config.encoding.name(), "lsystem");
        assert_eq!(smoke[0].config.sim.duration, 2.0);
        let e = study
            .arms(&path, Scale::Smoke, &["dna".to_string()], out)
            .unwrap_err();
        assert!(format!("{e:#}").contains("dna"), "{e:#}");
    }

    #[test]
    fn the_sensitivity_study_runs_every_encoding_under_both_profiles() {
        let path = experiments().join("paper-sensitivity.toml");
        let study = StudyConfig::load(&path).unwrap();
        let arms = study
            .arms(&path, Scale::Small, &[], Path::new("o"))
            .unwrap();
        let mut profiles: Vec<&str> = arms.iter().map(|a| a.profile.as_str()).collect();
        profiles.dedup();
        assert_eq!(profiles, ["default", "revolve"]);
        for p in ["default", "revolve"] {
            let kinds: Vec<_> = arms
                .iter()
                .filter(|a| a.profile == p)
                .map(|a| a.config.encoding)
                .collect();
            assert_eq!(kinds, robot::EncodingKind::ALL, "{p}");
        }
    }

    #[test]
    fn the_stored_text_resumes_as_the_same_experiment() {
        let path = experiments().join("paper-sensitivity.toml");
        let study = StudyConfig::load(&path).unwrap();
        for a in study
            .arms(&path, Scale::Smoke, &[], Path::new("o"))
            .unwrap()
        {
            // `master resume` parses the stored text and must find it compatible with the stored runs.
            let back = Config::parse(&a.text).unwrap();
            assert_eq!(
                crate::run::result_defining_json(&back).unwrap(),
                crate::run::result_defining_json(&a.config).unwrap(),
                "{}",
                a.name
            );
            assert_eq!(back.runs, a.config.runs);
        }
    }

    #[test]
    fn arms_that_would_share_a_database_are_refused_before_anything_is_written() {
        let dir = tempfile::tempdir().unwrap();
        let quick = experiments().join("quick.toml");
        let path = dir.path().join("s.toml");
        std::fs::write(
            &path,
            format!(
                "name = \"s\"\n[[arm]]\nname = \"tree\"\nconfig = {quick:?}\n\
                 [[arm]]\nname = \"Tree\"\nconfig = {quick:?}\n"
            ),
        )
        .unwrap();
        let study = StudyConfig::load(&path).unwrap();
        let out = dir.path().join("out");
        let e = format!(
            "{:#}",
            study.arms(&path, Scale::Smoke, &[], &out).unwrap_err()
        );
        assert!(
            e.contains("share one database") && e.contains("\"Tree\"") && e.contains("\"tree\""),
            "{e}"
        );
        assert!(!out.exists());
    }

    #[test]
    fn bad_studies_are_named() {
        let dir = tempfile::tempdir().unwrap();
        let write = |text: &str| {
            let p = dir.path().join("s.toml");
            std::fs::write(&p, text).unwrap();
            format!("{:#}", StudyConfig::load(&p).map(|_| ()).unwrap_err())
        };
        assert!(write("name = \"s\"\n").contains("arm"));
        assert!(write("name = \"s\"\narm = []\n").contains("no [[arm]]"));
        let two = "name = \"s\"\n[[arm]]\nname = \"a\"\nconfig = \"x.toml\"\n[[arm]]\nname = \"a\"\nconfig = \"y.toml\"\n";
        assert!(write(two).contains("two arms"));
        assert!(
            write("name = \"s\"\n[[arm]]\nname = \"a/b\"\nconfig = \"x.toml\"\n").contains("a/b")
        );
        assert!(
            write("name = \"s\"\nruns = 0\n[[arm]]\nname = \"a\"\nconfig = \"x.toml\"\n")
                .contains("runs = 0")
        );
    }
}
