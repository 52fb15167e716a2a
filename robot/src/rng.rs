//! Random streams derived from (seed, purpose, generation, id), never from a shared generator.
//!
//! Every random decision in heredity draws from a stream named by what it is for. Two streams with any
//! coordinate different are independent, so results do not depend on evaluation order or worker count.

use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;

/// The generator behind every stream (portable, reproducible across platforms and versions of rand_chacha).
pub type StreamRng = ChaCha12Rng;

/// What a random stream is used for; part of its identity.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
#[repr(u64)]
pub enum Purpose {
    /// Random individuals of generation 0.
    Genesis = 1,
    /// Tournament selection of parents.
    Selection = 2,
    /// Recombination of two parents.
    Crossover = 3,
    /// Mutation of a child.
    Mutation = 4,
    /// Anything a simulation draws (noise, perturbations).
    Simulation = 5,
    /// Seeds of independent runs in one database.
    Run = 6,
    /// Resampling in the statistics.
    Bootstrap = 7,
    /// An individual's evaluation in one environment of a list, from its own evaluation seed.
    Environment = 8,
}

/// The stream for `purpose` at `generation` for individual `id` of the experiment seeded with `seed`.
pub fn stream(seed: u64, purpose: Purpose, generation: u64, id: u64) -> StreamRng {
    let mut state = seed;
    let mut key = [0u8; 32];
    for (chunk, word) in
        key.chunks_exact_mut(8)
            .zip([purpose as u64, generation, id, 0x6865_7265_6469_7479])
    {
        state = splitmix64(state ^ splitmix64(word));
        chunk.copy_from_slice(&state.to_le_bytes());
    }
    StreamRng::from_seed(key)
}

/// SplitMix64 finaliser: a bijective 64-bit mixer.
const fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A standard normal draw (Box-Muller), so no distribution crate is needed.
pub fn standard_normal(rng: &mut impl rand::Rng) -> f64 {
    use rand::RngExt;
    // 1 - U in (0, 1] keeps ln finite.
    let u1: f64 = 1.0 - rng.random::<f64>();
    let u2: f64 = rng.random::<f64>();
    (-2.0 * u1.ln()).sqrt() * (std::f64::consts::TAU * u2).cos()
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    #[test]
    fn streams_are_reproducible_and_distinct() {
        let a: u64 = stream(1, Purpose::Mutation, 3, 7).random();
        let b: u64 = stream(1, Purpose::Mutation, 3, 7).random();
        assert_eq!(a, b);
        let others = [
            stream(2, Purpose::Mutation, 3, 7).random::<u64>(),
            stream(1, Purpose::Crossover, 3, 7).random::<u64>(),
            stream(1, Purpose::Mutation, 4, 7).random::<u64>(),
            stream(1, Purpose::Mutation, 3, 8).random::<u64>(),
        ];
        assert!(others.iter().all(|o| *o != a));
    }

    #[test]
    fn normal_draws_have_unit_variance() {
        let mut rng = stream(9, Purpose::Simulation, 0, 0);
        let xs: Vec<f64> = (0..20_000).map(|_| standard_normal(&mut rng)).collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / xs.len() as f64;
        assert!(mean.abs() < 0.03, "mean {mean}");
        assert!((var - 1.0).abs() < 0.05, "variance {var}");
    }
}
