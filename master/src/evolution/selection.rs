//! Parent selection: tournaments on fitness, where a failed evaluation loses every comparison.

use rand::RngExt;
use robot::rng::StreamRng;

/// Fitness of an individual for selection: `None` when its evaluation failed.
pub type Fitness = Option<f64>;

/// Whether `a` beats `b`; a failed individual never wins, ties keep the one drawn first.
fn beats(a: Fitness, b: Fitness) -> bool {
    match (a, b) {
        (Some(a), Some(b)) => a > b,
        (Some(_), None) => true,
        (None, _) => false,
    }
}

/// Index of the winner of a tournament of `size` distinct contestants drawn uniformly from `fitness`,
/// never drawing `exclude`.
///
/// Callers guarantee `size <= fitness.len() - exclude.is_some() as usize` and `size >= 1` (the config checks it).
pub fn tournament(
    rng: &mut StreamRng,
    fitness: &[Fitness],
    size: usize,
    exclude: Option<usize>,
) -> usize {
    let pool: Vec<usize> = (0..fitness.len()).filter(|i| Some(*i) != exclude).collect();
    // Partial Fisher-Yates: the first `size` entries become a uniform sample without replacement.
    let mut pool = pool;
    let mut best: Option<usize> = None;
    for k in 0..size.min(pool.len()) {
        let j = rng.random_range(k..pool.len());
        pool.swap(k, j);
        let c = pool[k];
        best = match best {
            Some(b) if !beats(fitness[c], fitness[b]) => Some(b),
            _ => Some(c),
        };
    }
    best.unwrap_or(0)
}

/// Two distinct parents, each the winner of its own tournament.
pub fn select_parents(rng: &mut StreamRng, fitness: &[Fitness], size: usize) -> (usize, usize) {
    let first = tournament(rng, fitness, size, None);
    let second = tournament(rng, fitness, size, Some(first));
    (first, second)
}

#[cfg(test)]
mod tests {
    use super::*;
    use robot::rng::{Purpose, stream};

    #[test]
    fn failed_individuals_never_win() {
        let fitness = [None, Some(-5.0), None];
        for id in 0..200 {
            let mut rng = stream(1, Purpose::Selection, 1, id);
            assert_eq!(tournament(&mut rng, &fitness, 3, None), 1);
        }
    }

    #[test]
    fn parents_are_distinct_and_selection_favours_the_fit() {
        let fitness: Vec<Fitness> = (0..10).map(|i| Some(i as f64)).collect();
        let mut wins = [0u32; 10];
        for id in 0..5000 {
            let mut rng = stream(2, Purpose::Selection, 1, id);
            let (a, b) = select_parents(&mut rng, &fitness, 2);
            assert_ne!(a, b);
            wins[a] += 1;
        }
        // With size-2 tournaments the best of ten is in the pair, and so wins, 1 - C(9,2)/C(10,2) = 20 % of the time, the worst never.
        assert_eq!(wins[0], 0);
        let best = wins[9] as f64 / 5000.0;
        assert!((best - 0.20).abs() < 0.025, "best won {best}");
        assert!(wins.windows(2).all(|w| w[0] <= w[1] + 60), "{wins:?}");
    }

    #[test]
    fn the_same_stream_selects_the_same_parents() {
        let fitness: Vec<Fitness> = (0..7).map(|i| Some((i * 37 % 11) as f64)).collect();
        let pick = || select_parents(&mut stream(3, Purpose::Selection, 4, 5), &fitness, 2);
        assert_eq!(pick(), pick());
    }
}
