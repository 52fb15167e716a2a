//! Commands on one robot (stored, a body file or a genome): `render`, `replay`, `export-model`.

use analysis::render;
use anyhow::bail;
use std::path::PathBuf;
use std::time::Instant;

#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("robot").required(true).args(["db", "body", "genome"])))]
pub(crate) struct RenderArgs {
    #[command(flatten)]
    robot: RobotArgs,
    /// The picture to write: .png or .svg.
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
    /// Width and height in pixels.
    #[arg(long, default_value_t = 400, value_name = "PX", value_parser = clap::value_parser!(u32).range(64..=4096))]
    size: u32,
    #[command(flatten)]
    camera: CameraArgs,
}

impl RenderArgs {
    pub(crate) async fn run(self) -> anyhow::Result<()> {
        let Self {
            robot,
            out,
            size,
            camera,
        } = self;
        let camera = camera.camera()?;
        let robot = robot.source()?;
        let (body, environment) = render::source::pictured(&robot).await?;
        let render = render::Render { camera, size };
        let scene = render::Scene::of_body_in(&body, &environment);
        render::write_picture(&scene, &render, &out)?;
        eprintln!("wrote {} ({} modules)", out.display(), body.size());
        Ok(())
    }
}

#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("robot").required(true).args(["db", "body", "genome"])))]
pub(crate) struct ReplayArgs {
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
    #[command(flatten)]
    camera: CameraArgs,
}

impl ReplayArgs {
    pub(crate) async fn run(self) -> anyhow::Result<()> {
        let Self {
            robot,
            out,
            fps,
            size,
            camera,
        } = self;
        use analysis::replay::{self, Replay, Verdict};
        use render::source::{RobotSource, Simulated};
        let camera = camera.camera()?;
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
            camera,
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
        Ok(())
    }
}

#[derive(clap::Args, Debug)]
#[command(group(clap::ArgGroup::new("robot").required(true).args(["db", "body", "genome"])))]
pub(crate) struct ExportModelArgs {
    #[command(flatten)]
    robot: RobotArgs,
    /// The folder to write the files into (it must exist).
    #[arg(long, value_name = "DIR")]
    out: PathBuf,
    /// File stem and model name (default: individual-N, or the input file's stem).
    #[arg(long, value_name = "NAME")]
    name: Option<String>,
}

impl ExportModelArgs {
    pub(crate) async fn run(self) -> anyhow::Result<()> {
        let Self { robot, out, name } = self;
        if let Some(n) = &name
            && (n.is_empty() || n.contains(['/', '\\']) || n.starts_with('.'))
        {
            bail!("--name {n:?} must be a plain file stem (no folder, not starting with a dot)");
        }
        let source = robot.source()?;
        let files = analysis::model::model_files(&source, name.as_deref()).await?;
        for path in files.write(&out)? {
            println!("wrote {}", path.display());
        }
        Ok(())
    }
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
    /// In an experiment with a list of environments (--db's, or --genome's --config), the one to
    /// simulate in and compare with (default: the list's first).
    #[arg(long, value_name = "NAME")]
    environment: Option<String>,
}
impl RobotArgs {
    fn source(self) -> anyhow::Result<render::source::RobotSource> {
        use render::source::RobotSource;
        let environment = self.environment;
        Ok(match (self.db, self.id, self.body, self.genome) {
            (Some(db), Some(id), _, _) => RobotSource::Stored {
                db,
                id,
                environment,
            },
            (_, _, Some(_), _) if environment.is_some() => bail!(
                "--environment chooses an environment of an experiment's list; a body file has none \
                 (give --db and --id, or --genome with its --config)"
            ),
            (_, _, Some(body), _) => RobotSource::Body(body),
            (_, _, _, Some(genome)) => RobotSource::Genome {
                genome,
                config: self.config,
                environment,
            },
            // clap's argument group makes one of them required.
            _ => bail!("give --db FILE --id N, --body FILE or --genome FILE"),
        })
    }
}

/// Where the camera looks from, for `render` and `replay`.
#[derive(clap::Args, Debug)]
struct CameraArgs {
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
}

impl CameraArgs {
    fn camera(&self) -> anyhow::Result<render::Camera> {
        if !(self.azimuth.is_finite() && (-90.0..=90.0).contains(&self.elevation)) {
            bail!("--azimuth must be finite and --elevation within -90 to 90 degrees");
        }
        Ok(render::Camera {
            azimuth: self.azimuth.to_radians(),
            elevation: self.elevation.to_radians(),
            projection: self.projection,
        })
    }
}
