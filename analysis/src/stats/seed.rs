//! Seeds for the resampling streams, derived from a base seed and names so results never depend on the order
//! in which estimates are computed.

use rand::SeedableRng;
use rand_chacha::ChaCha12Rng;

/// The generator of every resampling stream (portable and reproducible).
pub type StatsRng = ChaCha12Rng;

/// The default base seed of the bootstrap ("heredity" in ASCII).
pub const DEFAULT_SEED: u64 = 0x6865_7265_6469_7479;

/// A stream named by `labels` under `seed`; any label different gives an independent stream.
pub fn stream(seed: u64, labels: &[&str]) -> StatsRng {
    let mut state = splitmix64(seed);
    for label in labels {
        state = splitmix64(state ^ fnv1a(label.as_bytes()));
        // A separator so that ["ab", "c"] and ["a", "bc"] differ.
        state = splitmix64(state ^ 0xff);
    }
    let mut key = [0u8; 32];
    for chunk in key.chunks_exact_mut(8) {
        state = splitmix64(state);
        chunk.copy_from_slice(&state.to_le_bytes());
    }
    StatsRng::from_seed(key)
}

fn fnv1a(bytes: &[u8]) -> u64 {
    bytes.iter().fold(0xcbf2_9ce4_8422_2325, |h, &b| {
        (h ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3)
    })
}

/// SplitMix64 finaliser: a bijective 64-bit mixer.
const fn splitmix64(x: u64) -> u64 {
    let mut z = x.wrapping_add(0x9E37_79B9_7F4A_7C15);
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::RngExt;

    fn first(seed: u64, labels: &[&str]) -> u64 {
        stream(seed, labels).random()
    }

    #[test]
    fn streams_are_reproducible_and_distinct() {
        assert_eq!(first(1, &["a", "b"]), first(1, &["a", "b"]));
        assert_ne!(first(1, &["a", "b"]), first(2, &["a", "b"]));
        assert_ne!(first(1, &["ab", "c"]), first(1, &["a", "bc"]));
        assert_ne!(first(1, &["a"]), first(1, &["a", ""]));
    }
}
