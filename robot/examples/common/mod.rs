//! What the size-heritability examples share: one bred generation's parent and child sizes, and the
//! regression they are read with.

#![allow(dead_code)] // Each example uses its part.

use rand::RngExt;
use robot::rng::{Purpose, StreamRng, stream};

/// Parent and child sizes of one bred generation, child by child.
#[derive(Default)]
pub struct Bred {
    /// Every parent's size (generation 0).
    pub gen0: Vec<f64>,
    /// The first parent's size.
    pub xa: Vec<f64>,
    /// The second parent's size.
    pub xb: Vec<f64>,
    /// Their mean.
    pub mid: Vec<f64>,
    /// The child's size.
    pub y: Vec<f64>,
}

impl Bred {
    /// Records a child of parents of sizes `a` and `b`.
    pub fn push(&mut self, a: f64, b: f64, child: f64) {
        self.xa.push(a);
        self.xb.push(b);
        self.mid.push((a + b) / 2.0);
        self.y.push(child);
    }
}

/// Breeds `children` children of `parents`, each from a uniformly drawn pair of distinct parents and its own
/// crossover and mutation streams (seed, purpose, generation 1, child), as the encodings' `breed` draws them:
/// `child(a, b, crossover stream, mutation stream)` makes the child, `size` reads a genome's size.
pub fn breed_random_pairs<G>(
    parents: &[G],
    size: impl Fn(&G) -> f64,
    child: impl Fn(&G, &G, &mut StreamRng, &mut StreamRng) -> G,
    seed: u64,
    children: u64,
) -> Bred {
    let sizes: Vec<f64> = parents.iter().map(&size).collect();
    let n = parents.len() as u64;
    let mut out = Bred {
        gen0: sizes.clone(),
        ..Bred::default()
    };
    for j in 0..children {
        let mut pick = stream(seed, Purpose::Selection, 1, j);
        let a = pick.random_range(0..n) as usize;
        let b = loop {
            let b = pick.random_range(0..n) as usize;
            if b != a {
                break b;
            }
        };
        let mut cross = stream(seed, Purpose::Crossover, 1, j);
        let mut mutate = stream(seed, Purpose::Mutation, 1, j);
        let c = child(&parents[a], &parents[b], &mut cross, &mut mutate);
        out.push(sizes[a], sizes[b], size(&c));
    }
    out
}

/// Ordinary least squares of `y` on `x`: (slope, standard error of the slope).
pub fn ols(x: &[f64], y: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let (mx, my) = (mean(x), mean(y));
    let sxx: f64 = x.iter().map(|a| (a - mx).powi(2)).sum();
    let sxy: f64 = x.iter().zip(y).map(|(a, b)| (a - mx) * (b - my)).sum();
    let slope = sxy / sxx;
    let ssr: f64 = x
        .iter()
        .zip(y)
        .map(|(a, b)| (b - my - slope * (a - mx)).powi(2))
        .sum();
    (slope, (ssr / (n - 2.0) / sxx).sqrt())
}

/// The arithmetic mean.
pub fn mean(x: &[f64]) -> f64 {
    x.iter().sum::<f64>() / x.len() as f64
}

/// The sample standard deviation.
pub fn sd(x: &[f64]) -> f64 {
    let m = mean(x);
    (x.iter().map(|a| (a - m).powi(2)).sum::<f64>() / (x.len() as f64 - 1.0)).sqrt()
}
