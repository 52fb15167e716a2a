//! `worker eval`: evaluate one body or genome file here and print its traits.

use crate::cli::EvalArgs;
use crate::evaluate;
use anyhow::{Context, Result};
use robot::brain::reference_gait;
use robot::{Body, DecodeSettings, Genotype, TreeGenome};
use sim::{Evaluation, EvaluationConfig, Settings};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Exit status of a simulation that blew up (a result, but not traits).
const FAILED: u8 = 2;

/// Runs the evaluation and prints it; a failed simulation exits with status 2.
pub fn eval(args: &EvalArgs) -> Result<ExitCode> {
    let experiment = experiment(args)?;
    let (path, genome) = load(args, &experiment)?;
    let settings = settings(args, &experiment)?;
    if let (Some((file, config)), Some(_)) = (&experiment.config, &args.genome) {
        anyhow::ensure!(
            genome.encoding() == config.encoding,
            "{} is a {} genome, but {} is a {} experiment",
            path.display(),
            genome.encoding(),
            file.display(),
            config.encoding
        );
    }
    let phenotype = genome
        .decode(&experiment.decode_for(args))
        .with_context(|| format!("{} does not decode into a robot", path.display()))?;
    let (result, wall) = evaluate::run(&phenotype, &settings);
    let name = path.display().to_string();
    if args.json {
        println!("{}", to_json(&name, args, &settings, &result, wall));
    } else {
        match &result {
            Ok(e) => print!("{}", table(&name, args.seed, &settings, e, wall)),
            Err(f) => println!("{name} (seed {}): simulation failed: {f}", args.seed),
        }
    }
    Ok(match result {
        Ok(_) => ExitCode::SUCCESS,
        Err(_) => ExitCode::from(FAILED),
    })
}

/// The experiment config of `--config` and its file, if one is given.
struct Experiment {
    config: Option<(PathBuf, EvaluationConfig)>,
}

impl Experiment {
    /// How the robot decodes: the experiment's decode settings (else the defaults), `--max-modules`
    /// overriding them. A body file is not a genome: the encodings' rules (no joint on a joint) are for
    /// what variation may make, so any valid body evaluates.
    fn decode_for(&self, args: &EvalArgs) -> DecodeSettings {
        let mut settings = self
            .config
            .as_ref()
            .map_or_else(DecodeSettings::default, |(_, c)| c.decode_settings());
        if let Some(n) = args.max_modules {
            settings = settings.with_max_modules(n);
        }
        if args.body.is_some() {
            settings.allow_joint_on_joint = true;
        }
        settings
    }
}

fn experiment(args: &EvalArgs) -> Result<Experiment> {
    let Some(path) = &args.config else {
        return Ok(Experiment { config: None });
    };
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read config {}", path.display()))?;
    let config =
        EvaluationConfig::parse(&text).with_context(|| format!("in config {}", path.display()))?;
    Ok(Experiment {
        config: Some((path.clone(), config)),
    })
}

/// The genome to evaluate and the file it came from.
fn load<'a>(args: &'a EvalArgs, experiment: &Experiment) -> Result<(&'a Path, Genotype)> {
    let read = |p: &Path| {
        std::fs::read_to_string(p).with_context(|| format!("cannot read {}", p.display()))
    };
    match (&args.body, &args.genome) {
        (Some(p), _) => {
            let tree = robot::body::from_json(&read(p)?)
                .with_context(|| format!("{} is not a valid body file", p.display()))?;
            let joints = Body::build_with_limit(&tree, experiment.decode_for(args).max_modules)
                .with_context(|| format!("{} is not a valid body", p.display()))?
                .joint_count();
            let genome = TreeGenome::from_body(&tree, &reference_gait(joints))
                .with_context(|| format!("cannot give {} the reference gait", p.display()))?;
            Ok((p.as_path(), Genotype::Tree(genome)))
        }
        (None, Some(p)) => {
            let genome = Genotype::from_json(&read(p)?)
                .with_context(|| format!("{} is not a valid genome file", p.display()))?;
            Ok((p.as_path(), genome))
        }
        // clap's argument group makes one of them required.
        (None, None) => anyhow::bail!("give --body FILE or --genome FILE"),
    }
}

/// The experiment's `[sim]` settings (else the defaults), each given flag overriding its setting.
fn settings(args: &EvalArgs, experiment: &Experiment) -> Result<Settings> {
    let d = experiment
        .config
        .as_ref()
        .map_or_else(Settings::default, |(_, c)| c.sim.clone());
    let s = Settings {
        duration: args.duration.unwrap_or(d.duration),
        timestep: args.timestep.unwrap_or(d.timestep),
        control_rate: args.control_rate.unwrap_or(d.control_rate),
        sample_rate: args.sample_rate.unwrap_or(d.sample_rate),
        record_trajectory: args.trajectory,
        ..d
    };
    s.validate().context("invalid simulation settings")?;
    Ok(s)
}

fn to_json(
    name: &str,
    args: &EvalArgs,
    settings: &Settings,
    result: &Result<Evaluation, sim::SimFailure>,
    wall: f64,
) -> serde_json::Value {
    let mut out = serde_json::json!({
        "input": name,
        "seed": args.seed,
        "settings": settings,
        "wall_seconds": wall,
    });
    match result {
        Ok(e) => {
            out["status"] = "ok".into();
            out["traits"] = serde_json::to_value(&e.traits).unwrap_or_default();
            if args.trajectory {
                out["trajectory"] = serde_json::to_value(&e.trajectory).unwrap_or_default();
            }
        }
        Err(f) => {
            out["status"] = "failed".into();
            out["failure"] = f.to_string().into();
        }
    }
    out
}

fn table(name: &str, seed: u64, settings: &Settings, e: &Evaluation, wall: f64) -> String {
    let m = &e.traits.morphology;
    let rows: [(&str, String); 12] = [
        ("size", m.size.to_string()),
        ("joints", m.joints.to_string()),
        ("bricks", m.bricks.to_string()),
        (
            "extent",
            format!("{} x {} x {}", m.extent[0], m.extent[1], m.extent[2]),
        ),
        ("proportion", format!("{:.4}", m.proportion)),
        ("coverage", format!("{:.4}", m.coverage)),
        ("limbs", format!("{:.4}", m.limbs)),
        ("symmetry", format!("{:.4}", m.symmetry)),
        ("branching", format!("{:.4}", m.branching)),
        ("speed", format!("{:.4} cm/s", e.traits.speed)),
        ("balance", format!("{:.4}", e.traits.balance)),
        (
            "real time",
            format!("{:.1}x", settings.duration / wall.max(1e-9)),
        ),
    ];
    let mut s = format!(
        "{name} (seed {seed}): {} s simulated in {wall:.3} s, step {:.6} s\n",
        settings.duration, settings.timestep
    );
    for (k, v) in rows {
        s.push_str(&format!("  {k:<11} {v}\n"));
    }
    s
}
