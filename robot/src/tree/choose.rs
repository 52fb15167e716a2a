//! Small random choices that never panic, whatever probabilities or weights a config file holds.

use crate::grid::Rotation;
use rand::{Rng, RngExt};

/// True with probability `p`; a `p` at or below 0 (or NaN) never fires, one at or above 1 always does.
/// Always consumes one draw, so that a stream's later draws do not depend on the value of `p`.
pub fn chance(rng: &mut impl Rng, p: f64) -> bool {
    rng.random::<f64>() < p
}

/// An index drawn with probability proportional to `weights`; negative or non-finite weights count as 0.
/// `None` when no weight is positive. Always consumes one draw.
pub fn weighted(rng: &mut impl Rng, weights: &[f64]) -> Option<usize> {
    let clean = |w: f64| if w.is_finite() && w > 0.0 { w } else { 0.0 };
    let total: f64 = weights.iter().map(|w| clean(*w)).sum();
    let u = rng.random::<f64>() * total;
    if total <= 0.0 || !total.is_finite() {
        return None;
    }
    let mut acc = 0.0;
    let mut last = None;
    for (i, w) in weights.iter().enumerate() {
        let w = clean(*w);
        if w > 0.0 {
            acc += w;
            last = Some(i);
            if u < acc {
                return Some(i);
            }
        }
    }
    // Rounding can leave u a hair above the last partial sum.
    last
}

/// One of the four rotations, uniformly.
pub fn rotation(rng: &mut impl Rng) -> Rotation {
    Rotation::ALL[rng.random_range(0..Rotation::ALL.len())]
}

/// An element of `items` chosen uniformly, `None` if it is empty.
pub fn pick<T: Copy>(rng: &mut impl Rng, items: &[T]) -> Option<T> {
    if items.is_empty() {
        None
    } else {
        Some(items[rng.random_range(0..items.len())])
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{Purpose, stream};

    #[test]
    fn weights_are_respected() {
        let mut rng = stream(1, Purpose::Genesis, 0, 0);
        let mut counts = [0usize; 3];
        let n = 100_000;
        for _ in 0..n {
            counts[weighted(&mut rng, &[0.1, 0.4, 0.5]).unwrap()] += 1;
        }
        for (c, w) in counts.iter().zip([0.1, 0.4, 0.5]) {
            let share = *c as f64 / n as f64;
            assert!((share - w).abs() < 0.01, "{counts:?}");
        }
    }

    #[test]
    fn bad_weights_and_probabilities_do_not_panic() {
        let mut rng = stream(2, Purpose::Genesis, 0, 0);
        assert_eq!(weighted(&mut rng, &[0.0, 0.0]), None);
        assert_eq!(weighted(&mut rng, &[f64::NAN, -1.0]), None);
        assert_eq!(weighted(&mut rng, &[f64::INFINITY, 1.0]), Some(1));
        assert_eq!(weighted(&mut rng, &[-3.0, 0.0, 2.0]), Some(2));
        assert!(!chance(&mut rng, f64::NAN));
        assert!(!chance(&mut rng, -1.0));
        assert!(chance(&mut rng, 2.0));
        assert_eq!(pick::<u8>(&mut rng, &[]), None);
    }
}
