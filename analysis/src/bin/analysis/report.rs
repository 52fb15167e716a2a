//! `analysis report`: every table and figure of a set of databases (one report per profile), or of a
//! published dataset.

use crate::{parse_traits, report_recoveries};
use analysis::Trait;
use analysis::stats::bootstrap::BootstrapConfig;
use analysis::stats::seed::DEFAULT_SEED;
use anyhow::Context;
use std::path::PathBuf;

#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("databases").required(true).args(["dbs", "profiles", "dataset"])))]
pub(crate) struct ReportArgs {
    /// A run database; repeat for several (runs of one encoding are pooled, encodings compared).
    #[arg(long = "db", value_name = "FILE")]
    dbs: Vec<PathBuf>,
    /// A run database of a named profile (a set of settings), as `master study` reports its arms; repeat
    /// for several. One profile's report goes into --out; several get one each in OUT/PROFILE/ and
    /// their first-generation heritability side by side in OUT/sensitivity.md.
    #[arg(long = "profile", value_name = "NAME=FILE", value_parser = profile_database, conflicts_with = "dbs")]
    profiles: Vec<(String, PathBuf)>,
    /// A published dataset instead of databases: the individuals table `analysis export --out` wrote
    /// (.csv or .csv.gz). It holds no genotypes, so the report has no robot pictures or simulations.
    #[arg(long, value_name = "FILE", conflicts_with_all = ["dbs", "profiles"])]
    dataset: Option<PathBuf>,
    /// With --dataset, the results in every environment of a list (`analysis export --environments`).
    #[arg(long, value_name = "FILE", requires = "dataset")]
    environments: Option<PathBuf>,
    /// Directory to write (created if missing; files in it are overwritten).
    #[arg(long, value_name = "DIR", default_value = "report")]
    out: PathBuf,
    /// Analyse only this trait; repeat for several (default: every trait with values).
    #[arg(long = "trait", value_name = "NAME")]
    traits: Vec<String>,
    /// An axis of the overall trait space; repeat for several (default: the paper's six traits:
    /// proportion, size, limbs, coverage, speed, balance).
    #[arg(long = "space-trait", value_name = "NAME")]
    space: Vec<String>,
    /// Bootstrap resamples per heritability interval.
    #[arg(long, default_value_t = 1000, value_name = "N")]
    bootstrap: usize,
    /// Seed of the bootstrap (each estimate derives its own stream from it).
    #[arg(long, default_value_t = DEFAULT_SEED, value_name = "N")]
    seed: u64,
    /// Leave out every robot picture and simulation: the gallery (the best robots of every generation),
    /// the pictures beside the scatter plots' labelled points, and the trajectories.
    #[arg(long)]
    no_gallery: bool,
    /// Leave out the trajectory plot (the best robots of each run simulated again).
    #[arg(long)]
    no_trajectories: bool,
    /// Keep the gallery's pictures but leave out its replay pages (which simulate every robot again).
    #[arg(long)]
    no_replays: bool,
}

impl ReportArgs {
    pub(crate) async fn run(self) -> anyhow::Result<()> {
        let Self {
            dbs,
            profiles,
            dataset,
            environments,
            out,
            traits,
            space,
            bootstrap,
            seed,
            no_gallery,
            no_trajectories,
            no_replays,
        } = self;
        let request = analysis::report::ReportRequest {
            traits: parse_traits(&traits)?,
            space: if space.is_empty() {
                Trait::PAPER.to_vec()
            } else {
                parse_traits(&space)?
            },
            bootstrap: BootstrapConfig {
                replicates: bootstrap,
                seed,
                ..BootstrapConfig::default()
            },
            robots: !no_gallery,
            trajectories: !no_trajectories,
            replays: !no_replays,
        };
        if let Some(individuals) = dataset {
            let written = analysis::report::report_published(
                &individuals,
                environments.as_deref(),
                &out,
                &request,
            )
            .await
            .with_context(|| {
                format!(
                    "cannot report the dataset {} into {}",
                    individuals.display(),
                    out.display()
                )
            })?;
            print_written(&written);
            return Ok(());
        }
        let profiles = if profiles.is_empty() {
            vec![(String::new(), dbs)]
        } else {
            by_profile(profiles)
        };
        let written = match analysis::report::report_profiles(&profiles, &out, &request).await {
            // Nothing to analyse is about the databases, not about where the report goes.
            Err(e @ analysis::AnalysisError::NoData(_)) => {
                let dbs: Vec<String> = profiles
                    .iter()
                    .flat_map(|(_, d)| d)
                    .map(|d| d.display().to_string())
                    .collect();
                return Err(anyhow::Error::new(e)
                    .context(format!("nothing to report in {}", dbs.join(", "))));
            }
            r => r.with_context(|| format!("cannot write the report into {}", out.display()))?,
        };
        for w in &written {
            print_written(w);
        }
        Ok(())
    }
}

/// Says on stderr how the parents' shares of each run without stored ones were recovered.
/// `NAME=FILE` of `report --profile`.
fn profile_database(s: &str) -> Result<(String, PathBuf), String> {
    match s.split_once('=') {
        Some((name, file)) if !name.trim().is_empty() && !file.is_empty() => {
            Ok((name.trim().to_string(), PathBuf::from(file)))
        }
        _ => Err(format!(
            "{s:?} is not NAME=FILE (a profile's name and one of its databases)"
        )),
    }
}

/// The databases of each profile, the profiles in the order they first appear.
fn by_profile(pairs: Vec<(String, PathBuf)>) -> Vec<(String, Vec<PathBuf>)> {
    let mut out: Vec<(String, Vec<PathBuf>)> = Vec::new();
    for (name, db) in pairs {
        match out.iter_mut().find(|(n, _)| *n == name) {
            Some((_, dbs)) => dbs.push(db),
            None => out.push((name, vec![db])),
        }
    }
    out
}

/// What `analysis report` says about one written report.
fn print_written(w: &analysis::report::Written) {
    report_recoveries(&w.recoveries);
    if let Some((robots, seconds)) = w.simulated {
        eprintln!("simulated {robots} robots again for the trajectories in {seconds:.2} s");
    }
    for n in &w.summary.notes {
        eprintln!("note: {n}");
    }
    let profile = w
        .profile
        .as_ref()
        .map(|p| format!("profile {p}: "))
        .unwrap_or_default();
    println!(
        "{profile}wrote {} tables and {} figures to {} in {:.2} s (reading {:.2} s): open {}",
        w.summary.tables.len() / 2,
        w.summary.figures.len(),
        w.summary
            .index
            .parent()
            .map_or_else(String::new, |d| d.display().to_string()),
        w.seconds,
        w.loading_seconds,
        w.summary.index.display()
    );
}
