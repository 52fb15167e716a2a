//! The bivariate animal model recovers a known genetic correlation. A pedigree of one run of 5 generations ×
//! 100 (each child of two parents of the previous generation, each the winner of a size-2 tournament on a
//! random fitness, as the master breeds) carries two traits: breeding values a = ½ (a_s + a_d) + m with
//! Mendelian sampling m ~ N(0, ½ (1 − F̄) G₀), F̄ the parents' mean inbreeding from a dense tabular A (this
//! file's own, not the code under test), and y = a + generation effects + e, e ~ N(0, R₀), both traits
//! recorded on every robot but 3 % (failed evaluations, in A without records).
//!
//! G₀ has h² = 0.5 and 0.4 and r_G = 0.5 or 0.9; R₀ has r_E = 0.2. Over 60 simulations each (fixed seeds,
//! about 20 s of a debug build on two cores), the mean r̂_G is within three of its standard errors (plus
//! 0.02) of the truth and the 95 % profile intervals cover it at least 85 % of the time. Measured with 300
//! simulations each (another seed): mean 0.497 (SE 0.008) and 0.907 (SE 0.004, 11 % of the estimates at the
//! boundary r̂_G = 1), coverage 0.94 and 0.96.

use analysis::stats::animal::{BivariateModel, Observation, Pedigree, PedigreeRecord};
use analysis::stats::seed::{StatsRng, stream};
use rand::RngExt;

const GENERATIONS: usize = 5;
const POPULATION: usize = 100;
const SIMULATIONS: usize = 60;

fn normal(rng: &mut StatsRng) -> f64 {
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

/// The robots in generation order, each with the indices of its parents, and their generations.
struct Population {
    parents: Vec<Option<[usize; 2]>>,
    generation: Vec<u32>,
    /// Inbreeding from the tabular A.
    inbreeding: Vec<f64>,
    /// Whether the robot has records (3 % do not).
    recorded: Vec<bool>,
}

/// Winner of a size-2 tournament among `fitness` (indices offset by `first`), never `exclude`.
fn tournament(rng: &mut StatsRng, fitness: &[f64], first: usize, exclude: Option<usize>) -> usize {
    let mut draw = || loop {
        let k = first + rng.random_range(0..fitness.len());
        if Some(k) != exclude {
            return k;
        }
    };
    let (a, b) = (draw(), draw());
    if fitness[b - first] > fitness[a - first] {
        b
    } else {
        a
    }
}

impl Population {
    fn new() -> Population {
        let mut rng = stream(41, &["bivariate recovery pedigree"]);
        let (mut parents, mut generation) = (Vec::new(), Vec::new());
        for g in 0..GENERATIONS {
            let first = g.saturating_sub(1) * POPULATION;
            let fitness: Vec<f64> = (0..POPULATION).map(|_| normal(&mut rng)).collect();
            for _ in 0..POPULATION {
                parents.push((g > 0).then(|| {
                    let s = tournament(&mut rng, &fitness, first, None);
                    [s, tournament(&mut rng, &fitness, first, Some(s))]
                }));
                generation.push(g as u32);
            }
        }
        let n = parents.len();
        let mut a = vec![0.0f64; n * n];
        for i in 0..n {
            for j in 0..i {
                let v = parents[i].map_or(0.0, |[s, d]| 0.5 * (a[j * n + s] + a[j * n + d]));
                a[i * n + j] = v;
                a[j * n + i] = v;
            }
            a[i * n + i] = 1.0 + parents[i].map_or(0.0, |[s, d]| 0.5 * a[s * n + d]);
        }
        let recorded = (0..n).map(|_| rng.random::<f64>() >= 0.03).collect();
        Population {
            inbreeding: (0..n).map(|i| a[i * n + i] - 1.0).collect(),
            parents,
            generation,
            recorded,
        }
    }

    fn pedigree(&self) -> Pedigree {
        let records: Vec<PedigreeRecord> = self
            .parents
            .iter()
            .enumerate()
            .map(|(k, p)| match p {
                None => PedigreeRecord::base(k as u64),
                Some([s, d]) => PedigreeRecord::child(k as u64, *s as u64, *d as u64),
            })
            .collect();
        Pedigree::new(&records).expect("a pedigree")
    }

    fn observations(&self) -> Vec<Observation> {
        (0..self.parents.len())
            .filter(|&k| self.recorded[k])
            .map(|k| Observation {
                animal: k as u64,
                levels: vec![self.generation[k]],
            })
            .collect()
    }

    /// Both traits of the recorded robots, for genetic covariance `g` and residual covariance `r`.
    fn simulate(&self, g: [[f64; 2]; 2], r: [[f64; 2]; 2], rng: &mut StatsRng) -> [Vec<f64>; 2] {
        let chol = |m: [[f64; 2]; 2]| {
            let l00 = m[0][0].sqrt();
            let l10 = m[1][0] / l00;
            [l00, l10, (m[1][1] - l10 * l10).sqrt()]
        };
        let (lg, lr) = (chol(g), chol(r));
        let draw = |l: [f64; 3], scale: f64, rng: &mut StatsRng| {
            let (z1, z2) = (normal(rng), normal(rng));
            [scale * l[0] * z1, scale * (l[1] * z1 + l[2] * z2)]
        };
        let mut a = vec![[0.0; 2]; self.parents.len()];
        for k in 0..a.len() {
            a[k] = match self.parents[k] {
                None => draw(lg, 1.0, rng),
                Some([s, d]) => {
                    let f = 0.5 * (self.inbreeding[s] + self.inbreeding[d]);
                    let m = draw(lg, (0.5 * (1.0 - f)).sqrt(), rng);
                    [0, 1].map(|t| 0.5 * (a[s][t] + a[d][t]) + m[t])
                }
            };
        }
        let mut y = [Vec::new(), Vec::new()];
        for k in (0..a.len()).filter(|&k| self.recorded[k]) {
            let e = draw(lr, 1.0, rng);
            let level = f64::from(self.generation[k]);
            y[0].push(a[k][0] + e[0] + 0.3 * level.sin());
            y[1].push(a[k][1] + e[1] - 0.1 * level);
        }
        y
    }
}

fn recovers(r_g: f64) {
    let population = Population::new();
    let pedigree = population.pedigree();
    let observations = population.observations();
    let mut model =
        BivariateModel::new(&pedigree, &observations, &["generation"]).expect("a model");
    let (va, vb): (f64, f64) = (0.5, 0.4);
    let g = [[va, r_g * (va * vb).sqrt()], [r_g * (va * vb).sqrt(), vb]];
    let (ea, eb) = (1.0 - va, 1.0 - vb);
    let r = [[ea, 0.2 * (ea * eb).sqrt()], [0.2 * (ea * eb).sqrt(), eb]];
    let label = format!("{r_g}");
    let (mut sum, mut covered, mut boundary, mut factorisations) = (0.0, 0, 0, 0);
    let mut estimates = Vec::new();
    for k in 0..SIMULATIONS {
        let mut rng = stream(41, &["bivariate recovery", &label, &k.to_string()]);
        let y = population.simulate(g, r, &mut rng);
        let fit = model.fit([&y[0], &y[1]]).expect("a fit");
        let c = fit.correlation.expect("a genetic correlation");
        sum += c.r;
        estimates.push(c.r);
        covered += usize::from(c.interval.covers(r_g));
        boundary += usize::from(c.at_boundary);
        factorisations += fit.factorisations;
    }
    let n = SIMULATIONS as f64;
    let mean = sum / n;
    let sd = (estimates.iter().map(|e| (e - mean).powi(2)).sum::<f64>() / (n - 1.0)).sqrt();
    let coverage = covered as f64 / n;
    eprintln!(
        "r_G = {r_g}: mean estimate {mean:.4} (bias {:+.4}, its SE {:.4}), SD {sd:.4}, coverage {coverage:.2} \
         over {SIMULATIONS} simulations, {boundary} at the boundary, {:.0} factorisations a fit; {} animals, \
         {} records",
        mean - r_g,
        sd / n.sqrt(),
        factorisations as f64 / n,
        pedigree.len(),
        observations.len(),
    );
    // Unbiased within what so few simulations tell.
    assert!(
        (mean - r_g).abs() < 3.0 * sd / n.sqrt() + 0.02,
        "r_G = {r_g}: mean estimate {mean}"
    );
    assert!(
        coverage >= 0.85,
        "r_G = {r_g}: the 95 % intervals cover the truth {coverage} of the time"
    );
}

#[test]
fn a_genetic_correlation_of_0_5_is_recovered() {
    recovers(0.5);
}

#[test]
fn a_genetic_correlation_of_0_9_is_recovered() {
    recovers(0.9);
}
