//! Phenotypic diversity of a population: per trait and in the whole (normalised) trait space.

use super::summary::median;

/// For each value, its mean absolute difference to every other value.
///
/// Computed pair by pair rather than from prefix sums so that equal values give exactly zero.
pub fn mean_abs_differences(values: &[f64]) -> Vec<f64> {
    let n = values.len();
    if n < 2 {
        return vec![];
    }
    values
        .iter()
        .map(|a| values.iter().map(|b| (a - b).abs()).sum::<f64>() / (n - 1) as f64)
        .collect()
}

/// Diversity of one trait: the median over the population of each individual's mean absolute difference to
/// the others; `None` with fewer than two individuals.
pub fn trait_diversity(values: &[f64]) -> Option<f64> {
    median(&mean_abs_differences(values))
}

/// For each point, its mean Euclidean distance to every other point.
pub fn mean_distances(points: &[Vec<f64>]) -> Vec<f64> {
    let n = points.len();
    if n < 2 {
        return vec![];
    }
    points
        .iter()
        .map(|a| {
            let total: f64 = points
                .iter()
                .map(|b| {
                    a.iter()
                        .zip(b)
                        .map(|(p, q)| (p - q).powi(2))
                        .sum::<f64>()
                        .sqrt()
                })
                .sum();
            total / (n - 1) as f64
        })
        .collect()
}

/// Diversity in trait space: the median over the population of each individual's mean Euclidean distance to
/// the others; `None` with fewer than two individuals.
pub fn space_diversity(points: &[Vec<f64>]) -> Option<f64> {
    median(&mean_distances(points))
}

/// Min-max normalisation of one trait, fitted on a whole data set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MinMax {
    /// Smallest value seen.
    pub min: f64,
    /// Largest value seen.
    pub max: f64,
}

impl MinMax {
    /// The range of the finite values, or `None` when there are none.
    pub fn fit(values: impl IntoIterator<Item = f64>) -> Option<MinMax> {
        values
            .into_iter()
            .filter(|v| v.is_finite())
            .fold(None, |acc: Option<MinMax>, v| {
                Some(match acc {
                    None => MinMax { min: v, max: v },
                    Some(m) => MinMax {
                        min: m.min.min(v),
                        max: m.max.max(v),
                    },
                })
            })
    }

    /// `v` mapped to [0, 1]; a trait that never varies maps to 0 and so adds no distance.
    pub fn apply(&self, v: f64) -> f64 {
        if self.max > self.min {
            (v - self.min) / (self.max - self.min)
        } else {
            0.0
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_constant_population_has_zero_diversity() {
        assert_eq!(trait_diversity(&[0.7; 25]), Some(0.0));
        assert_eq!(space_diversity(&vec![vec![0.1, 0.2, 0.3]; 9]), Some(0.0));
    }

    #[test]
    fn diversity_by_hand() {
        // Values 0, 1, 3: individual 0 differs by 1 and 3, mean 2; individual 1 by 1 and 2, mean 1.5;
        // individual 3 by 3 and 2, mean 2.5. The median of 2, 1.5, 2.5 is 2.
        assert_eq!(mean_abs_differences(&[0.0, 1.0, 3.0]), vec![2.0, 1.5, 2.5]);
        assert_eq!(trait_diversity(&[0.0, 1.0, 3.0]), Some(2.0));
        // Points (0,0), (3,4), (0,4): distances 5, 4, 3. Means: (5+4)/2 = 4.5, (5+3)/2 = 4, (4+3)/2 = 3.5;
        // median 4.
        let p = vec![vec![0.0, 0.0], vec![3.0, 4.0], vec![0.0, 4.0]];
        assert_eq!(mean_distances(&p), vec![4.5, 4.0, 3.5]);
        assert_eq!(space_diversity(&p), Some(4.0));
    }

    #[test]
    fn too_few_individuals_have_no_diversity() {
        assert_eq!(trait_diversity(&[1.0]), None);
        assert_eq!(space_diversity(&[]), None);
    }

    #[test]
    fn min_max_maps_the_range_to_the_unit_interval() {
        let m = MinMax::fit([2.0, 6.0, f64::NAN, 4.0]).unwrap();
        assert_eq!((m.apply(2.0), m.apply(4.0), m.apply(6.0)), (0.0, 0.5, 1.0));
        let flat = MinMax::fit([3.0, 3.0]).unwrap();
        assert_eq!(flat.apply(3.0), 0.0);
        assert_eq!(MinMax::fit([f64::INFINITY]), None);
    }
}
