//! Realised heritability: the slope of the cumulative response to selection on the cumulative selection
//! differential over the generations of a selection experiment (Falconer & Mackay 1996, ch. 11), with a 95 %
//! interval from the variance of that slope under drift and the sampling error of generation means
//! (Hill 1972), both estimated from the runs.
//!
//! The point estimate is the least-squares line through the origin of cumulative response on cumulative
//! selection differential, unweighted: through the origin because both sums are zero before the first
//! selected generation, unweighted because that is the estimator the literature reports as "realised
//! heritability", so the figures compare with it.
//!
//! Its interval cannot come from the least-squares standard error, nor from resampling generations: the
//! points are running sums, so their errors are autocorrelated. Each generation's response is
//! R_t = h² S_t + d_t + ε_{t+1} − ε_t, with d_t the drift of the genetic mean (independent between
//! generations) and ε_t the error of generation t's mean from its robots' non-genetic deviations. The
//! cumulative response carries a random walk of drift, whose errors add up, plus ε_{k+1} − ε_0, whose errors
//! do not. Treating the responses as independent (the naive standard error, or a bootstrap of generations)
//! counts every ε twice and overstates the error (measured: 95 % intervals that cover a known h² every time);
//! estimating the drift from the residuals is too noisy with a run's few generations (measured: 80–86 %).
//! So, as Hill (1972) does, the variances are the model's expectations at the estimate ĥ² (clipped to
//! [0, 1]), with the run's own numbers: Var ε_t = (1 − ĥ²) s²_t / n_t, s²_t the sample variance of fitness in
//! generation t and n_t its robots with a fitness; Var d_t = ĥ² (1 − ĥ²) s²_t κ_t + ĥ² s²_t / (2 n_{t+1}),
//! the residual breeding values (variance σ²_A (1 − h²)) of the parents weighted by how often each was used
//! (κ_t = Σ w_i² − 1/n_t, w_i robot i's share of the parent slots), plus the children's Mendelian sampling
//! (σ²_A / 2 each). The slope's variance is the sandwich x'Vx / (x'x)² over the cumulative points x, runs
//! independent.
//!
//! Beside it is the per-generation slope through the origin, Σ S R / Σ S², with its standard error under the
//! same error model: the generalised least-squares estimator when drift dominates (the cumulative points'
//! covariance is then proportional to min(i, j), and differencing whitens it).

use super::animal::reml::CHI2_1_95;
use serde::Serialize;
use std::fmt;

/// One generation of selection: its selection differential, the response in its offspring, and what the
/// errors of the response depend on.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Step {
    /// S: mean of the selected parents (once per child) minus the mean of their generation.
    pub selection_differential: f64,
    /// R: mean of the offspring generation minus the mean of the parents' generation.
    pub response: f64,
    /// Sample variances of the trait in the parents' generation and in the offspring generation.
    pub variances: [f64; 2],
    /// Robots with a value in the parents' generation and in the offspring generation.
    pub counts: [usize; 2],
    /// κ = Σ w_i² − 1/n over the parents' generation, w_i robot i's share of the parent slots.
    pub concentration: f64,
}

/// The fewest generations of selection (points of the regression) an estimate takes.
pub const MIN_GENERATIONS: usize = 3;

/// A realised heritability.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Realised {
    /// The slope through the origin of cumulative R on cumulative S.
    pub h2: f64,
    /// Its standard error under drift and the sampling error of means.
    pub se: f64,
    /// Lower end of the 95 % interval, h² − 1.96 SE.
    pub ci_low: f64,
    /// Upper end of the 95 % interval, h² + 1.96 SE.
    pub ci_high: f64,
    /// The slope through the origin of each generation's R on its S.
    pub per_generation: f64,
    /// Its standard error under the same error model.
    pub per_generation_se: f64,
    /// The drift variance of the genetic mean per generation, Var d_t, averaged over the generations.
    pub drift_variance: f64,
    /// Generations of selection used (over every run pooled).
    pub generations: usize,
}

/// Why a realised heritability is not estimable.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum NotEstimable {
    /// Too few generations of selection with a response.
    TooFewGenerations {
        /// Generations available.
        n: usize,
        /// Generations needed.
        needed: usize,
    },
    /// Every selection differential is zero: nothing was selected on, so no response can be attributed to it.
    NoSelectionDifferential {
        /// Generations available.
        n: usize,
    },
}

impl fmt::Display for NotEstimable {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            NotEstimable::TooFewGenerations { n, needed } => write!(
                f,
                "{n} generation{} of selection with a response, at least {needed} needed",
                if *n == 1 { "" } else { "s" }
            ),
            NotEstimable::NoSelectionDifferential { n } => {
                write!(
                    f,
                    "the selection differential is zero in all {n} generations"
                )
            }
        }
    }
}

/// A realised heritability or why there is none; never NaN.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum Outcome {
    /// Estimated.
    Estimated(Realised),
    /// Not estimable, with the reason.
    NotEstimable(NotEstimable),
}

impl Outcome {
    /// The estimate, when there is one.
    pub fn estimate(&self) -> Option<&Realised> {
        match self {
            Outcome::Estimated(r) => Some(r),
            Outcome::NotEstimable(_) => None,
        }
    }
}

/// The cumulative selection differentials of a run's steps.
fn cumulative(steps: &[Step]) -> Vec<f64> {
    steps
        .iter()
        .scan(0.0, |cs, s| {
            *cs += s.selection_differential;
            Some(*cs)
        })
        .collect()
}

/// The realised heritability of the runs given (one run, or the runs of an encoding pooled: one line through
/// the origin fitted to every run's cumulative points, the runs independent). Each run's steps must be
/// consecutive generations.
pub fn estimate(runs: &[Vec<Step>]) -> Outcome {
    let steps = || runs.iter().flatten();
    let n = steps().count();
    if n < MIN_GENERATIONS {
        return Outcome::NotEstimable(NotEstimable::TooFewGenerations {
            n,
            needed: MIN_GENERATIONS,
        });
    }
    // Decided on the values: a sum of squares of non-zero differentials is positive however small they are.
    if steps().all(|s| s.selection_differential == 0.0) {
        return Outcome::NotEstimable(NotEstimable::NoSelectionDifferential { n });
    }
    let (mut sxy, mut sxx) = (0.0, 0.0);
    for run in runs {
        let mut cr = 0.0;
        for (s, cs) in run.iter().zip(cumulative(run)) {
            cr += s.response;
            sxy += cs * cr;
            sxx += cs * cs;
        }
    }
    let h2 = sxy / sxx;
    let s2: f64 = steps().map(|s| s.selection_differential.powi(2)).sum();
    let per_generation = steps()
        .map(|s| s.selection_differential * s.response)
        .sum::<f64>()
        / s2;

    // The error model at ĥ²: ε variances of the two means and the drift of each step.
    let h = h2.clamp(0.0, 1.0);
    let per_robot = |variance: f64, n: usize| if n == 0 { 0.0 } else { variance / n as f64 };
    let v = |s: &Step| {
        [
            (1.0 - h) * per_robot(s.variances[0], s.counts[0]),
            (1.0 - h) * per_robot(s.variances[1], s.counts[1]),
        ]
    };
    let drift = |s: &Step| {
        h * (1.0 - h) * s.variances[0] * s.concentration.max(0.0)
            + h * per_robot(s.variances[0], 2 * s.counts[1])
    };
    let drift_variance = steps().map(drift).sum::<f64>() / n as f64;

    let (mut cumulative_var, mut per_generation_var) = (0.0, 0.0);
    for run in runs {
        let x = cumulative(run);
        // Step t's drift enters every point from t on: Σ_t Var d_t (Σ_{k ≥ t} x_k)².
        let mut tail = 0.0;
        for (s, &xk) in run.iter().zip(&x).rev() {
            tail += xk;
            cumulative_var += drift(s) * tail * tail;
        }
        if let Some(first) = run.first() {
            cumulative_var += v(first)[0] * tail * tail;
        }
        for (s, &xk) in run.iter().zip(&x) {
            cumulative_var += xk * xk * v(s)[1];
            let st = s.selection_differential;
            per_generation_var += st * st * (drift(s) + v(s)[0] + v(s)[1]);
        }
        // Successive responses share a generation mean, with opposite signs.
        for w in run.windows(2) {
            per_generation_var -=
                2.0 * w[0].selection_differential * w[1].selection_differential * v(&w[0])[1];
        }
    }
    let se = cumulative_var.max(0.0).sqrt() / sxx;
    let z = CHI2_1_95.sqrt();
    Outcome::Estimated(Realised {
        h2,
        se,
        ci_low: h2 - z * se,
        ci_high: h2 + z * se,
        per_generation,
        per_generation_se: per_generation_var.max(0.0).sqrt() / s2,
        drift_variance,
        generations: n,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Steps with the given (S, R), every generation of `n` robots with a fitness of variance 1, and parents
    /// used with concentration `kappa`.
    fn steps_with(v: &[(f64, f64)], n: usize, kappa: f64) -> Vec<Step> {
        v.iter()
            .map(|&(selection_differential, response)| Step {
                selection_differential,
                response,
                variances: [1.0; 2],
                counts: [n; 2],
                concentration: kappa,
            })
            .collect()
    }

    fn steps(v: &[(f64, f64)]) -> Vec<Step> {
        steps_with(v, 10, 0.05)
    }

    #[test]
    fn the_slopes_and_their_errors_by_hand() {
        // S = 1, 2, 1 and R = 0.5, 0.8, 0.6: cumulative S = 1, 3, 4 and R = 0.5, 1.3, 1.9;
        // sum CS CR = 0.5 + 3.9 + 7.6 = 12, sum CS² = 1 + 9 + 16 = 26, so h² = 12 / 26 = 6 / 13.
        // Per generation: sum S R = 0.5 + 1.6 + 0.6 = 2.7 over sum S² = 6: 0.45.
        let run = steps(&[(1.0, 0.5), (2.0, 0.8), (1.0, 0.6)]);
        let Outcome::Estimated(r) = estimate(std::slice::from_ref(&run)) else {
            panic!()
        };
        assert!((r.h2 - 6.0 / 13.0).abs() < 1e-12, "{r:?}");
        assert!((r.per_generation - 0.45).abs() < 1e-12, "{r:?}");
        assert_eq!(r.generations, 3);
        // At h² = 6/13, s² = 1, n = 10, κ = 0.05: each mean's ε variance is (7/13) / 10 = 9.1 / 169; the drift
        // (6/13)(7/13)(0.05) + (6/13) / 20 = (2.1 + 3.9) / 169 = 6 / 169.
        let (eps, drift) = (9.1 / 169.0, 6.0 / 169.0);
        assert!((r.drift_variance - drift).abs() < 1e-12, "{r:?}");
        // Tails of CS from each step on: 8, 7, 4, so drift gives 6 (64 + 49 + 16) / 169; ε_0 enters every
        // point, (1 + 3 + 4)² = 64 of it, and each later mean its own point's square, 26 in all.
        let var = drift * 129.0 + eps * (64.0 + 26.0);
        assert!((r.se - var.sqrt() / 26.0).abs() < 1e-12, "{r:?}");
        assert!((r.ci_high - r.h2 - 1.959_964 * r.se).abs() < 1e-6);
        assert!((r.h2 - r.ci_low - 1.959_964 * r.se).abs() < 1e-6);
        // Per generation: Σ S² (drift + 2 ε) less 2 Σ S_t S_t+1 ε for the mean successive responses share.
        let var = 6.0 * (drift + 2.0 * eps) - 2.0 * (2.0 + 2.0) * eps;
        assert!(
            (r.per_generation_se - var.sqrt() / 6.0).abs() < 1e-12,
            "{r:?}"
        );
        // Pooling a second run adds its cumulative points to the same sums, its sums restarting at zero:
        // S = 2, 2 and R = 1, 1 give points (2, 1), (4, 2): 2 + 8 = 10 and 4 + 16 = 20.
        let other = steps(&[(2.0, 1.0), (2.0, 1.0)]);
        let Outcome::Estimated(p) = estimate(&[run, other]) else {
            panic!()
        };
        assert!((p.h2 - 22.0 / 46.0).abs() < 1e-12, "{p:?}");
        assert_eq!(p.generations, 5);
    }

    #[test]
    fn uneven_use_of_parents_widens_the_interval_and_large_generations_narrow_it() {
        let v: Vec<(f64, f64)> = (0..10)
            .map(|t| (1.0, 0.5 + 0.01 * (t % 3) as f64))
            .collect();
        let se = |n, kappa| {
            estimate(&[steps_with(&v, n, kappa)])
                .estimate()
                .expect("an estimate")
                .se
        };
        assert!(se(100, 0.05) > 1.5 * se(100, 0.005), "more drift");
        // Without uneven use every error variance is over the generation size: 100 times the robots, a tenth
        // of the SE.
        let ratio = se(10_000, 0.0) / se(100, 0.0);
        assert!((ratio - 0.1).abs() < 1e-9, "{ratio}");
    }

    #[test]
    fn too_few_generations_or_no_selection_is_not_estimable() {
        let two = steps(&[(1.0, 0.5), (1.0, 0.5)]);
        assert_eq!(
            estimate(&[two]),
            Outcome::NotEstimable(NotEstimable::TooFewGenerations { n: 2, needed: 3 })
        );
        let flat = steps(&[(0.0, 0.1), (0.0, -0.2), (0.0, 0.05)]);
        let none = estimate(&[flat]);
        assert_eq!(
            none,
            Outcome::NotEstimable(NotEstimable::NoSelectionDifferential { n: 3 })
        );
        let Outcome::NotEstimable(why) = none else {
            panic!()
        };
        assert_eq!(
            why.to_string(),
            "the selection differential is zero in all 3 generations"
        );
        assert_eq!(estimate(&[]).estimate(), None);
    }
}
