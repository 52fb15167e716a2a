//! The mixed-model equations of both traits at one canonical heritability, and the likelihood built from
//! them: every factorisation the bivariate model needs is of the univariate equations at one variance ratio,
//! solved for both traits at once, and kept.

use super::super::equations::Equations;
use super::super::fixed::FixedEffects;
use super::BivariateError;
use super::canonical::{self, Kernel, Mat2, Part};
use super::constrained;
use std::collections::HashMap;

/// The kernels of one pair of (standardised) traits, computed on demand and kept by canonical h².
pub struct Kernels<'a> {
    equations: &'a mut Equations,
    x: &'a FixedEffects,
    y: [&'a [f64]; 2],
    cache: HashMap<u64, Kernel>,
    /// The first failure, if any (the searches see −∞ there).
    pub error: Option<BivariateError>,
    /// Factorisations done.
    pub factorisations: usize,
}

impl<'a> Kernels<'a> {
    /// Kernels of `y` (two traits, standardised, in record order) on these equations.
    pub fn new(
        equations: &'a mut Equations,
        x: &'a FixedEffects,
        y: [&'a [f64]; 2],
    ) -> Kernels<'a> {
        Kernels {
            equations,
            x,
            y,
            cache: HashMap::new(),
            error: None,
            factorisations: 0,
        }
    }

    /// The kernel at canonical heritability `h` (σ²_A / σ²_E = h / (1 − h)); none after a failure, which is
    /// kept in `error`.
    pub fn at(&mut self, h: f64) -> Option<Kernel> {
        if let Some(k) = self.cache.get(&h.to_bits()) {
            return Some(*k);
        }
        let alpha = h / (1.0 - h);
        self.factorisations += 1;
        let solutions = match self.equations.solve_each(alpha, self.x, &self.y) {
            Ok(s) => s,
            Err(_) => {
                self.error
                    .get_or_insert(BivariateError::NotPositiveDefinite { h2: h });
                return None;
            }
        };
        let form = |i: usize, j: usize| {
            self.equations.residual_cross_form(
                alpha,
                self.x,
                (self.y[i], &solutions[i]),
                (self.y[j], &solutions[j]),
            )
        };
        let cross = form(0, 1);
        let kernel = Kernel {
            log_det: solutions[0].log_det,
            s: [[form(0, 0), cross], [cross, form(1, 1)]],
        };
        if !kernel.s.iter().flatten().all(|v| v.is_finite()) || !kernel.log_det.is_finite() {
            self.error
                .get_or_insert(BivariateError::NotPositiveDefinite { h2: h });
            return None;
        }
        self.cache.insert(h.to_bits(), kernel);
        Some(kernel)
    }
}

/// The REML log-likelihood of the bivariate model as a function of the canonical heritabilities (the
/// transformation at its best, free or with r_G held).
pub struct Likelihood<'a> {
    /// The kernels.
    pub kernels: Kernels<'a>,
    /// N − p, the degrees of freedom of each trait.
    pub n: f64,
    /// 2n log 2π + 2 log|A| + 2n Σ log sd_k: with the part, −2ℓ on the traits' own scale.
    pub constant: f64,
}

/// A point of the likelihood: ℓ, the canonical heritabilities and variances, and the transformation.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Point {
    /// The REML log-likelihood.
    pub log_likelihood: f64,
    /// Canonical heritabilities.
    pub h: [f64; 2],
    /// Canonical variances λ_k = h_k / (1 − h_k) (σ²_E of each canonical trait is 1).
    pub lambda: [f64; 2],
    /// T, standardised traits = T · canonical traits.
    pub t: Mat2,
}

impl Point {
    /// G₀ of the standardised traits.
    pub fn genetic(&self) -> Mat2 {
        canonical::genetic(&self.t, self.lambda)
    }

    /// R₀ of the standardised traits.
    pub fn residual(&self) -> Mat2 {
        canonical::residual(&self.t)
    }
}

impl Likelihood<'_> {
    fn point(&self, h: [f64; 2], part: Part) -> Point {
        Point {
            log_likelihood: -0.5 * (self.constant + part.value),
            h,
            lambda: h.map(|v| v / (1.0 - v)),
            t: part.t,
        }
    }

    /// The maximum over the transformation at canonical heritabilities `h` (closed form).
    pub fn free(&mut self, h: [f64; 2]) -> Option<Point> {
        let k = [self.kernels.at(h[0])?, self.kernels.at(h[1])?];
        let part = canonical::best_transformation([&k[0], &k[1]], self.n)?;
        Some(self.point(h, part))
    }

    /// The maximum over the transformations whose G₀ has genetic correlation `r`.
    pub fn with_correlation(&mut self, h: [f64; 2], r: f64) -> Option<Point> {
        let k = [self.kernels.at(h[0])?, self.kernels.at(h[1])?];
        let lambda = h.map(|v| v / (1.0 - v));
        let part = constrained::best_with_correlation([&k[0], &k[1]], lambda, self.n, r)?;
        Some(self.point(h, part))
    }

    /// ℓ at a given transformation M (M R₀ M' = I) and canonical heritabilities.
    pub fn at(&mut self, h: [f64; 2], m: &Mat2) -> Option<f64> {
        let k = [self.kernels.at(h[0])?, self.kernels.at(h[1])?];
        Some(-0.5 * (self.constant + canonical::part_at([&k[0], &k[1]], self.n, m)))
    }
}
