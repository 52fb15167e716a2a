//! The report of run databases as `analysis report` and `master study` write it: the databases read, every
//! child's parent shares recovered when they were not stored, the robots of the gallery, the scatter plots
//! and the trajectories loaded, then [`write_report`]; for a study of several profiles, one report per
//! profile and their first-generation heritability side by side.

use super::{ReportOptions, ReportSummary, write_report};
use crate::dataset::Dataset;
use crate::db::{self, Recovery};
use crate::error::Result;
use crate::stats::bootstrap::BootstrapConfig;
use crate::{Trait, gallery, robots, study, trajectory};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// What a report of databases shows.
#[derive(Debug, Clone)]
pub struct ReportRequest {
    /// Traits to analyse (empty: every trait with values).
    pub traits: Vec<Trait>,
    /// Axes of the overall trait space.
    pub space: Vec<Trait>,
    /// Bootstrap of the heritability intervals.
    pub bootstrap: BootstrapConfig,
    /// Robot pictures and simulations: the gallery, the scatter plots' bodies and the trajectories.
    pub robots: bool,
    /// The trajectory plot (with `robots`).
    pub trajectories: bool,
    /// A replay page per gallery robot (with `robots`).
    pub replays: bool,
}

impl Default for ReportRequest {
    fn default() -> Self {
        ReportRequest {
            traits: Vec::new(),
            space: Trait::PAPER.to_vec(),
            bootstrap: BootstrapConfig::default(),
            robots: true,
            trajectories: true,
            replays: true,
        }
    }
}

/// One written report and what it took.
#[derive(Debug)]
pub struct Written {
    /// The profile (its folder's name when a study has several; `None` for databases given directly).
    pub profile: Option<String>,
    /// Where it went and what it holds.
    pub summary: ReportSummary,
    /// The runs whose children's shares were recovered by breeding them again.
    pub recoveries: Vec<Recovery>,
    /// Robots simulated again for the trajectories, and the seconds it took.
    pub simulated: Option<(usize, f64)>,
    /// Seconds spent reading (databases, shares, robots).
    pub loading_seconds: f64,
    /// Seconds in all.
    pub seconds: f64,
}

/// Writes the report of `dbs` (runs of one encoding pooled, encodings compared) into `out`.
pub async fn report_databases(
    dbs: &[PathBuf],
    out: &Path,
    request: &ReportRequest,
) -> Result<Written> {
    let started = Instant::now();
    let mut dataset = db::load_all(dbs).await?;
    report_dataset(&mut dataset, out, request, Sources::Databases, started).await
}

/// Writes the report of a published dataset (the tables `analysis export` writes: `individuals`, and the
/// results in every environment of a list from `environments`) into `out`, without the databases. The
/// tables hold no genotypes and no crossover shares: the report has no robot pictures, trajectories or
/// replays, and its mosaic animal model takes every child as half of each parent (it says so).
pub async fn report_published(
    individuals: &Path,
    environments: Option<&Path>,
    out: &Path,
    request: &ReportRequest,
) -> Result<Written> {
    let started = Instant::now();
    let mut dataset = db::read_published(individuals, environments)?;
    let request = ReportRequest {
        robots: false,
        ..request.clone()
    };
    report_dataset(&mut dataset, out, &request, Sources::Published, started).await
}

/// Where a dataset's runs came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Sources {
    /// Run databases, which hold the genotypes.
    Databases,
    /// A published dataset's tables.
    Published,
}

async fn report_dataset(
    dataset: &mut Dataset,
    out: &Path,
    request: &ReportRequest,
    sources: Sources,
    started: Instant,
) -> Result<Written> {
    // The report's mosaic animal model needs every child's shares, which a database's genotypes give back.
    let recoveries = match sources {
        Sources::Databases => db::recover_shares(dataset).await?,
        Sources::Published => Vec::new(),
    };
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let (gallery, bodies) = if request.robots {
        let shown = if request.traits.is_empty() {
            super::default_traits(dataset).0
        } else {
            request.traits.clone()
        };
        let ids = study::extremes::first_generation_ids(dataset, &shown);
        (
            Some(gallery::load(dataset).await?),
            Some(robots::Bodies::load(dataset, &ids).await?),
        )
    } else {
        (None, None)
    };
    let loading_seconds = started.elapsed().as_secs_f64();
    let (trajectories, simulated) = if request.robots && request.trajectories {
        let simulating = Instant::now();
        let t = trajectory::load(dataset, threads).await?;
        let simulated = (t.paths.len(), simulating.elapsed().as_secs_f64());
        (Some(t), Some(simulated))
    } else {
        (None, None)
    };
    let options = ReportOptions {
        traits: (!request.traits.is_empty()).then(|| request.traits.clone()),
        space: request.space.clone(),
        bootstrap: request.bootstrap,
        gallery,
        bodies,
        trajectories,
        threads,
        replays: request.replays,
        published: sources == Sources::Published,
    };
    let summary = write_report(dataset, out, &options)?;
    Ok(Written {
        profile: None,
        summary,
        recoveries,
        simulated,
        loading_seconds,
        seconds: started.elapsed().as_secs_f64(),
    })
}

/// Writes the report of a study whose databases belong to named profiles (in the order given): one profile's
/// report goes into `out`; several get one report each in `out/<profile>/` and the side-by-side table of
/// their first-generation heritability in `out/sensitivity.md` (and `.csv`).
pub async fn report_profiles(
    profiles: &[(String, Vec<PathBuf>)],
    out: &Path,
    request: &ReportRequest,
) -> Result<Vec<Written>> {
    let mut written = Vec::new();
    if let [(_, dbs)] = profiles {
        written.push(report_databases(dbs, out, request).await?);
        return Ok(written);
    }
    let mut datasets = Vec::new();
    for (profile, dbs) in profiles {
        let started = Instant::now();
        let mut dataset = db::load_all(dbs).await?;
        let mut w = report_dataset(
            &mut dataset,
            &out.join(profile),
            request,
            Sources::Databases,
            started,
        )
        .await?;
        w.profile = Some(profile.clone());
        written.push(w);
        datasets.push((profile.clone(), dataset));
    }
    study::sensitivity::sensitivity_table(&datasets, &request.bootstrap).write(out)?;
    Ok(written)
}
