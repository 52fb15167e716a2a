//! Runs bred in memory with the master's breeding structure (each child from two parents, each parent the
//! winner of a size-2 tournament on fitness, the second drawn without the first; a failed evaluation loses
//! every tournament) on hidden additive breeding values whose truth the tests know.
#![allow(dead_code)]

use analysis::{Individual, Run, Status, Trait};
use rand::RngExt;
use rand_chacha::ChaCha12Rng;

/// A standard normal draw (Box-Muller).
pub fn normal(rng: &mut ChaCha12Rng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The lower Cholesky factor of a small symmetric positive-definite matrix.
pub fn cholesky(m: &[Vec<f64>]) -> Vec<Vec<f64>> {
    let n = m.len();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            l[i][j] = if i == j {
                (m[i][i] - s).sqrt()
            } else {
                (m[i][j] - s) / l[j][j]
            };
        }
    }
    l
}

/// `l z` for a vector of independent standard normals `z`, scaled by `scale`.
pub fn correlated(l: &[Vec<f64>], scale: f64, rng: &mut ChaCha12Rng) -> Vec<f64> {
    let z: Vec<f64> = (0..l.len()).map(|_| normal(rng)).collect();
    l.iter()
        .map(|row| scale * row.iter().zip(&z).map(|(a, b)| a * b).sum::<f64>())
        .collect()
}

/// A robot's trait values from its breeding values.
pub type Phenotype<'a> = dyn Fn(&[f64], &mut ChaCha12Rng) -> [Option<f64>; Trait::COUNT] + 'a;

/// How to breed a run.
pub struct Breeding<'a> {
    /// Robots per generation.
    pub population: usize,
    /// Generations, the unselected generation 0 included.
    pub generations: usize,
    /// Probability that a robot's evaluation fails (it then has no traits and loses every tournament).
    pub fail_rate: f64,
    /// Lower Cholesky factor of the breeding values' covariance: base robots draw from it, and a child's
    /// Mendelian sampling deviation from it scaled by √½ (no inbreeding correction: the tests breed few
    /// generations or reset the variance).
    pub genetic: &'a [Vec<f64>],
    /// Called on every generation's breeding values once drawn (e.g. to hold their variance fixed).
    pub adjust: &'a dyn Fn(&mut [Vec<f64>]),
    /// A robot's trait values from its breeding values; [`Trait::FITNESS`] is what tournaments compare.
    pub phenotype: &'a Phenotype<'a>,
}

impl Breeding<'_> {
    fn tournament(fitness: &[f64], exclude: Option<usize>, rng: &mut ChaCha12Rng) -> usize {
        let mut draw = || loop {
            let k = rng.random_range(0..fitness.len());
            if Some(k) != exclude {
                return k;
            }
        };
        let (a, b) = (draw(), draw());
        if fitness[b] > fitness[a] { b } else { a }
    }

    /// Breeds run number `index` of encoding `encoding` (robot ids unique within the run).
    pub fn run(&self, encoding: &str, index: u32, rng: &mut ChaCha12Rng) -> Run {
        let mut individuals = Vec::new();
        let mut values: Vec<Vec<f64>> = Vec::new();
        let mut ids: Vec<i64> = Vec::new();
        let mut fitness: Vec<f64> = Vec::new();
        let mut next_id = 1;
        for g in 0..self.generations {
            let mut born: Vec<(Vec<f64>, Vec<i64>)> = Vec::with_capacity(self.population);
            for _ in 0..self.population {
                if g == 0 {
                    born.push((correlated(self.genetic, 1.0, rng), Vec::new()));
                } else {
                    let a = Self::tournament(&fitness, None, rng);
                    let b = Self::tournament(&fitness, Some(a), rng);
                    let m = correlated(self.genetic, 0.5f64.sqrt(), rng);
                    let child = (0..m.len())
                        .map(|k| 0.5 * (values[a][k] + values[b][k]) + m[k])
                        .collect();
                    born.push((child, vec![ids[a], ids[b]]));
                }
            }
            let mut breeding: Vec<Vec<f64>> = born.iter().map(|(v, _)| v.clone()).collect();
            (self.adjust)(&mut breeding);
            ids.clear();
            fitness.clear();
            for (position, (v, (_, parents))) in breeding.iter().zip(born).enumerate() {
                let failed = rng.random_bool(self.fail_rate);
                let traits = if failed {
                    [None; Trait::COUNT]
                } else {
                    (self.phenotype)(v, rng)
                };
                fitness.push(traits[Trait::FITNESS.index()].unwrap_or(f64::NEG_INFINITY));
                ids.push(next_id);
                individuals.push(Individual {
                    id: next_id,
                    generation: g as u32,
                    position: position as u32,
                    parents,
                    shares: None,
                    status: if failed { Status::Failed } else { Status::Ok },
                    traits,
                });
                next_id += 1;
            }
            values = breeding;
        }
        Run::new(
            format!("{encoding}.sqlite").into(),
            i64::from(index) + 1,
            format!("{encoding}-bred"),
            encoding.to_string(),
            "speed".into(),
            index,
            u64::from(index),
            self.population as u32,
            self.generations as u32,
            true,
            individuals,
        )
    }
}
