//! The estimators on their own: `heritability` and `genetic-correlations`, as tables or JSON.

use crate::{parse_traits, report_recoveries};
use analysis::Trait;
use analysis::dataset::LogScale;
use analysis::db::{self};
use analysis::stats::animal::Inheritance;
use analysis::stats::bootstrap::BootstrapConfig;
use analysis::stats::scale::Scale;
use analysis::stats::seed::DEFAULT_SEED;
use analysis::study::genetic_correlations::Generations as GeneticGenerations;
use anyhow::bail;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args, Debug)]
pub(crate) struct HeritabilityArgs {
    /// The estimator.
    #[arg(long, value_enum)]
    method: Method,
    /// What the animal model's relationship matrix assumes; repeat for both.
    #[arg(long, value_enum, default_value = "mendelian")]
    inheritance: Vec<Inheritance>,
    /// The scale of the trait values: raw, or log(x + c) with c 1 % of the trait's median over every
    /// robot analysed (speed is strongly right-skewed; see analysis/README.md).
    #[arg(long, value_enum, default_value_t = Scale::Raw)]
    scale: Scale,
    /// A run database; repeat for several (runs of one encoding are pooled, encodings compared).
    #[arg(long = "db", required = true, value_name = "FILE")]
    dbs: Vec<PathBuf>,
    /// Only this trait; repeat for several (default: every trait with values; fitness once if = speed).
    #[arg(long = "trait", value_name = "NAME")]
    traits: Vec<String>,
    #[command(flatten)]
    environment: EnvironmentArg,
    /// Print the rows as JSON instead of a table.
    #[arg(long)]
    json: bool,
}

impl HeritabilityArgs {
    pub(crate) async fn run(self) -> anyhow::Result<()> {
        let Self {
            method,
            inheritance,
            scale,
            dbs,
            traits,
            environment,
            json,
        } = self;
        let requested = parse_traits(&traits)?;
        if method == Method::Realised && environment.name.is_some() {
            bail!(
                "--method realised is of the fitness selection acted on, made from every environment of \
                 the list; --environment does not apply to it"
            );
        }
        if method == Method::Realised && requested.iter().any(|&t| t != Trait::FITNESS) {
            bail!(
                "--method realised estimates the heritability of fitness, the trait the runs selected \
                     on, only: leave out --trait or give --trait fitness"
            );
        }
        let dataset = environment.select(db::load_all(&dbs).await?)?;
        let traits = if method == Method::Realised {
            vec![Trait::FITNESS]
        } else if requested.is_empty() {
            analysis::report::default_traits(&dataset).0
        } else {
            requested
        };
        if dataset.runs.is_empty() || traits.is_empty() {
            let dbs: Vec<String> = dbs.iter().map(|d| d.display().to_string()).collect();
            bail!(
                "no evaluated robot with a trait value in {}",
                dbs.join(", ")
            );
        }
        let (mut dataset, traits, offsets) = on_scale(dataset, traits, scale)?;
        let (table, rows) = match method {
            Method::Animal => animal_model(&mut dataset, &traits, &inheritance).await?,
            Method::Midparent => midparent(&dataset, &traits)?,
            Method::Realised => realised(&dataset)?,
        };
        if json {
            let method = match method {
                Method::Animal => "animal",
                Method::Midparent => "midparent",
                Method::Realised => "realised",
            };
            let out = serde_json::json!({
                "method": method,
                "scale": scale.name(),
                "log_offsets": offsets,
                "databases": dbs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>(),
                "rows": rows,
            });
            println!("{}", serde_json::to_string_pretty(&out)?);
        } else {
            println!("{}\n", table.title);
            print!("{}", table.to_markdown());
        }
        Ok(())
    }
}

/// Which environment's traits to analyse, in runs evaluated in a list of them.
#[derive(clap::Args, Debug)]
struct EnvironmentArg {
    /// In runs evaluated in a list of environments, the traits measured in this one alone (default: each
    /// robot's mean over them, as stored with the individual).
    #[arg(long = "environment", value_name = "NAME")]
    name: Option<String>,
}

impl EnvironmentArg {
    /// The runs as evaluated in the environment named, or as they are without one.
    fn select(&self, dataset: analysis::Dataset) -> anyhow::Result<analysis::Dataset> {
        let Some(name) = &self.name else {
            return Ok(dataset);
        };
        let names = dataset.environment_names();
        if names.is_empty() {
            bail!(
                "these runs evaluate every robot in one environment, not a list of them, so there is no \
                 environment {name:?} to choose"
            );
        }
        if !names.contains(name) {
            bail!(
                "no run of these databases has an environment {name:?}; theirs are {}",
                names.join(", ")
            );
        }
        Ok(dataset.in_environment(name))
    }
}

/// The table and the JSON rows of one estimator.
type Estimates = (analysis::table::Table, serde_json::Value);

/// The animal model under each relationship matrix asked for, its progress on stderr.
async fn animal_model(
    dataset: &mut analysis::Dataset,
    traits: &[Trait],
    inheritance: &[Inheritance],
) -> anyhow::Result<Estimates> {
    use analysis::study::animal;
    if inheritance.contains(&Inheritance::Mosaic) {
        report_recoveries(&db::recover_shares(dataset).await?);
    }
    let started = Instant::now();
    let mut rows = Vec::new();
    for &i in inheritance {
        rows.extend(animal::animal_rows(dataset, traits, i, |row| {
            eprintln!(
                "{} {} {} {}: {} ({:.1} s)",
                row.encoding,
                row.trait_name,
                row.inheritance.name(),
                row.scope.label(),
                row.note_or_h2(),
                started.elapsed().as_secs_f64()
            )
        })?);
    }
    Ok((animal::animal_table(&rows), serde_json::to_value(&rows)?))
}

/// The paper's estimator: generation 1 on 0.
fn midparent(dataset: &analysis::Dataset, traits: &[Trait]) -> anyhow::Result<Estimates> {
    use analysis::study::first_generation as first;
    let rows = first::heritability_rows(dataset, traits, 1, &BootstrapConfig::default());
    let records = first::heritability_records(&rows);
    let table = first::heritability_table("heritability", "Heritability, generation 1 on 0", &rows);
    Ok((table, serde_json::to_value(&records)?))
}

/// The realised heritability of fitness, with the animal model's beside it.
fn realised(dataset: &analysis::Dataset) -> anyhow::Result<Estimates> {
    use analysis::study::{animal, realised};
    let started = Instant::now();
    // The animal model is shown beside the realised h²; a pedigree it cannot take leaves that column empty
    // rather than the realised figures unprinted.
    let animal = animal::animal_rows(dataset, &[Trait::FITNESS], Inheritance::Mendelian, |row| {
        eprintln!(
            "{} fitness {}: animal model {} ({:.1} s)",
            row.encoding,
            row.scope.label(),
            row.note_or_h2(),
            started.elapsed().as_secs_f64()
        )
    });
    let animal = match animal {
        Ok(rows) => Some(rows),
        Err(e) => {
            eprintln!("warning: no animal model beside the realised h²: {e}");
            None
        }
    };
    let rows = realised::realised_rows(dataset, &BootstrapConfig::default(), animal.as_deref());
    Ok((
        realised::realised_table(&rows),
        serde_json::to_value(&rows)?,
    ))
}

#[derive(clap::Args, Debug)]
pub(crate) struct GeneticCorrelationsArgs {
    /// A run database; repeat for several (runs of one encoding are pooled, encodings compared).
    #[arg(long = "db", required = true, value_name = "FILE")]
    dbs: Vec<PathBuf>,
    /// A trait of the matrix; repeat for several, at least two (default: the paper's six traits:
    /// proportion, size, limbs, coverage, speed, balance).
    #[arg(long = "trait", value_name = "NAME")]
    traits: Vec<String>,
    /// Which offspring: generation 1 on its parents in generation 0 (first, the paper's), or every
    /// complete generation on its parents (all).
    #[arg(long, value_enum, default_value_t = GeneticGenerations::First)]
    generations: GeneticGenerations,
    /// Bootstrap resamples per interval.
    #[arg(long, default_value_t = 1000, value_name = "N")]
    bootstrap: usize,
    /// Seed of the bootstrap.
    #[arg(long, default_value_t = DEFAULT_SEED, value_name = "N")]
    seed: u64,
    /// The scale of the trait values: raw, or log(x + c) with c 1 % of the trait's median.
    #[arg(long, value_enum, default_value_t = Scale::Raw)]
    scale: Scale,
    #[command(flatten)]
    environment: EnvironmentArg,
    /// Print the matrices as JSON instead of tables.
    #[arg(long)]
    json: bool,
}

impl GeneticCorrelationsArgs {
    pub(crate) async fn run(self) -> anyhow::Result<()> {
        let Self {
            dbs,
            traits,
            generations,
            bootstrap,
            seed,
            scale,
            environment,
            json,
        } = self;
        use analysis::study::genetic_correlations as gc;
        let traits = parse_traits(&traits)?;
        let traits = if traits.is_empty() {
            Trait::PAPER.to_vec()
        } else {
            traits
        };
        if traits.len() < 2 {
            bail!("a genetic correlation needs two traits: give --trait at least twice");
        }
        let dataset = environment.select(db::load_all(&dbs).await?)?;
        if dataset.runs.is_empty() {
            let dbs: Vec<String> = dbs.iter().map(|d| d.display().to_string()).collect();
            bail!("no experiment run in {}", dbs.join(", "));
        }
        let (dataset, traits, offsets) = on_scale(dataset, traits, scale)?;
        if traits.len() < 2 {
            bail!("fewer than two traits have a log scale: no matrix to show");
        }
        let config = BootstrapConfig {
            replicates: bootstrap,
            seed,
            ..BootstrapConfig::default()
        };
        let matrices = gc::correlation_matrices(&dataset, &traits, generations, &config);
        if json {
            let out = serde_json::json!({
                "method": "parent-offspring cross-covariance",
                "scale": scale.name(),
                "log_offsets": offsets,
                "databases": dbs.iter().map(|d| d.display().to_string()).collect::<Vec<_>>(),
                "bootstrap": config,
                "matrices": matrices,
            });
            println!("{}", serde_json::to_string_pretty(&out)?);
        } else {
            for m in &matrices {
                let table = m.table();
                println!("{}\n", table.title);
                print!("{}", table.to_markdown());
                let notes: Vec<String> = m
                    .pairs
                    .iter()
                    .filter(|p| !p.note.is_empty())
                    .map(|p| format!("{} and {}: {}", p.trait_x, p.trait_y, p.note))
                    .collect();
                if m.left_out.failed + m.left_out.missing > 0 {
                    println!(
                        "\nLeft out: {} offspring with a failed evaluation (theirs or a parent's), {} \
                             lacking a trait.",
                        m.left_out.failed, m.left_out.missing
                    );
                }
                for n in notes {
                    println!("- {n}");
                }
                println!();
            }
        }
        Ok(())
    }
}

/// A heritability estimator of `analysis heritability`.
#[derive(clap::ValueEnum, Debug, Clone, Copy, PartialEq, Eq)]
enum Method {
    /// REML animal model over the whole pedigree.
    Animal,
    /// Offspring on midparent regression, generation 1 on 0 (the paper's).
    Midparent,
    /// Cumulative response on cumulative selection differential, of fitness.
    Realised,
}

/// The data set and traits on `scale`: on the log scale, every trait value as log(x + c) and the traits that
/// have no log scale left out (said on stderr), with the offsets used (none on the raw scale).
fn on_scale(
    dataset: analysis::Dataset,
    traits: Vec<Trait>,
    scale: Scale,
) -> anyhow::Result<(analysis::Dataset, Vec<Trait>, Vec<LogScale>)> {
    if scale == Scale::Raw {
        return Ok((dataset, traits, Vec::new()));
    }
    let (logged, scales) = dataset.on_log_scale();
    let mut kept = Vec::new();
    let mut used = Vec::new();
    for t in traits {
        let s = scales[t.index()];
        match s.offset {
            Ok(_) => {
                kept.push(t);
                used.push(s);
            }
            Err(why) => eprintln!("{} has no log scale ({why}): left out", t.name()),
        }
    }
    if kept.is_empty() {
        bail!("none of the traits asked for has a log scale");
    }
    Ok((logged, kept, used))
}
