//! Whether one encoding is more heritable than another: the difference of two offspring-on-midparent slopes,
//! with a bootstrap interval and a permutation p-value.
//!
//! Each encoding's pairs come grouped by run. The difference d = h²_A − h²_B is of the slopes the
//! first-generation table reports (pooled over runs, not centred), so the comparison agrees with that table.
//!
//! The interval resamples pairs within each encoding and run, keeping each run's pair count: the runs are
//! the replicated unit of the experiment, so a resample must have the same runs, with the same weight, as
//! the data.
//!
//! The p-value tests "no difference" by reshuffling which pairs belong to A and which to B, keeping the two
//! counts. Runs of A and B are different runs, so there are no shared strata to permute within; instead
//! every run's midparent and offspring values are first centred on that run's means. Without centring,
//! a difference between run means (one run's population started bigger, say) would travel with its pairs
//! into the other group and show up as a slope difference the null hypothesis does not contain. The statistic
//! of the test is therefore the difference of the within-run (run-centred) slopes, the one whose null
//! distribution the reshuffle draws; it is reported beside the pooled difference and is close to it when
//! run means lie on the regression line. p = (1 + #{|d_perm| ≥ |d_obs|}) / (1 + P), so it is never zero.
//!
//! Both streams are derived from the configuration's seed and the caller's labels (the purpose, trait and
//! encoding names), so a comparison never depends on the order in which comparisons are computed.

use super::bootstrap::{self, BootstrapConfig, Interval, NoInterval};
use super::heritability::{Pair, Undefined};
use super::ols::{self, Degenerate};
use super::seed::{self, StatsRng};
use serde::Serialize;
use std::fmt;

/// One of the two encodings compared.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Side {
    /// The first, whose h² is subtracted from.
    A,
    /// The second.
    B,
}

impl fmt::Display for Side {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Side::A => "A",
            Side::B => "B",
        })
    }
}

/// The answer for one trait.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub enum Verdict {
    /// The interval of d lies above zero.
    AHigher,
    /// The interval of d lies below zero.
    BHigher,
    /// The interval of d contains zero.
    NoDifference,
}

impl Verdict {
    /// The verdict of an interval of d = h²_A − h²_B: a side is higher only when the whole interval is on its
    /// side of zero. The interval decides rather than the p-value because it is of the very difference the
    /// table reports; the two usually agree, and the p-value is reported beside it.
    pub fn of(interval: &Interval) -> Verdict {
        if interval.lower > 0.0 {
            Verdict::AHigher
        } else if interval.upper < 0.0 {
            Verdict::BHigher
        } else {
            Verdict::NoDifference
        }
    }

    /// The verdict in one word: the name of the higher side (`a` or `b`), or "neither".
    pub fn word<'a>(self, a: &'a str, b: &'a str) -> &'a str {
        match self {
            Verdict::AHigher => a,
            Verdict::BHigher => b,
            Verdict::NoDifference => "neither",
        }
    }
}

/// The comparison of the heritability of one trait in two encodings.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Comparison {
    /// h² of A: the slope of its pairs pooled over runs.
    pub h2_a: f64,
    /// h² of B.
    pub h2_b: f64,
    /// h²_A − h²_B.
    pub difference: f64,
    /// Percentile bootstrap interval of the difference.
    pub interval: Interval,
    /// The difference of the run-centred slopes: the statistic of the permutation test.
    pub within_run_difference: f64,
    /// Two-sided permutation p-value of "no difference".
    pub p_value: f64,
    /// Reshuffles that gave a slope in both groups (the P of the p-value).
    pub permutations: usize,
    /// Which side is higher, by the interval.
    pub verdict: Verdict,
}

/// Why two encodings cannot be compared.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CompareError {
    /// One side's h² is undefined.
    #[error("h² of {side} is undefined: {why}")]
    Undefined {
        /// Which side.
        side: Side,
        /// Why.
        why: Undefined,
    },
    /// No interval of the difference.
    #[error("{0}")]
    NoInterval(NoInterval),
    /// Every run of a side has a single midparent value, so nothing varies within runs.
    #[error("no within-run slope for {side}: its midparent values do not vary within any run")]
    NoWithinRunSlope {
        /// Which side.
        side: Side,
    },
    /// No reshuffle gave a slope in both groups.
    #[error("no permutation of the pairs gave a slope in both groups")]
    NoPermutation,
}

/// Compares h² of `a` and `b` (pairs grouped by run) with `config.replicates` bootstrap resamples and as
/// many permutations, on streams named by `config.seed` and `labels`.
pub fn compare(
    a: &[Vec<Pair>],
    b: &[Vec<Pair>],
    config: &BootstrapConfig,
    labels: &[&str],
) -> Result<Comparison, CompareError> {
    let h2_a = pooled_h2(a, Side::A)?;
    let h2_b = pooled_h2(b, Side::B)?;
    let interval = difference_interval(a, b, config, &mut named(config, labels, "bootstrap"))
        .map_err(CompareError::NoInterval)?;
    let (ca, cb) = (centred(a), centred(b));
    let within_a = slope(&ca).ok_or(CompareError::NoWithinRunSlope { side: Side::A })?;
    let within_b = slope(&cb).ok_or(CompareError::NoWithinRunSlope { side: Side::B })?;
    let within_run_difference = within_a - within_b;
    let mut rng = named(config, labels, "permutation");
    let (p_value, permutations) =
        permutation_p(ca, cb, within_run_difference, config.replicates, &mut rng)?;
    Ok(Comparison {
        h2_a,
        h2_b,
        difference: h2_a - h2_b,
        interval,
        within_run_difference,
        p_value,
        permutations,
        verdict: Verdict::of(&interval),
    })
}

/// The stream of one use (`purpose`) within a comparison.
fn named(config: &BootstrapConfig, labels: &[&str], purpose: &str) -> StatsRng {
    let mut all = labels.to_vec();
    all.push(purpose);
    seed::stream(config.seed, &all)
}

/// The slope of the pooled pairs by the same fit as the first-generation table, so the numbers match.
fn pooled_h2(runs: &[Vec<Pair>], side: Side) -> Result<f64, CompareError> {
    let (x, y): (Vec<f64>, Vec<f64>) = runs
        .iter()
        .flatten()
        .map(|p| (p.midparent, p.offspring))
        .unzip();
    ols::fit(&x, &y).map(|f| f.slope).map_err(|e| {
        let why = match e {
            Degenerate::TooFewPoints { n } => Undefined::TooFewPairs {
                n,
                needed: ols::MIN_POINTS,
            },
            Degenerate::ConstantX { value, n } => Undefined::ZeroMidparentVariance { value, n },
        };
        CompareError::Undefined { side, why }
    })
}

/// The percentile interval of h²_A − h²_B over resamples drawn within every run of each side.
fn difference_interval(
    a: &[Vec<Pair>],
    b: &[Vec<Pair>],
    config: &BootstrapConfig,
    rng: &mut StatsRng,
) -> Result<Interval, NoInterval> {
    if config.replicates == 0 {
        return Err(NoInterval::NoReplicates);
    }
    // Shifting a side's values by its pooled means leaves its slope alone and keeps the sums small.
    let (a, b) = (shifted(a), shifted(b));
    let mut differences = Vec::with_capacity(config.replicates);
    let mut degenerate = 0;
    for _ in 0..config.replicates {
        let ra: Vec<Pair> = resample_within_runs(&a, rng).concat();
        let rb: Vec<Pair> = resample_within_runs(&b, rng).concat();
        match (slope(&ra), slope(&rb)) {
            (Some(sa), Some(sb)) => differences.push(sa - sb),
            _ => degenerate += 1,
        }
    }
    if differences.len() * 2 < config.replicates {
        return Err(NoInterval::MostlyDegenerate {
            used: differences.len(),
            drawn: config.replicates,
        });
    }
    Ok(bootstrap::percentile(differences, degenerate, config.level))
}

/// One bootstrap resample: every run's pairs drawn with replacement from that run only, as many as it has.
pub fn resample_within_runs(runs: &[Vec<Pair>], rng: &mut StatsRng) -> Vec<Vec<Pair>> {
    runs.iter()
        .map(|run| {
            (0..run.len())
                .map(|_| run[bootstrap::index(rng, run.len())])
                .collect()
        })
        .collect()
}

/// The two-sided permutation p-value of `observed` with the number of reshuffles that gave it a rival.
fn permutation_p(
    a: Vec<Pair>,
    b: Vec<Pair>,
    observed: f64,
    permutations: usize,
    rng: &mut StatsRng,
) -> Result<(f64, usize), CompareError> {
    let n_a = a.len();
    let mut pool = a;
    pool.extend(b);
    let (mut used, mut as_extreme) = (0usize, 0usize);
    for _ in 0..permutations {
        shuffle(&mut pool, rng);
        let (pa, pb) = pool.split_at(n_a);
        if let (Some(sa), Some(sb)) = (slope(pa), slope(pb)) {
            used += 1;
            as_extreme += usize::from((sa - sb).abs() >= observed.abs());
        }
    }
    if used == 0 {
        return Err(CompareError::NoPermutation);
    }
    Ok(((1 + as_extreme) as f64 / (1 + used) as f64, used))
}

/// Fisher–Yates: every order equally likely, whatever the order before.
fn shuffle(v: &mut [Pair], rng: &mut StatsRng) {
    for i in (1..v.len()).rev() {
        v.swap(i, bootstrap::index(rng, i + 1));
    }
}

/// Every pair of every run less that run's means, pooled.
fn centred(runs: &[Vec<Pair>]) -> Vec<Pair> {
    runs.iter()
        .filter(|run| !run.is_empty())
        .flat_map(|run| {
            let (mx, my) = means(run);
            run.iter().map(move |p| Pair {
                midparent: p.midparent - mx,
                offspring: p.offspring - my,
            })
        })
        .collect()
}

/// Every pair less the side's pooled means, grouping kept.
fn shifted(runs: &[Vec<Pair>]) -> Vec<Vec<Pair>> {
    let all: Vec<Pair> = runs.concat();
    let (mx, my) = means(&all);
    runs.iter()
        .map(|run| {
            run.iter()
                .map(|p| Pair {
                    midparent: p.midparent - mx,
                    offspring: p.offspring - my,
                })
                .collect()
        })
        .collect()
}

fn means(pairs: &[Pair]) -> (f64, f64) {
    let n = pairs.len().max(1) as f64;
    let sx: f64 = pairs.iter().map(|p| p.midparent).sum();
    let sy: f64 = pairs.iter().map(|p| p.offspring).sum();
    (sx / n, sy / n)
}

/// The least-squares slope of offspring on midparent; `None` when the midparents do not vary (decided on
/// the values, as [`ols::fit`] does, not on a sum of squares rounding may leave above zero).
fn slope(pairs: &[Pair]) -> Option<f64> {
    let first = pairs.first()?;
    if pairs.iter().all(|p| p.midparent == first.midparent) {
        return None;
    }
    let (mx, my) = means(pairs);
    let (mut sxx, mut sxy) = (0.0, 0.0);
    for p in pairs {
        let dx = p.midparent - mx;
        sxx += dx * dx;
        sxy += dx * (p.offspring - my);
    }
    (sxx > 0.0).then(|| sxy / sxx)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::Rng;

    /// A uniform draw in [0, 1).
    fn uniform(rng: &mut StatsRng) -> f64 {
        (rng.next_u64() >> 11) as f64 / (1u64 << 53) as f64
    }

    /// Roughly normal noise of standard deviation `sd` (a sum of twelve uniforms).
    fn noise(rng: &mut StatsRng, sd: f64) -> f64 {
        ((0..12).map(|_| uniform(rng)).sum::<f64>() - 6.0) * sd
    }

    /// `runs` runs of `per_run` pairs with true slope `h2`; each run's midparents are shifted by its own
    /// offset, which lies on the line so that the pooled slope is `h2` too.
    fn synthetic(
        h2: f64,
        runs: usize,
        per_run: usize,
        data_seed: u64,
        name: &str,
    ) -> Vec<Vec<Pair>> {
        let mut rng = seed::stream(data_seed, &["synthetic", name]);
        (0..runs)
            .map(|r| {
                let offset = r as f64 * 0.5;
                (0..per_run)
                    .map(|_| {
                        let midparent = offset + noise(&mut rng, 1.0);
                        Pair {
                            midparent,
                            offspring: 2.0 + h2 * midparent + noise(&mut rng, 0.6),
                        }
                    })
                    .collect()
            })
            .collect()
    }

    fn config(seed: u64) -> BootstrapConfig {
        BootstrapConfig {
            replicates: 200,
            level: 0.95,
            seed,
        }
    }

    const LABELS: [&str; 4] = ["encoding-comparison", "speed", "a", "b"];

    #[test]
    fn a_clearly_higher_slope_is_found_higher() {
        let a = synthetic(0.8, 3, 100, 1, "a");
        let b = synthetic(0.3, 3, 100, 1, "b");
        let c = compare(&a, &b, &config(7), &LABELS).unwrap();
        assert!(
            (c.h2_a - 0.8).abs() < 0.15 && (c.h2_b - 0.3).abs() < 0.15,
            "{c:?}"
        );
        assert_eq!(c.difference, c.h2_a - c.h2_b);
        assert!(c.interval.lower > 0.0, "{c:?}");
        assert!(c.interval.lower <= c.difference && c.difference <= c.interval.upper);
        assert_eq!(c.verdict, Verdict::AHigher);
        assert!(c.p_value < 0.01, "{c:?}");
        assert_eq!(c.permutations, 200);
        let swapped = compare(&b, &a, &config(7), &LABELS).unwrap();
        assert_eq!(swapped.verdict, Verdict::BHigher);
        assert!(swapped.interval.upper < 0.0 && swapped.p_value < 0.01);
    }

    #[test]
    fn equal_slopes_mostly_give_no_difference() {
        let mut contained = 0;
        let mut p_values = Vec::new();
        for s in 0..20 {
            let a = synthetic(0.5, 3, 100, 100 + s, "a");
            let b = synthetic(0.5, 3, 100, 100 + s, "b");
            let c = compare(&a, &b, &config(s), &LABELS).unwrap();
            contained += usize::from(c.interval.lower <= 0.0 && 0.0 <= c.interval.upper);
            assert_eq!(
                c.verdict == Verdict::NoDifference,
                c.interval.lower <= 0.0 && 0.0 <= c.interval.upper
            );
            p_values.push(c.p_value);
        }
        assert!(contained >= 17, "{contained} of 20 intervals contain 0");
        let large = p_values.iter().filter(|&&p| p > 0.05).count();
        assert!(large >= 15, "{p_values:?}");
        assert!(p_values.iter().any(|&p| p > 0.3), "{p_values:?}");
    }

    #[test]
    fn run_means_off_the_line_do_not_leak_into_the_p_value() {
        // The same within-run slope, but A's runs sit far apart in offspring mean: centring removes that, so
        // the test sees no difference.
        let b = synthetic(0.5, 3, 100, 5, "b");
        let mut a = synthetic(0.5, 3, 100, 5, "a");
        for (r, run) in a.iter_mut().enumerate() {
            for p in run {
                p.offspring += [-20.0, 0.0, 20.0][r];
            }
        }
        let c = compare(&a, &b, &config(3), &LABELS).unwrap();
        assert!(c.within_run_difference.abs() < 0.2, "{c:?}");
        assert!(c.p_value > 0.05, "{c:?}");
    }

    #[test]
    fn the_same_seed_gives_the_same_result_and_another_differs() {
        let a = synthetic(0.6, 3, 50, 2, "a");
        let b = synthetic(0.4, 3, 50, 2, "b");
        let first = compare(&a, &b, &config(11), &LABELS).unwrap();
        let again = compare(&a, &b, &config(11), &LABELS).unwrap();
        assert_eq!(first, again);
        let other_seed = compare(&a, &b, &config(12), &LABELS).unwrap();
        assert_ne!(first.interval, other_seed.interval);
        assert_eq!(first.difference, other_seed.difference);
        let other_trait = compare(
            &a,
            &b,
            &config(11),
            &["encoding-comparison", "size", "a", "b"],
        );
        assert_ne!(first.interval, other_trait.unwrap().interval);
    }

    #[test]
    fn resampling_keeps_every_run_and_its_count() {
        // Midparent 1000 r + i marks pair i of run r.
        let runs: Vec<Vec<Pair>> = [5usize, 1, 12]
            .iter()
            .enumerate()
            .map(|(r, &n)| {
                (0..n)
                    .map(|i| Pair {
                        midparent: (1000 * r + i) as f64,
                        offspring: 0.0,
                    })
                    .collect()
            })
            .collect();
        let mut rng = seed::stream(4, &[]);
        for _ in 0..50 {
            let resample = resample_within_runs(&runs, &mut rng);
            assert_eq!(resample.len(), 3);
            for (r, (drawn, original)) in resample.iter().zip(&runs).enumerate() {
                assert_eq!(drawn.len(), original.len());
                assert!(
                    drawn.iter().all(|p| original.contains(p)),
                    "run {r}: {drawn:?}"
                );
            }
        }
        // With replacement: twelve draws from twelve pairs repeat one in almost every resample.
        let repeats = (0..50)
            .filter(|_| {
                let mut m: Vec<f64> = resample_within_runs(&runs, &mut rng)[2]
                    .iter()
                    .map(|p| p.midparent)
                    .collect();
                m.sort_by(f64::total_cmp);
                m.windows(2).any(|w| w[0] == w[1])
            })
            .count();
        assert!(repeats >= 45, "{repeats}");
    }

    #[test]
    fn the_verdict_follows_the_interval() {
        let interval = |lower, upper| Interval {
            lower,
            upper,
            used: 1,
            degenerate: 0,
        };
        assert_eq!(Verdict::of(&interval(0.1, 0.5)), Verdict::AHigher);
        assert_eq!(Verdict::of(&interval(-0.5, -0.1)), Verdict::BHigher);
        assert_eq!(Verdict::of(&interval(-0.1, 0.5)), Verdict::NoDifference);
        assert_eq!(Verdict::of(&interval(0.0, 0.5)), Verdict::NoDifference);
        assert_eq!(Verdict::NoDifference.word("tree", "lsystem"), "neither");
        assert_eq!(Verdict::BHigher.word("tree", "lsystem"), "lsystem");
    }

    #[test]
    fn undefined_sides_are_errors_with_a_reason() {
        let b = synthetic(0.5, 2, 20, 6, "b");
        let flat = vec![vec![
            Pair {
                midparent: 1.0,
                offspring: 0.0,
            };
            5
        ]];
        let e = compare(&flat, &b, &config(1), &LABELS).unwrap_err();
        assert_eq!(
            e,
            CompareError::Undefined {
                side: Side::A,
                why: Undefined::ZeroMidparentVariance { value: 1.0, n: 5 }
            }
        );
        assert_eq!(
            e.to_string(),
            "h² of A is undefined: zero variance: all 5 midparent values are 1"
        );
        let none = BootstrapConfig {
            replicates: 0,
            ..config(1)
        };
        assert_eq!(
            compare(&b, &b, &none, &LABELS),
            Err(CompareError::NoInterval(NoInterval::NoReplicates))
        );
    }
}
