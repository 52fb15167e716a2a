//! Synthetic heredity databases for tests and visual checks, written with the master's own schema
//! (master/migrations/0001_initial.sql is executed as is) but without the master.
//!
//! Each individual carries hidden breeding values; a child's are its parents' mean plus mutation, and every
//! trait is a function of them plus noise, so traits are heritable to a degree set by the noise. Parents are
//! chosen by size-2 tournaments on fitness (= speed), as in the paper.
#![allow(dead_code)]

use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha12Rng;
use sqlx::sqlite::{SqliteConnectOptions, SqliteJournalMode, SqlitePoolOptions};
use sqlx::{QueryBuilder, SqlitePool};
use std::path::Path;

/// The schema, from the master: the source of truth.
pub const MIGRATION: &str = include_str!("../../../master/migrations/0001_initial.sql");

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

/// Creates a database with the schema and returns a writing pool.
pub async fn create(path: &Path) -> SqlitePool {
    let options = SqliteConnectOptions::new()
        .filename(path)
        .create_if_missing(true)
        .journal_mode(SqliteJournalMode::Wal)
        .busy_timeout(std::time::Duration::from_secs(10));
    let pool = SqlitePoolOptions::new()
        .max_connections(1)
        .connect_with(options)
        .await
        .expect("create database");
    sqlx::raw_sql(MIGRATION)
        .execute(&pool)
        .await
        .expect("schema");
    pool
}

/// Writes every run of every spec into a new database at `path`.
pub async fn write_database(path: &Path, specs: &[Spec]) {
    let pool = create(path).await;
    for spec in specs {
        for run in 0..spec.runs {
            let mut r = SyntheticRun::start(&pool, spec, run).await;
            for _ in 0..spec.generations {
                r.insert_next_generation(&pool).await;
                r.evaluate(&pool).await;
            }
            r.finish(&pool).await;
        }
    }
    sqlx::query("PRAGMA wal_checkpoint(TRUNCATE)")
        .execute(&pool)
        .await
        .expect("checkpoint");
    pool.close().await;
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

/// Traits of one evaluated individual, in the column order of the schema.
#[derive(Debug, Clone, Copy)]
pub struct Traits {
    /// speed (also the fitness).
    pub speed: f64,
    /// balance.
    pub balance: f64,
    /// size.
    pub size: i64,
    /// joints.
    pub joints: i64,
    /// bricks.
    pub bricks: i64,
    /// extents.
    pub extent: [i64; 3],
    /// proportion.
    pub proportion: f64,
    /// coverage.
    pub coverage: f64,
    /// limbs.
    pub limbs: f64,
    /// symmetry.
    pub symmetry: f64,
    /// branching.
    pub branching: f64,
}

fn phenotype(g: &[f64; GENES], noise: f64, rng: &mut ChaCha12Rng) -> Traits {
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
    Traits {
        speed,
        balance: sigmoid(2.0 - 0.6 * g[1] + e()),
        size,
        joints,
        bricks,
        extent: [ex, ey, ez],
        proportion: ex.min(ey) as f64 / ex.max(ey) as f64,
        coverage: (size as f64 / (ex * ey * ez) as f64).min(1.0),
        limbs: sigmoid(g[4] + e()),
        symmetry: sigmoid(g[5] + e()),
        branching: 0.5 * sigmoid(g[4] - g[5] + e()),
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
    pub async fn start(pool: &SqlitePool, spec: &Spec, run: u32) -> SyntheticRun {
        let seed = spec
            .seed
            .wrapping_mul(1_000_003)
            .wrapping_add(u64::from(run));
        let experiment_id = sqlx::query(
            "INSERT INTO experiments (name, encoding, run, runs, seed, population_size, generations, config,
                                      config_json, code_version, created_at)
             VALUES (?, ?, ?, ?, ?, ?, ?, '', '{}', 'synthetic', '2026-01-01T00:00:00Z')",
        )
        .bind(&spec.name)
        .bind(&spec.encoding)
        .bind(run)
        .bind(spec.runs)
        .bind(seed as i64)
        .bind(spec.population)
        .bind(spec.generations)
        .execute(pool)
        .await
        .expect("experiment")
        .last_insert_rowid();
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
    pub async fn insert_next_generation(&mut self, pool: &SqlitePool) -> Vec<i64> {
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
        let mut tx = pool.begin().await.expect("begin");
        sqlx::query(
            "INSERT INTO generations (experiment_id, generation, created_at) VALUES (?, ?, '2026-01-01T00:00:00Z')",
        )
        .bind(self.experiment_id)
        .bind(g)
        .execute(&mut *tx)
        .await
        .expect("generation");
        let mut q = QueryBuilder::new(
            "INSERT INTO individuals (experiment_id, generation, position, parent1_id, parent2_id, genotype,
                                      genotype_json, eval_seed) ",
        );
        q.push_values(
            born.iter().enumerate(),
            |mut b, (position, (_, parents))| {
                b.push_bind(self.experiment_id)
                    .push_bind(g)
                    .push_bind(position as i64)
                    .push_bind(parents.map(|p| p.0))
                    .push_bind(parents.map(|p| p.1))
                    .push_bind(Vec::<u8>::new())
                    .push_bind("{}")
                    .push_bind(position as i64);
            },
        );
        q.push(" RETURNING id");
        let ids: Vec<i64> = q
            .build_query_scalar()
            .fetch_all(&mut *tx)
            .await
            .expect("individuals");
        tx.commit().await.expect("commit");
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
    pub async fn evaluate(&mut self, pool: &SqlitePool) {
        let mut tx = pool.begin().await.expect("begin");
        for k in 0..self.current.len() {
            let failed = self.rng.random_bool(self.spec.fail_rate);
            let t = phenotype(&self.current[k].genes, self.spec.noise, &mut self.rng);
            let id = self.current[k].id;
            if failed {
                sqlx::query(
                    "UPDATE individuals SET status = 'failed', failure = 'synthetic failure', attempts = 1 WHERE id = ?",
                )
                .bind(id)
                .execute(&mut *tx)
                .await
                .expect("failure");
                self.current[k].fitness = None;
                continue;
            }
            sqlx::query(
                "UPDATE individuals SET status = 'ok', fitness = ?, speed = ?, balance = ?, size = ?, joints = ?,
                     bricks = ?, extent_x = ?, extent_y = ?, extent_z = ?, proportion = ?, coverage = ?, limbs = ?,
                     symmetry = ?, branching = ?, attempts = 1, worker = 'synthetic', wall_seconds = 0.5,
                     evaluated_at = '2026-01-01T00:00:00Z'
                 WHERE id = ?",
            )
            .bind(t.speed)
            .bind(t.speed)
            .bind(t.balance)
            .bind(t.size)
            .bind(t.joints)
            .bind(t.bricks)
            .bind(t.extent[0])
            .bind(t.extent[1])
            .bind(t.extent[2])
            .bind(t.proportion)
            .bind(t.coverage)
            .bind(t.limbs)
            .bind(t.symmetry)
            .bind(t.branching)
            .bind(id)
            .execute(&mut *tx)
            .await
            .expect("result");
            self.current[k].fitness = Some(t.speed);
        }
        sqlx::query(
            "UPDATE generations SET completed_at = '2026-01-01T00:00:01Z', wall_seconds = 1
             WHERE experiment_id = ? AND generation = ?",
        )
        .bind(self.experiment_id)
        .bind(self.next_generation - 1)
        .execute(&mut *tx)
        .await
        .expect("complete");
        tx.commit().await.expect("commit");
    }

    /// Marks the run finished.
    pub async fn finish(&self, pool: &SqlitePool) {
        sqlx::query("UPDATE experiments SET finished_at = '2026-01-01T00:01:00Z' WHERE id = ?")
            .bind(self.experiment_id)
            .execute(pool)
            .await
            .expect("finish");
    }
}
