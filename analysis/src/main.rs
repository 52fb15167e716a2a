//! `analysis`: heritability, diversity and evolutionary dynamics of heredity run databases.

use analysis::dataset::LogScale;
use analysis::db::{self, Database};
use analysis::render;
use analysis::stats::animal::Inheritance;
use analysis::stats::bootstrap::BootstrapConfig;
use analysis::stats::scale::Scale;
use analysis::stats::seed::DEFAULT_SEED;
use analysis::{Trait, table::Table};
use anyhow::{Context, bail};
use clap::{Parser, Subcommand};
use std::path::PathBuf;
use std::time::Instant;

/// Reads heredity run databases (never writes them) and reports how heritable every robot trait is.
///
/// Databases are opened read-only and each is read from one snapshot, so a run that the master is still
/// writing can be analysed: its incomplete last generation is left out.
#[derive(Parser, Debug)]
#[command(name = "analysis", version, after_help = traits_help())]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

/// The trait names `--trait`, `--by` and `--space-trait` accept, from the trait schema.
fn traits_help() -> String {
    format!("Traits: {}.", Trait::known_names())
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Writes every table (Markdown + CSV) and figure (PNG + SVG) with index.html and report.md.
    ///
    /// Example: analysis report --db runs/quick-tree.sqlite --db runs/quick-lsystem.sqlite --out report/
    #[command(group(clap::ArgGroup::new("databases").required(true).args(["dbs", "profiles"])))]
    Report {
        /// A run database; repeat for several (runs of one encoding are pooled, encodings compared).
        #[arg(long = "db", value_name = "FILE")]
        dbs: Vec<PathBuf>,
        /// A run database of a named profile (a set of settings), as `master study` reports its arms; repeat
        /// for several. One profile's report goes into --out; several get one each in OUT/PROFILE/ and
        /// their first-generation heritability side by side in OUT/sensitivity.md.
        #[arg(long = "profile", value_name = "NAME=FILE", value_parser = profile_database, conflicts_with = "dbs")]
        profiles: Vec<(String, PathBuf)>,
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
    },
    /// Prints the ancestry of an individual as an indented tree with each ancestor's generation and fitness.
    ///
    /// Example: analysis lineage --db runs/quick-tree.sqlite --id 240 --depth 3
    Lineage {
        /// The run database.
        #[arg(long, value_name = "FILE")]
        db: PathBuf,
        /// Row id of the individual (the `id` column of `individuals`).
        #[arg(long, value_name = "N")]
        id: i64,
        /// Generations to go back.
        #[arg(long, default_value_t = 3, value_name = "D")]
        depth: u32,
        /// A trait to show beside fitness.
        #[arg(long = "trait", value_name = "NAME", default_value = "fitness")]
        trait_: String,
    },
    /// Draws the ancestry of an individual as a family tree: one row per generation, the oldest at the top,
    /// each ancestor once (however many paths lead to it) as its robot's picture with its id, generation and
    /// speed, and an edge from each parent to its child. SVG (self-contained) or PNG, by the extension of
    /// --out.
    ///
    /// Example: analysis ancestry --db runs/quick-tree.sqlite --id 240 --depth 3 --out tree.svg
    Ancestry {
        /// The run database.
        #[arg(long, value_name = "FILE")]
        db: PathBuf,
        /// Row id of the individual (the `id` column of `individuals`).
        #[arg(long, value_name = "N")]
        id: i64,
        /// Generations to go back (1 to 8).
        #[arg(long, default_value_t = 3, value_name = "D")]
        depth: u32,
        /// The picture to write: .svg or .png.
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
        /// Side of each robot's picture in pixels (default: by the number of ancestors in the widest row).
        #[arg(long, value_name = "PX", value_parser = clap::value_parser!(u32).range(48..=1024))]
        size: Option<u32>,
    },
    /// Lists the best individuals of every generation of every run (a Markdown table).
    ///
    /// Example: analysis best --db runs/quick-tree.sqlite --top 3 --trait speed
    Best {
        /// The run database.
        #[arg(long, value_name = "FILE")]
        db: PathBuf,
        /// Individuals per generation.
        #[arg(long, default_value_t = 1, value_name = "K")]
        top: u32,
        /// The trait to rank by (highest first).
        #[arg(long = "trait", value_name = "NAME", default_value = "fitness")]
        trait_: String,
    },
    /// Writes every individual with its traits and parents as CSV, for pandas or R.
    ///
    /// Several databases make one table whose first column, `database`, is each file's stem. A name ending
    /// in .gz is gzip-compressed (pandas.read_csv and R's read.csv read it as it is).
    ///
    /// Example: analysis export --db runs/quick-tree.sqlite --out individuals.csv
    /// Example: analysis export --db study/tree.sqlite --db study/lsystem.sqlite --out study.csv.gz
    Export {
        /// A run database (repeat for several).
        #[arg(long = "db", value_name = "FILE", required = true)]
        dbs: Vec<PathBuf>,
        /// The CSV file to write (.csv, or .csv.gz compressed).
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
    },
    /// Writes a robot as models other simulators load: MJCF (MuJoCo) and URDF, with its gait.
    ///
    /// Writes NAME.xml (MJCF: every module's box with its mass, the hinges with their limits and rotor
    /// inertia, a position actuator per servo, friction, the ground and the start pose), NAME.urdf (links
    /// with their inertia, revolute joints) and NAME.gait.csv (every joint's target at each control tick:
    /// the brain is open-loop, so this is the whole controller), with the settings the robot is simulated
    /// with. Each file names the commit and the robot it came from. All three are written or none.
    ///
    /// Example: analysis export-model --db runs/quick-tree.sqlite --id 240 --out models/
    #[command(group(clap::ArgGroup::new("robot").required(true).args(["db", "body", "genome"])))]
    ExportModel {
        #[command(flatten)]
        robot: RobotArgs,
        /// The folder to write the files into (it must exist).
        #[arg(long, value_name = "DIR")]
        out: PathBuf,
        /// File stem and model name (default: individual-N, or the input file's stem).
        #[arg(long, value_name = "NAME")]
        name: Option<String>,
    },
    /// Draws a robot's body in its start pose as a PNG or SVG picture (by the extension of --out).
    ///
    /// Every module is drawn as its boxes, coloured by kind (core yellow, brick blue, joint red, with its
    /// hinge axis in black), on a ground grid one cell wide.
    ///
    /// Example: analysis render --db runs/quick-tree.sqlite --id 240 --out robot.png
    #[command(group(clap::ArgGroup::new("robot").required(true).args(["db", "body", "genome"])))]
    Render {
        #[command(flatten)]
        robot: RobotArgs,
        /// The picture to write: .png or .svg.
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
        /// Width and height in pixels.
        #[arg(long, default_value_t = 400, value_name = "PX", value_parser = clap::value_parser!(u32).range(64..=4096))]
        size: u32,
        /// Parallel (isometric) or pinhole (perspective) projection.
        #[arg(long, value_enum, default_value_t = render::Projection::Isometric)]
        projection: render::Projection,
        /// Camera angle about the vertical axis, in degrees from the front (+x) towards the left.
        #[arg(long, default_value_t = -55.0, value_name = "DEG", allow_negative_numbers = true)]
        azimuth: f64,
        /// Camera angle above the ground, in degrees (90: straight down).
        #[arg(
            long,
            default_value_t = 30.0,
            value_name = "DEG",
            allow_negative_numbers = true
        )]
        elevation: f64,
    },
    /// Simulates a robot's evaluation again and writes its gait as an animated GIF or one self-contained
    /// HTML page (by the extension of --out), saying whether speed and balance equal the stored ones.
    ///
    /// The frames follow the core, with its path so far on the ground and the time and average speed in a
    /// corner; the HTML page can play, pause, scrub and turn the camera (drag). A stored individual is
    /// simulated with its experiment's settings; a body file gets the reference gait. An individual whose
    /// evaluation failed is drawn as far as its simulation goes (its start pose at least) with the failure
    /// stated; one not evaluated yet is refused.
    ///
    /// Example: analysis replay --db runs/quick-tree.sqlite --id 240 --out robot.gif
    #[command(group(clap::ArgGroup::new("robot").required(true).args(["db", "body", "genome"])))]
    Replay {
        #[command(flatten)]
        robot: RobotArgs,
        /// The replay to write: .gif or .html.
        #[arg(long, value_name = "FILE")]
        out: PathBuf,
        /// Frames per second of simulated time.
        #[arg(long, default_value_t = analysis::replay::DEFAULT_FPS, value_name = "N")]
        fps: f64,
        /// Width and height in pixels.
        #[arg(long, default_value_t = 400, value_name = "PX", value_parser = clap::value_parser!(u32).range(64..=2048))]
        size: u32,
        /// Parallel (isometric) or pinhole (perspective) projection.
        #[arg(long, value_enum, default_value_t = render::Projection::Isometric)]
        projection: render::Projection,
        /// Camera angle about the vertical axis, in degrees from the front (+x) towards the left.
        #[arg(long, default_value_t = -55.0, value_name = "DEG", allow_negative_numbers = true)]
        azimuth: f64,
        /// Camera angle above the ground, in degrees (90: straight down).
        #[arg(
            long,
            default_value_t = 30.0,
            value_name = "DEG",
            allow_negative_numbers = true
        )]
        elevation: f64,
    },
    /// Heritability of every trait and encoding by one estimator: a table, or JSON with --json.
    ///
    /// midparent: the paper's slope of offspring on midparent, generation 1 on generation 0, pooled over the
    /// runs of an encoding, with a 1000-resample bootstrap interval (the report's first-generation table).
    ///
    /// animal: the animal model fitted by REML over each run's whole pedigree (generation a fixed effect) and
    /// over the runs of an encoding pooled (run and generation fixed): h² with its standard error and 95 %
    /// profile-likelihood interval, σ²_A, σ²_E, the log-likelihood, and the animals, base animals and records
    /// used, or why h² is not estimable. Robots whose evaluation failed stay in the pedigree without a record.
    /// A full study's pooled fit takes seconds per trait; --trait narrows it.
    ///
    /// realised: of fitness (the selected trait) only, per run and over the runs of an encoding pooled: the
    /// slope through the origin of the cumulative response on the cumulative selection differential over the
    /// generations, with its standard error and 95 % interval under drift and the sampling error of the
    /// generation means (both estimated from the runs), the per-generation slope of R on S, and beside them the
    /// paper's estimator and the animal model's h² of fitness over the same runs.
    ///
    /// --inheritance mosaic builds A from the shares crossover gave each parent (stored with every child
    /// since schema 4; for older runs recovered by breeding each child again, which this command does and
    /// reports) instead of half each.
    ///
    /// Example: analysis heritability --method animal --db study/tree.sqlite --trait speed --json
    ///
    /// Example: analysis heritability --method realised --db study/tree.sqlite --db study/lsystem.sqlite
    Heritability {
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
        /// Print the rows as JSON instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Genetic correlations between traits per encoding, as a matrix (r_A with its 95 % interval, h² on the
    /// diagonal), or JSON with --json.
    ///
    /// Falconer's estimator from midparent-offspring cross-covariances, symmetrised:
    /// r_A = ½ [cov(X_mp, Y_o) + cov(Y_mp, X_o)] / √(cov(X_mp, X_o) cov(Y_mp, Y_o)), each run's offspring
    /// generation centred on its own means, pooled over the runs of an encoding; the interval is a percentile
    /// bootstrap over families (the offspring of one pair of parents). A pair whose trait has a
    /// midparent-offspring covariance ≤ 0 is "not estimable", with the covariance. Offspring lacking a trait,
    /// or with a failed parent, are left out and counted.
    ///
    /// Example: analysis genetic-correlations --db study/tree.sqlite --db study/lsystem.sqlite
    /// Example: analysis genetic-correlations --db study/tree.sqlite --generations all --trait speed --trait size
    GeneticCorrelations {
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
        /// Print the matrices as JSON instead of tables.
        #[arg(long)]
        json: bool,
    },
    /// Lists the trait names with their units.
    Traits,
}

use analysis::study::genetic_correlations::Generations as GeneticGenerations;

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

/// Which robot a command works on: a stored individual, a body file or a genome file (exactly one; the
/// commands' argument group requires it).
#[derive(clap::Args, Debug)]
struct RobotArgs {
    /// A run database; the individual --id of it, decoded and simulated with its experiment's settings.
    #[arg(long, value_name = "FILE", requires = "id")]
    db: Option<PathBuf>,
    /// Row id of the individual in --db.
    #[arg(long, value_name = "N")]
    id: Option<i64>,
    /// A body file (see bodies/), driven by the reference gait.
    #[arg(long, value_name = "FILE")]
    body: Option<PathBuf>,
    /// A genome file (as `worker eval --genome` reads), decoded with the default settings or --config's.
    #[arg(long, value_name = "FILE")]
    genome: Option<PathBuf>,
    /// The experiment config whose decode and [sim] settings apply to --genome.
    #[arg(long, value_name = "FILE", requires = "genome")]
    config: Option<PathBuf>,
}

impl RobotArgs {
    fn source(self) -> anyhow::Result<render::source::RobotSource> {
        use render::source::RobotSource;
        Ok(match (self.db, self.id, self.body, self.genome) {
            (Some(db), Some(id), _, _) => RobotSource::Stored { db, id },
            (_, _, Some(body), _) => RobotSource::Body(body),
            (_, _, _, Some(genome)) => RobotSource::Genome {
                genome,
                config: self.config,
            },
            // clap's argument group makes one of them required.
            _ => bail!("give --db FILE --id N, --body FILE or --genome FILE"),
        })
    }
}

fn parse_traits(names: &[String]) -> anyhow::Result<Vec<Trait>> {
    let mut out = Vec::new();
    for n in names {
        let t: Trait = n.parse()?;
        if !out.contains(&t) {
            out.push(t);
        }
    }
    Ok(out)
}

/// Prints the error with its causes on one line (no backtrace: these are input errors, not bugs).
fn main() -> std::process::ExitCode {
    let cli = Cli::parse();
    let runtime = match tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: cannot start the async runtime: {e}");
            return std::process::ExitCode::FAILURE;
        }
    };
    match runtime.block_on(run(cli)) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

async fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Report {
            dbs,
            profiles,
            out,
            traits,
            space,
            bootstrap,
            seed,
            no_gallery,
            no_trajectories,
            no_replays,
        } => {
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
                r => {
                    r.with_context(|| format!("cannot write the report into {}", out.display()))?
                }
            };
            for w in &written {
                print_written(w);
            }
        }
        Command::Lineage {
            db,
            id,
            depth,
            trait_,
        } => {
            let shown: Trait = trait_.parse()?;
            let database = Database::open(&db).await?;
            let l = db::lineage(&database, id, depth, shown).await?;
            print!("{}", l.render());
        }
        Command::Render {
            robot,
            out,
            size,
            projection,
            azimuth,
            elevation,
        } => {
            if !(azimuth.is_finite() && (-90.0..=90.0).contains(&elevation)) {
                bail!("--azimuth must be finite and --elevation within -90 to 90 degrees");
            }
            let robot = robot.source()?;
            let body = render::source::body_of(&robot).await?;
            let render = render::Render {
                camera: render::Camera {
                    azimuth: azimuth.to_radians(),
                    elevation: elevation.to_radians(),
                    projection,
                },
                size,
            };
            render::write_picture(&render::Scene::of_body(&body), &render, &out)?;
            eprintln!("wrote {} ({} modules)", out.display(), body.size());
        }
        Command::Ancestry {
            db,
            id,
            depth,
            out,
            size,
        } => {
            let started = Instant::now();
            analysis::ancestry::check_depth(depth)?;
            if render::Image::of_path(&out).is_none() {
                bail!(
                    "cannot tell the picture format of {}: the name must end in .svg or .png",
                    out.display()
                );
            }
            let database = Database::open(&db).await?;
            let tree = analysis::ancestry::load(&database, id, depth).await;
            database.close().await;
            let tree = tree?;
            let layout = analysis::ancestry::write(&tree, &out, size)?;
            let undrawn = tree.nodes.values().filter(|n| n.body.is_err()).count();
            eprintln!(
                "wrote {} ({} individuals in {} generations, pictures {} px{}) in {:.2} s",
                out.display(),
                tree.nodes.len(),
                layout.rows.len(),
                layout.cell,
                if undrawn > 0 {
                    format!(", {undrawn} that cannot be drawn shown as boxes saying why")
                } else {
                    String::new()
                },
                started.elapsed().as_secs_f64()
            );
        }
        Command::Replay {
            robot,
            out,
            fps,
            size,
            projection,
            azimuth,
            elevation,
        } => {
            use analysis::replay::{self, Replay, Verdict};
            use render::source::{RobotSource, Simulated};
            if !(azimuth.is_finite() && (-90.0..=90.0).contains(&elevation)) {
                bail!("--azimuth must be finite and --elevation within -90 to 90 degrees");
            }
            if !(fps.is_finite() && fps > 0.0 && fps <= 120.0) {
                bail!("--fps must be above 0 and at most 120");
            }
            // Refuse a name the writer would refuse before spending the simulation on it.
            if replay::Format::of_path(&out).is_none() {
                bail!(
                    "cannot tell the replay format of {}: the name must end in .gif or .html",
                    out.display()
                );
            }
            let source = robot.source()?;
            let started = Instant::now();
            let replay = match render::source::simulated(&source).await? {
                Simulated::File {
                    title,
                    phenotype,
                    settings,
                } => Replay::simulate(title, &phenotype, &settings, fps, None),
                Simulated::Stored(g) => {
                    let RobotSource::Stored { db, .. } = &source else {
                        bail!("a stored individual comes from a database");
                    };
                    Replay::of_stored(&g, db, fps)?
                }
            };
            let simulated = started.elapsed();
            let look = replay::Look {
                camera: render::Camera {
                    azimuth: azimuth.to_radians(),
                    elevation: elevation.to_radians(),
                    projection,
                },
                size,
                ..replay::Look::default()
            };
            replay::write(&replay, &look, &out)?;
            for line in replay.summary() {
                println!("{line}");
            }
            let frames = replay.recording.frames.len().max(1);
            println!(
                "wrote {} ({frames} frames) in {:.2} s (simulating {:.2} s)",
                out.display(),
                started.elapsed().as_secs_f64(),
                simulated.as_secs_f64()
            );
            if let Verdict::Differs = replay.verdict() {
                eprintln!("warning: the replay does not reproduce the stored traits");
            }
        }
        Command::ExportModel { robot, out, name } => {
            if let Some(n) = &name
                && (n.is_empty() || n.contains(['/', '\\']) || n.starts_with('.'))
            {
                bail!(
                    "--name {n:?} must be a plain file stem (no folder, not starting with a dot)"
                );
            }
            let source = robot.source()?;
            let files = analysis::model::model_files(&source, name.as_deref()).await?;
            for path in files.write(&out)? {
                println!("wrote {}", path.display());
            }
        }
        Command::Best { db, top, trait_ } => {
            let by: Trait = trait_.parse()?;
            if top == 0 {
                bail!("--top must be at least 1");
            }
            let database = Database::open(&db).await?;
            let rows = db::best(&database, top, by).await?;
            if rows.is_empty() {
                eprintln!("no evaluated individual has a value of {by} yet");
            }
            let table: Table = db::best_table(&rows, by);
            print!("{}", table.to_markdown());
        }
        Command::Export { dbs, out } => {
            let mut databases = Vec::with_capacity(dbs.len());
            for d in &dbs {
                databases.push(Database::open(d).await?);
            }
            let n = db::export_all(&databases, &out).await;
            for d in databases {
                d.close().await;
            }
            println!("wrote {} individuals to {}", n?, out.display());
        }
        Command::Heritability {
            method,
            inheritance,
            scale,
            dbs,
            traits,
            json,
        } => {
            let requested = parse_traits(&traits)?;
            if method == Method::Realised && requested.iter().any(|&t| t != Trait::FITNESS) {
                bail!(
                    "--method realised estimates the heritability of fitness, the trait the runs selected \
                     on, only: leave out --trait or give --trait fitness"
                );
            }
            let dataset = db::load_all(&dbs).await?;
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
                Method::Animal => {
                    use analysis::study::animal;
                    if inheritance.contains(&Inheritance::Mosaic) {
                        report_recoveries(&db::recover_shares(&mut dataset).await?);
                    }
                    let started = Instant::now();
                    let mut rows = Vec::new();
                    for &i in &inheritance {
                        rows.extend(animal::animal_rows(&dataset, &traits, i, |row| {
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
                    (animal::animal_table(&rows), serde_json::to_value(&rows)?)
                }
                Method::Midparent => {
                    use analysis::study::first_generation as first;
                    let rows =
                        first::heritability_rows(&dataset, &traits, 1, &BootstrapConfig::default());
                    let records = first::heritability_records(&rows);
                    (
                        first::heritability_table(
                            "heritability",
                            "Heritability, generation 1 on 0",
                            &rows,
                        ),
                        serde_json::to_value(&records)?,
                    )
                }
                Method::Realised => {
                    use analysis::study::{animal, realised};
                    let started = Instant::now();
                    // The animal model is shown beside the realised h²; a pedigree it cannot take leaves
                    // that column empty rather than the realised figures unprinted.
                    let animal = animal::animal_rows(
                        &dataset,
                        &[Trait::FITNESS],
                        Inheritance::Mendelian,
                        |row| {
                            eprintln!(
                                "{} fitness {}: animal model {} ({:.1} s)",
                                row.encoding,
                                row.scope.label(),
                                row.note_or_h2(),
                                started.elapsed().as_secs_f64()
                            )
                        },
                    );
                    let animal = match animal {
                        Ok(rows) => Some(rows),
                        Err(e) => {
                            eprintln!("warning: no animal model beside the realised h²: {e}");
                            None
                        }
                    };
                    let rows = realised::realised_rows(
                        &dataset,
                        &BootstrapConfig::default(),
                        animal.as_deref(),
                    );
                    (
                        realised::realised_table(&rows),
                        serde_json::to_value(&rows)?,
                    )
                }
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
        }
        Command::GeneticCorrelations {
            dbs,
            traits,
            generations,
            bootstrap,
            seed,
            scale,
            json,
        } => {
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
            let dataset = db::load_all(&dbs).await?;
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
        }
        Command::Traits => {
            for t in Trait::ALL {
                match t.unit() {
                    Some(u) => println!("{:<11} {u}", t.name()),
                    None => println!("{}", t.name()),
                }
            }
        }
    }
    Ok(())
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

fn report_recoveries(recoveries: &[db::Recovery]) {
    for r in recoveries {
        let problem = match (&r.problem, r.differed) {
            (Some(p), _) => format!(" ({p})"),
            (None, 0) => String::new(),
            (None, n) => format!("; {n} came out differently (bred by other operators)"),
        };
        eprintln!(
            "{}: parent shares of {} children recovered by breeding them again{problem}",
            r.run, r.recovered
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    #[test]
    fn the_command_line_is_well_formed_and_the_help_lists_the_traits() {
        Cli::command().debug_assert();
        let help = Cli::command().render_long_help().to_string();
        for t in Trait::ALL {
            assert!(help.contains(t.name()), "the help does not list {t}");
        }
    }
}
