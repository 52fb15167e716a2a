//! Synthetic heredity databases for tests and visual checks, written through the lineage crate's write API
//! (the master's own) but without the master.
//!
//! Each individual carries hidden breeding values; a child's are its parents' mean plus mutation, and every
//! trait is a function of them plus noise, so traits are heritable to a degree set by the noise. Parents are
//! chosen by size-2 tournaments on fitness (= speed), as in the paper.
#![allow(dead_code)]

use lineage::{EvalRecord, Failure, FailureCode, NewExperiment, NewIndividual, Store};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha12Rng;
use robot::Morphology;
use sim::FitnessTrait;
use std::path::Path;

/// Number of hidden breeding values per individual.
const GENES: usize = 6;

/// What to generate.
#[derive(Debug, Clone)]
pub struct Spec {
    /// Experiment name.
    pub name: String,
    /// Encoding name.
    pub encoding: String,
    /// Runs.
    pub runs: u32,
    /// Individuals per generation.
    pub population: u32,
    /// Generations.
    pub generations: u32,
    /// Seed.
    pub seed: u64,
    /// Probability that an evaluation fails.
    pub fail_rate: f64,
    /// Standard deviation of the mutation of breeding values.
    pub mutation: f64,
    /// Standard deviation of the non-heritable noise on every trait.
    pub noise: f64,
}

impl Spec {
    /// A small tree-like experiment.
    pub fn tree(runs: u32) -> Spec {
        Spec {
            name: "synthetic-tree".into(),
            encoding: "tree".into(),
            runs,
            population: 24,
            generations: 10,
            seed: 7,
            fail_rate: 0.03,
            mutation: 0.25,
            noise: 0.4,
        }
    }

    /// A small experiment with less heritable traits, labelled as the L-system encoding.
    pub fn lsystem(runs: u32) -> Spec {
        Spec {
            name: "synthetic-lsystem".into(),
            encoding: "lsystem".into(),
            runs,
            population: 24,
            generations: 10,
            seed: 11,
            fail_rate: 0.05,
            mutation: 0.6,
            noise: 0.8,
        }
    }
}

/// Creates a database with the schema and returns its writer.
pub async fn create(path: &Path) -> Store {
    Store::open(path).await.expect("create database")
}

/// Writes every run of every spec into a new database at `path`.
pub async fn write_database(path: &Path, specs: &[Spec]) {
    let store = create(path).await;
    for spec in specs {
        for run in 0..spec.runs {
            let mut r = SyntheticRun::start(&store, spec, run).await;
            for _ in 0..spec.generations {
                r.insert_next_generation(&store).await;
                r.evaluate(&store).await;
            }
            r.finish(&store).await;
        }
    }
    store.close().await.expect("checkpoint");
}

fn normal(rng: &mut ChaCha12Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

fn sigmoid(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

/// Breeding values of a newborn with its parents' ids.
type Birth = ([f64; GENES], Option<(i64, i64)>);

/// One member of the current generation.
#[derive(Debug, Clone)]
struct Member {
    id: i64,
    genes: [f64; GENES],
    fitness: Option<f64>,
}

fn phenotype(g: &[f64; GENES], noise: f64, rng: &mut ChaCha12Rng) -> sim::Traits {
    let mut e = || noise * normal(rng);
    let size = (6.0 + 3.0 * g[0] + 2.0 * e()).round().clamp(1.0, 30.0) as i64;
    let joint_share = sigmoid(g[1] + e());
    let joints = ((size - 1) as f64 * joint_share * 0.6).round() as i64;
    let bricks = size - 1 - joints;
    let side = (size as f64).sqrt();
    let ex = (side * (1.0 + 0.5 * sigmoid(g[2] + e())))
        .round()
        .clamp(1.0, size as f64) as i64;
    let ey = (side * (1.0 + 0.5 * sigmoid(-g[2] + e())))
        .round()
        .clamp(1.0, size as f64) as i64;
    let ez = if g[3] + e() > 1.0 && size > 3 { 2 } else { 1 };
    let speed = (2.0 + 1.2 * g[1] + 0.6 * g[0] + 1.5 * e()).max(0.0);
    let balance = sigmoid(2.0 - 0.6 * g[1] + e());
    let count = |v: i64| v as u32;
    sim::Traits {
        morphology: Morphology {
            size: count(size),
            joints: count(joints),
            bricks: count(bricks),
            extent: [count(ex), count(ey), count(ez)],
            proportion: ex.min(ey) as f64 / ex.max(ey) as f64,
            coverage: (size as f64 / (ex * ey * ez) as f64).min(1.0),
            limbs: sigmoid(g[4] + e()),
            symmetry: sigmoid(g[5] + e()),
            branching: 0.5 * sigmoid(g[4] - g[5] + e()),
        },
        speed,
        balance,
    }
}

/// A run being written generation by generation, like the master does: each generation's individuals in one
/// transaction before evaluation, their results in another.
pub struct SyntheticRun {
    spec: Spec,
    /// Row id of the experiment.
    pub experiment_id: i64,
    rng: ChaCha12Rng,
    next_generation: u32,
    current: Vec<Member>,
}

impl SyntheticRun {
    /// Inserts the experiment row.
    pub async fn start(store: &Store, spec: &Spec, run: u32) -> SyntheticRun {
        let seed = spec
            .seed
            .wrapping_mul(1_000_003)
            .wrapping_add(u64::from(run));
        let experiment_id = store
            .create_experiment(&NewExperiment {
                name: &spec.name,
                encoding: &spec.encoding,
                run,
                runs: spec.runs,
                seed,
                population_size: spec.population,
                generations: spec.generations,
                fitness: FitnessTrait::speed(),
                config_text: &format!("# synthetic\nname = \"{}\"\n", spec.name),
                config_json: "{}",
                engine: "synthetic",
            })
            .await
            .expect("experiment");
        SyntheticRun {
            spec: spec.clone(),
            experiment_id,
            rng: ChaCha12Rng::seed_from_u64(seed),
            next_generation: 0,
            current: Vec::new(),
        }
    }

    fn tournament(&mut self, exclude: Option<usize>) -> usize {
        let n = self.current.len();
        let mut draw = || loop {
            let k = self.rng.random_range(0..n);
            if Some(k) != exclude {
                return k;
            }
        };
        let (a, b) = (draw(), draw());
        let f = |k: usize| self.current[k].fitness.unwrap_or(f64::NEG_INFINITY);
        if f(b) > f(a) { b } else { a }
    }

    /// Writes the next generation (pending) in one transaction; returns its ids.
    pub async fn insert_next_generation(&mut self, store: &Store) -> Vec<i64> {
        let g = self.next_generation;
        let mut born: Vec<Birth> = Vec::new();
        for _ in 0..self.spec.population {
            if g == 0 {
                let mut genes = [0.0; GENES];
                genes.iter_mut().for_each(|x| *x = normal(&mut self.rng));
                born.push((genes, None));
            } else {
                let a = self.tournament(None);
                let b = self.tournament(Some(a));
                let (pa, pb) = (&self.current[a], &self.current[b]);
                let mut genes = [0.0; GENES];
                for (k, x) in genes.iter_mut().enumerate() {
                    *x = (pa.genes[k] + pb.genes[k]) / 2.0;
                }
                let parents = (pa.id, pb.id);
                for x in genes.iter_mut() {
                    *x += self.spec.mutation * normal(&mut self.rng);
                }
                born.push((genes, Some(parents)));
            }
        }
        let rows: Vec<NewIndividual> = born
            .iter()
            .enumerate()
            .map(|(position, (_, parents))| NewIndividual {
                position: position as u32,
                parents: *parents,
                genotype: Vec::new(),
                genotype_json: "{}".into(),
                eval_seed: position as u64,
                shares: None,
            })
            .collect();
        let ids = store
            .insert_generation(self.experiment_id, g, None, &rows)
            .await
            .expect("generation");
        self.current = born
            .into_iter()
            .zip(&ids)
            .map(|((genes, _), &id)| Member {
                id,
                genes,
                fitness: None,
            })
            .collect();
        self.next_generation += 1;
        ids
    }

    /// Evaluates the current generation and stores the results in one transaction.
    pub async fn evaluate(&mut self, store: &Store) {
        let mut records = Vec::with_capacity(self.current.len());
        for k in 0..self.current.len() {
            let failed = self.rng.random_bool(self.spec.fail_rate);
            let t = phenotype(&self.current[k].genes, self.spec.noise, &mut self.rng);
            let id = self.current[k].id;
            let outcome = if failed {
                self.current[k].fitness = None;
                Err(Failure {
                    code: FailureCode::Simulation,
                    message: "synthetic failure".into(),
                })
            } else {
                self.current[k].fitness = Some(t.speed);
                Ok(t)
            };
            records.push(EvalRecord {
                id,
                fitness: outcome.as_ref().ok().map(|t| FitnessTrait::speed().of(t)),
                outcome,
                attempts: 1,
                worker: Some("synthetic".into()),
                wall_seconds: Some(0.5),
                environments: Vec::new(),
            });
        }
        store.record_results(&records).await.expect("results");
        store
            .complete_generation(self.experiment_id, self.next_generation - 1, 1.0)
            .await
            .expect("complete");
    }

    /// Marks the run finished.
    pub async fn finish(&self, store: &Store) {
        store
            .finish_experiment(self.experiment_id)
            .await
            .expect("finish");
    }
}
