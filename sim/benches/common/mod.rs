//! What the sim benches share: reference bodies, random genotypes, engine options from the command line.

#![allow(dead_code)]

use robot::brain::{Brain, Phenotype, reference_gait};
use robot::rng::{Purpose, stream};
use robot::{Body, TreeGenome, TreeParams};
use sim::{JointModel, Physics, Settings};

/// The four reference bodies, by name.
pub const REFERENCE_BODIES: [&str; 4] = ["spider", "ant", "gecko", "snake"];

/// A reference body from `bodies/` with the fixed gait of `robot::brain::reference_gait`.
pub fn reference(name: &str) -> Phenotype {
    let path = format!("{}/../bodies/{name}.json", env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| panic!("{path}: {e}"));
    let tree = robot::body::from_json(&text).unwrap_or_else(|e| panic!("{path}: {e}"));
    let body = Body::build(&tree).unwrap_or_else(|e| panic!("{path}: {e}"));
    let joints = body.joint_count();
    Phenotype {
        body,
        brain: Brain::Oscillators(reference_gait(joints)),
    }
}

/// Random tree individual `id` of generation 0 for experiment seed `seed`, as evolution would draw it.
pub fn random_individual(seed: u64, id: u64, params: &TreeParams) -> Phenotype {
    let mut rng = stream(seed, Purpose::Genesis, 0, id);
    let genome = TreeGenome::random(params, &mut rng);
    genome
        .decode(params.max_modules)
        .unwrap_or_else(|e| panic!("random genotype {id} does not decode: {e}"))
}

/// The engine options in one line, for a bench's header.
pub fn describe(physics: &Physics) -> String {
    let text = format!(
        "{:?} joints, {} solver iterations x {} PGS, friction in bias pass {}, length unit {}, prediction {} m, \
         soft CCD {} m, armature {} kg m^2, motor damping {} N m s/rad, contact recycling {}, ground stiffness {} Hz, mass matrix every substep {}",
        physics.joints,
        physics.solver_iterations,
        physics.pgs_iterations,
        physics.friction_in_bias_pass,
        physics.length_unit,
        physics.prediction_distance,
        physics.soft_ccd,
        physics.armature,
        physics.motor_damping,
        physics.contact_recycling,
        physics.ground_stiffness_hz,
        physics.mass_matrix_every_substep,
    );
    // Only options away from their first value are named, so that reference speeds cached before the
    // options existed keep their keys.
    let mut text = text;
    if physics.stabilization_iterations != 1 {
        text += &format!(", rigid sweeps {}", physics.stabilization_iterations);
    }
    if physics.symmetric_sweeps {
        text += ", symmetric sweeps";
    }
    if !physics.free_acceleration_every_substep {
        text += ", free acceleration once per step";
    }
    if !physics.implicit_coriolis {
        text += ", explicit coriolis";
    }
    text
}

/// Command-line options of a bench: `--key value` pairs after `cargo bench ... --`.
pub struct Options {
    args: Vec<String>,
}

impl Options {
    /// The options of this process.
    pub fn from_env() -> Options {
        Options {
            args: std::env::args().skip(1).collect(),
        }
    }

    /// The value after `--name`, parsed.
    pub fn get<T: std::str::FromStr>(&self, name: &str) -> Option<T> {
        let flag = format!("--{name}");
        let i = self.args.iter().position(|a| *a == flag)?;
        let v = self.args.get(i + 1)?;
        Some(
            v.parse()
                .unwrap_or_else(|_| panic!("bad value {v:?} for {flag}")),
        )
    }

    /// Engine options: `--joints impulse|multibody`, `--iters N`, `--pgs N`, `--rigid-sweeps N`, `--symmetric-sweeps true|false`,
    /// `--friction-in-bias true|false`, `--mass-matrix-every-substep true|false`,
    /// `--free-acceleration-every-substep true|false`, `--implicit-coriolis true|false`,
    /// `--length-unit L`, `--prediction M`, `--soft-ccd M`, `--armature I`, `--self-collisions true|false`, `--sleep true|false`.
    pub fn physics(&self) -> Physics {
        let d = Physics::default();
        let joints = match self.get::<String>("joints").as_deref() {
            None => d.joints,
            Some("impulse") => JointModel::Impulse,
            Some("multibody") => JointModel::Multibody,
            Some(other) => panic!("--joints {other}: expected impulse or multibody"),
        };
        Physics {
            joints,
            solver_iterations: self.get("iters").unwrap_or(d.solver_iterations),
            pgs_iterations: self.get("pgs").unwrap_or(d.pgs_iterations),
            stabilization_iterations: self
                .get("rigid-sweeps")
                .unwrap_or(d.stabilization_iterations),
            friction_in_bias_pass: self
                .get("friction-in-bias")
                .unwrap_or(d.friction_in_bias_pass),
            length_unit: self.get("length-unit").unwrap_or(d.length_unit),
            prediction_distance: self.get("prediction").unwrap_or(d.prediction_distance),
            soft_ccd: self.get("soft-ccd").unwrap_or(d.soft_ccd),
            armature: self.get("armature").unwrap_or(d.armature),
            motor_damping: self.get("motor-damping").unwrap_or(d.motor_damping),
            contact_recycling: self.get("recycling").unwrap_or(d.contact_recycling),
            mass_matrix_every_substep: self
                .get("mass-matrix-every-substep")
                .unwrap_or(d.mass_matrix_every_substep),
            symmetric_sweeps: self.get("symmetric-sweeps").unwrap_or(d.symmetric_sweeps),
            free_acceleration_every_substep: self
                .get("free-acceleration-every-substep")
                .unwrap_or(d.free_acceleration_every_substep),
            implicit_coriolis: self.get("implicit-coriolis").unwrap_or(d.implicit_coriolis),
            ground_stiffness_hz: self.get("ground-hz").unwrap_or(d.ground_stiffness_hz),
            self_collisions: self.get("self-collisions").unwrap_or(d.self_collisions),
            sleeping: self.get("sleep").unwrap_or(d.sleeping),
        }
    }

    /// Settings: the defaults, with `--hz F` setting the step to 1/F s, `--duration S` and `--environment
    /// flat|slope|rough|steps` (one of [`ENVIRONMENTS`]).
    pub fn settings(&self) -> Settings {
        let d = Settings::default();
        Settings {
            timestep: self.get::<f64>("hz").map_or(d.timestep, |hz| 1.0 / hz),
            duration: self.get("duration").unwrap_or(d.duration),
            environment: self
                .get::<String>("environment")
                .map_or(d.environment, |name| environment(&name).1),
            ..d
        }
    }
}

/// The grounds the benches compare, by option name, with a label: flat, and one of each other kind at the
/// setting of `experiments/gxe-study.toml` (steps, not in that study, at a moderate one).
pub const ENVIRONMENTS: [&str; 4] = ["flat", "slope", "rough", "steps"];

/// The environment of [`ENVIRONMENTS`] called `name`, with its label.
pub fn environment(name: &str) -> (&'static str, sim::Environment) {
    use sim::{Environment, Ground};
    let on = |ground| Environment {
        ground,
        ..Environment::default()
    };
    match name {
        "flat" => ("flat", Environment::default()),
        "slope" => (
            "slope 10°",
            on(Ground::Slope {
                angle: 10.0,
                direction: 0.0,
            }),
        ),
        "rough" => (
            "rough, 3 cm bumps 0.5 m apart",
            on(Ground::Rough {
                amplitude: 0.03,
                wavelength: 0.5,
                seed: 1,
            }),
        ),
        "steps" => (
            "steps 2 cm high, 0.3 m deep",
            on(Ground::Steps {
                height: 0.02,
                depth: 0.3,
            }),
        ),
        other => panic!(
            "--environment {other}: expected one of {}",
            ENVIRONMENTS.join(", ")
        ),
    }
}

/// Spearman's rank correlation of paired samples (ties get their mean rank).
pub fn spearman(a: &[f64], b: &[f64]) -> f64 {
    pearson(&ranks(a), &ranks(b))
}

fn ranks(v: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..v.len()).collect();
    order.sort_by(|&i, &j| v[i].total_cmp(&v[j]));
    let mut r = vec![0.0; v.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && v[order[j + 1]] == v[order[i]] {
            j += 1;
        }
        let mean = (i + j) as f64 / 2.0 + 1.0;
        for &k in &order[i..=j] {
            r[k] = mean;
        }
        i = j + 1;
    }
    r
}

fn pearson(a: &[f64], b: &[f64]) -> f64 {
    let n = a.len() as f64;
    let (ma, mb) = (a.iter().sum::<f64>() / n, b.iter().sum::<f64>() / n);
    let cov: f64 = a.iter().zip(b).map(|(x, y)| (x - ma) * (y - mb)).sum();
    let va: f64 = a.iter().map(|x| (x - ma).powi(2)).sum();
    let vb: f64 = b.iter().map(|y| (y - mb).powi(2)).sum();
    cov / (va * vb).sqrt()
}

/// Median of a sample (NaN for an empty one).
pub fn median(v: &[f64]) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    let n = s.len();
    if n % 2 == 1 {
        s[n / 2]
    } else {
        (s[n / 2 - 1] + s[n / 2]) / 2.0
    }
}

/// Runs `f` over `0..n` on `threads` threads, results in index order (each item is independent).
pub fn par_map<T: Send>(n: usize, threads: usize, f: impl Fn(usize) -> T + Sync) -> Vec<T> {
    let next = std::sync::atomic::AtomicUsize::new(0);
    let mut out: Vec<Option<T>> = (0..n).map(|_| None).collect();
    let slots = std::sync::Mutex::new(&mut out);
    std::thread::scope(|s| {
        for _ in 0..threads.max(1) {
            s.spawn(|| {
                loop {
                    let i = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                    if i >= n {
                        break;
                    }
                    let r = f(i);
                    slots.lock().unwrap()[i] = Some(r);
                }
            });
        }
    });
    out.into_iter().map(|r| r.unwrap()).collect()
}

/// The most modules an evolved body of the fixture may have (the paper's cap).
pub const FIXTURE_MAX_MODULES: usize = 50;

/// The evolved fixture of one encoding (`"tree"` or `"lsystem"`): the last generation of a paper-setup run
/// (`sim/benches/fixtures/README.md`), as (name, phenotype) pairs driven by their own genes.
pub fn evolved(encoding: &str) -> Vec<(String, Phenotype)> {
    fixture(&format!("evolved-{encoding}.jsonl"), encoding)
}

/// The robots of one fixture file of `benches/fixtures/`: JSON lines with `id` and `genotype` (and
/// `encoding`, else `encoding`), named `encoding-id`, decoded with the paper's 50-module cap.
pub fn fixture(file: &str, encoding: &str) -> Vec<(String, Phenotype)> {
    let settings = robot::DecodeSettings {
        max_modules: FIXTURE_MAX_MODULES,
        // The fixture was evolved before the tree encoding forbade a joint on a joint; its bodies are a
        // record of what selection found, so they are read as they were made.
        allow_joint_on_joint: true,
        ..robot::DecodeSettings::default()
    };
    fixture_rows(file, &settings)
        .into_iter()
        .map(|(row, phenotype)| {
            let encoding = row["encoding"].as_str().unwrap_or(encoding);
            (format!("{encoding}-{}", row["id"]), phenotype)
        })
        .collect()
}

/// Where file `file` of `benches/fixtures/` is.
pub fn fixture_path(file: &str) -> std::path::PathBuf {
    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("benches/fixtures")
        .join(file)
}

/// Every JSON line of fixture file `file` of `benches/fixtures/` with its `genotype` decoded by `settings`.
pub fn fixture_rows(
    file: &str,
    settings: &robot::DecodeSettings,
) -> Vec<(serde_json::Value, Phenotype)> {
    let file = fixture_path(file);
    let path = file.display();
    let text = std::fs::read_to_string(&file).unwrap_or_else(|e| panic!("{path}: {e}"));
    text.lines()
        .enumerate()
        .map(|(line, row)| {
            let at = || format!("{path}:{}", line + 1);
            let row: serde_json::Value =
                serde_json::from_str(row).unwrap_or_else(|e| panic!("{}: {e}", at()));
            let genotype = robot::Genotype::from_json(&row["genotype"].to_string())
                .unwrap_or_else(|e| panic!("{}: {e}", at()));
            let phenotype = genotype
                .decode(settings)
                .unwrap_or_else(|e| panic!("{}: {e}", at()));
            (row, phenotype)
        })
        .collect()
}

/// CPU time this thread has run (s), from /proc/thread-self/schedstat (nanoseconds on the CPU); `None`
/// where Linux does not report it.
pub fn thread_cpu_seconds() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    let ns: u64 = text.split_whitespace().next()?.parse().ok()?;
    Some(ns as f64 * 1e-9)
}

/// Runs `f` and returns its result with the CPU seconds of this thread it took (wall seconds where the
/// CPU time is not reported), so that other work on a shared machine does not count.
pub fn cpu_timed<T>(f: impl FnOnce() -> T) -> (T, f64) {
    let (wall, cpu) = (std::time::Instant::now(), thread_cpu_seconds());
    let r = f();
    let elapsed = wall.elapsed().as_secs_f64();
    let t = match (cpu, thread_cpu_seconds()) {
        (Some(a), Some(b)) => b - a,
        _ => elapsed,
    };
    (r, t)
}

/// A gait of the reference bodies: every joint at one period and amplitude, joint `i` lagging `i * lag` periods.
#[derive(Debug, Clone, Copy)]
pub struct Gait {
    /// Short name for tables.
    pub name: &'static str,
    /// Period (s).
    pub period: f64,
    /// Phase lag between consecutive joints (periods).
    pub lag: f64,
    /// Share of the joint range.
    pub amplitude: f64,
}

/// The gaits the fidelity gate drives the reference bodies with: the reference wave first, then other lags,
/// periods and amplitudes, and every joint in phase.
pub const GAITS: [Gait; 7] = [
    Gait {
        name: "wave",
        period: 1.0,
        lag: 0.25,
        amplitude: 1.0,
    },
    Gait {
        name: "lag-1/8",
        period: 1.0,
        lag: 0.125,
        amplitude: 1.0,
    },
    Gait {
        name: "lag-1/2",
        period: 1.0,
        lag: 0.5,
        amplitude: 1.0,
    },
    Gait {
        name: "in-phase",
        period: 1.0,
        lag: 0.0,
        amplitude: 1.0,
    },
    Gait {
        name: "fast",
        period: 0.5,
        lag: 0.25,
        amplitude: 1.0,
    },
    Gait {
        name: "slow",
        period: 2.0,
        lag: 0.25,
        amplitude: 1.0,
    },
    Gait {
        name: "half",
        period: 1.0,
        lag: 0.25,
        amplitude: 0.5,
    },
];

/// Reference body `name` driven by `gait`.
pub fn with_gait(name: &str, gait: &Gait) -> Phenotype {
    let mut p = reference(name);
    let joints = p.body.joint_count();
    p.brain = Brain::Oscillators(
        (0..joints)
            .map(|i| robot::brain::Oscillator {
                period: gait.period,
                phase: (i as f64 * gait.lag).fract(),
                amplitude: gait.amplitude,
            })
            .collect(),
    );
    p
}

/// How the reference sweeps its constraints (`--reference-solve`).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ReferenceSolve {
    /// Forwards only, then rapier's one rigid sweep (rapier's own solve).
    Forward,
    /// Every other sweep backwards and every sweep soft (`symmetric_sweeps`, no rigid sweep), so that a
    /// candidate with that solve is judged against its own step-to-zero limit. It has none: without the
    /// rigid sweep speeds keep changing as the step shrinks (docs/fidelity.md, "Symmetric sweeps").
    Symmetric,
}

impl std::str::FromStr for ReferenceSolve {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "forward" => Ok(ReferenceSolve::Forward),
            "symmetric" => Ok(ReferenceSolve::Symmetric),
            other => Err(format!("{other}: expected forward or symmetric")),
        }
    }
}

/// The reference engine: rapier's multibody solved without approximation (the mass matrix assembled at
/// every substep, 2 substeps of 4 sweeps per step, and the sweeps of `solve`); only the step makes it
/// converge. Spelled out, so that a change of the defaults does not change it.
pub fn reference_physics(solve: ReferenceSolve) -> Physics {
    let symmetric = solve == ReferenceSolve::Symmetric;
    Physics {
        solver_iterations: 2,
        pgs_iterations: 4,
        stabilization_iterations: if symmetric { 0 } else { 1 },
        symmetric_sweeps: symmetric,
        mass_matrix_every_substep: true,
        free_acceleration_every_substep: true,
        implicit_coriolis: true,
        ..Physics::default()
    }
}

/// The 2.5 and 97.5 percentiles of `statistic` over 1,000 resamples of `which` with replacement (a fixed
/// xorshift stream, so the interval is the same on every run).
pub fn bootstrap(which: &[usize], statistic: impl Fn(&[usize]) -> f64) -> (f64, f64) {
    let mut state = 0x9e37_79b9_7f4a_7c15_u64;
    let mut next = || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        state
    };
    let mut values: Vec<f64> = (0..1000)
        .map(|_| {
            let sample: Vec<usize> = (0..which.len())
                .map(|_| which[(next() % which.len() as u64) as usize])
                .collect();
            statistic(&sample)
        })
        .filter(|v| v.is_finite())
        .collect();
    values.sort_by(f64::total_cmp);
    if values.is_empty() {
        return (f64::NAN, f64::NAN);
    }
    let at = |q: f64| values[((values.len() - 1) as f64 * q).round() as usize];
    (at(0.025), at(0.975))
}

/// A fingerprint of a robot's body and brain (FNV-1a over its debug form), so that a cached reference
/// speed is never used for another robot of the same name (random robots change with the growth rules).
pub fn fingerprint(p: &Phenotype) -> u64 {
    format!("{p:?}")
        .bytes()
        .fold(0xcbf2_9ce4_8422_2325, |h, b| {
            (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
        })
}

/// The file stem of robot `name` among exported models: `/` becomes `-`.
pub fn model_stem(name: &str) -> String {
    name.replace('/', "-")
}

/// Writes `phenotype` as `DIR/STEM.xml` (MJCF) and `DIR/STEM.gait.csv` ([`sim::export`]) with `settings`
/// and the default engine parameters, for the MuJoCo side of the cross-engine bench
/// (`benches/mujoco/cross_engine.py`).
pub fn export_model(dir: &std::path::Path, name: &str, phenotype: &Phenotype, settings: &Settings) {
    use sim::export::{Gait, ModelOptions, mjcf};
    let stem = model_stem(name);
    let provenance = format!(
        "Written by a sim bench (engine {}) for robot {name}",
        sim::ENGINE
    );
    let options = ModelOptions {
        name: stem.clone(),
        provenance: provenance.clone(),
        settings: settings.clone(),
        physics: Physics::default(),
    };
    let gait = Gait::of(phenotype, settings).unwrap_or_else(|e| panic!("{name}: {e}"));
    let write = |file: String, text: String| {
        let path = dir.join(file);
        std::fs::write(&path, text).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    };
    write(format!("{stem}.xml"), mjcf(&phenotype.body, &options));
    write(format!("{stem}.gait.csv"), gait.to_csv(&provenance));
}

/// Writes every robot of a bench's sample with [`export_model`] into `dir` (made if missing), when the
/// bench was given `--export-models DIR`.
pub fn export_models<'a>(
    dir: Option<String>,
    robots: impl Iterator<Item = (String, &'a Phenotype)>,
    settings: &Settings,
) {
    let Some(dir) = dir else { return };
    let dir = std::path::PathBuf::from(dir);
    std::fs::create_dir_all(&dir).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
    let mut n = 0;
    for (name, phenotype) in robots {
        export_model(&dir, &name, phenotype, settings);
        n += 1;
    }
    println!(
        "  wrote {n} robots' MJCF models and gaits to {}",
        dir.display()
    );
}
