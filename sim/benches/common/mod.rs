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
    format!(
        "{:?} joints, {} solver iterations x {} PGS, friction in bias pass {}, length unit {}, prediction {} m, \
         soft CCD {} m, armature {} kg m^2",
        physics.joints,
        physics.solver_iterations,
        physics.pgs_iterations,
        physics.friction_in_bias_pass,
        physics.length_unit,
        physics.prediction_distance,
        physics.soft_ccd,
        physics.armature,
    )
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

    /// Engine options: `--joints impulse|multibody`, `--iters N`, `--pgs N`, `--friction-in-bias true|false`,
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
            friction_in_bias_pass: self
                .get("friction-in-bias")
                .unwrap_or(d.friction_in_bias_pass),
            length_unit: self.get("length-unit").unwrap_or(d.length_unit),
            prediction_distance: self.get("prediction").unwrap_or(d.prediction_distance),
            soft_ccd: self.get("soft-ccd").unwrap_or(d.soft_ccd),
            armature: self.get("armature").unwrap_or(d.armature),
            self_collisions: self.get("self-collisions").unwrap_or(d.self_collisions),
            sleeping: self.get("sleep").unwrap_or(d.sleeping),
        }
    }

    /// Settings: the defaults, with `--hz F` setting the step to 1/F s and `--duration S`.
    pub fn settings(&self) -> Settings {
        let d = Settings::default();
        Settings {
            timestep: self.get::<f64>("hz").map_or(d.timestep, |hz| 1.0 / hz),
            duration: self.get("duration").unwrap_or(d.duration),
            ..d
        }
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
