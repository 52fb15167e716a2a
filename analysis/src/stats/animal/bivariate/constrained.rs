//! The best transformation when the genetic correlation is held at a given r: the inner problem of r_G's
//! profile likelihood.
//!
//! For canonical variances λ₁, λ₂ > 0, r_G depends only on the angles α, β of T's rows, as
//! cos(ψ(α) − ψ(β)) with ψ(θ) the angle of (√λ₁ cos θ, √λ₂ sin θ) ([`canonical::correlation_at_angles`]);
//! the rows' lengths have a closed form ([`canonical::at_angles`]). So r_G = r is the curve
//! ψ(β) = ψ(α) + arccos r, one angle ψ ∈ [0, π) along it (turning both rows by π, or mirroring the
//! canonical traits, is the same model, which leaves one branch and half a turn). With λ₁ ≪ λ₂ the
//! curve turns sharply: the part of it with α near 0 is short in α and long in ψ, that with ψ near π/2
//! short in ψ and long in α; the search starts from a grid uniform in ψ, in α and in β together, so that
//! neither is missed, and Brent's method refines the best point.
//!
//! A canonical variance of zero makes G₀ of rank one (r_G = ±1), or, with a row of T along that canonical
//! trait, gives one trait no genetic variance; such a model has no r_G of its own but is the limit of models
//! with any r_G, so it is the supremum wherever it is better ([`without_genetic_variance`]).

use super::super::search;
use super::canonical::{self, Kernel, Part};
use std::f64::consts::PI;

/// Points of each of the three grids along the curve.
const GRID: usize = 64;

/// Absolute tolerance on an angle.
const ANGLE_TOLERANCE: f64 = 1e-10;

/// The best transformation for canonical variances `lambda` (with kernels `k`) among those whose G₀ has
/// genetic correlation `r` (or whose limit it is); none when no such transformation exists (a G₀ of full
/// rank cannot have |r_G| = 1).
pub fn best_with_correlation(k: [&Kernel; 2], lambda: [f64; 2], n: f64, r: f64) -> Option<Part> {
    let zero = [lambda[0] <= 0.0, lambda[1] <= 0.0];
    match zero {
        // G₀ = 0: every r_G is a limit of nearby models.
        [true, true] => canonical::best_transformation(k, n),
        [false, false] if r.abs() >= 1.0 => None,
        [false, false] => on_curve(k, lambda, n, r),
        _ => {
            let null = if zero[0] { 0 } else { 1 };
            let limit = without_genetic_variance(k, n, null);
            if r.abs() < 1.0 {
                return limit;
            }
            // G₀ = λ t t' with t the other canonical trait's column of T: r_G is the sign of its product.
            let other = 1 - null;
            let free = canonical::best_transformation(k, n)
                .filter(|p| p.t[0][other] * p.t[1][other] * r >= 0.0);
            better(free, limit)
        }
    }
}

/// The better (lower part) of two candidates.
fn better(a: Option<Part>, b: Option<Part>) -> Option<Part> {
    match (a, b) {
        (Some(a), Some(b)) => Some(if a.value <= b.value { a } else { b }),
        (a, b) => a.or(b),
    }
}

/// The best transformation with one trait's row of T along canonical trait `null` (whose λ is zero), so
/// that the trait has no genetic variance: either trait, the other row's angle free.
pub fn without_genetic_variance(k: [&Kernel; 2], n: f64, null: usize) -> Option<Part> {
    let angle = if null == 0 { 0.0 } else { 0.5 * PI };
    better(along_row(k, n, 0, angle), along_row(k, n, 1, angle))
}

/// The best transformation with trait `fixed`'s row of T at `angle`, the other's angle free.
fn along_row(k: [&Kernel; 2], n: f64, fixed: usize, angle: f64) -> Option<Part> {
    let part = |other: f64| {
        if fixed == 0 {
            canonical::at_angles(k, n, angle, other)
        } else {
            canonical::at_angles(k, n, other, angle)
        }
    };
    let candidates: Vec<f64> = (0..2 * GRID).map(|j| j as f64 * PI / GRID as f64).collect();
    let (best, _) = periodic_minimum(
        |x| part(x).map_or(f64::INFINITY, |p| p.value),
        candidates,
        2.0 * PI,
    )?;
    part(best)
}

/// The best transformation on the curve r_G = r, for λ₁, λ₂ > 0 and |r| < 1.
fn on_curve(k: [&Kernel; 2], lambda: [f64; 2], n: f64, r: f64) -> Option<Part> {
    let gap = r.acos();
    let (s1, s2) = (lambda[0].sqrt(), lambda[1].sqrt());
    // A row's angle θ from its ψ and back.
    let row_angle = |psi: f64| (psi.sin() / s2).atan2(psi.cos() / s1);
    let psi_of = |theta: f64| (s2 * theta.sin()).atan2(s1 * theta.cos());
    let part = |psi: f64| canonical::at_angles(k, n, row_angle(psi), row_angle(psi + gap));
    let mut candidates = Vec::with_capacity(3 * GRID);
    for j in 0..GRID {
        let u = j as f64 * PI / GRID as f64;
        candidates.push(u);
        candidates.push(psi_of(u).rem_euclid(PI));
        candidates.push((psi_of(u) - gap).rem_euclid(PI));
    }
    let (best, _) = periodic_minimum(
        |psi| part(psi).map_or(f64::INFINITY, |p| p.value),
        candidates,
        PI,
    )?;
    part(best)
}

/// The minimum of a function of period `period`: the best of `candidates` (any order, within one period),
/// refined by Brent's method between its neighbours. None when no candidate is finite.
fn periodic_minimum(
    mut f: impl FnMut(f64) -> f64,
    mut candidates: Vec<f64>,
    period: f64,
) -> Option<(f64, f64)> {
    candidates.sort_by(f64::total_cmp);
    candidates.dedup_by(|a, b| (*a - *b).abs() < 1e-14);
    let values: Vec<f64> = candidates.iter().map(|&x| f(x)).collect();
    let (i, &best) = values
        .iter()
        .enumerate()
        .filter(|(_, v)| v.is_finite())
        .min_by(|a, b| a.1.total_cmp(b.1))?;
    let last = candidates.len() - 1;
    let below = if i == 0 {
        candidates[last] - period
    } else {
        candidates[i - 1]
    };
    let above = if i == last {
        candidates[0] + period
    } else {
        candidates[i + 1]
    };
    Some(search::minimize(
        f,
        below,
        above,
        candidates[i],
        best,
        ANGLE_TOLERANCE,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kernels() -> [Kernel; 2] {
        [
            Kernel {
                log_det: 0.0,
                s: [[80.0, 31.0], [31.0, 60.0]],
            },
            Kernel {
                log_det: 0.0,
                s: [[95.0, 12.0], [12.0, 70.0]],
            },
        ]
    }

    /// The best part along the curve r_G = r by a dense scan of both branches ψ(β) = ψ(α) ± arccos r, each
    /// row's angle from its ψ: what the grid and Brent's refinement (on one branch) must reach.
    fn dense_scan(k: [&Kernel; 2], lambda: [f64; 2], n: f64, r: f64) -> f64 {
        let (s1, s2) = (lambda[0].sqrt(), lambda[1].sqrt());
        let row_angle = |psi: f64| (psi.sin() / s2).atan2(psi.cos() / s1);
        let mut best = f64::INFINITY;
        let steps = 200_000;
        for branch in [1.0, -1.0] {
            for i in 0..steps {
                let psi = i as f64 * PI / steps as f64;
                let (a, b) = (row_angle(psi), row_angle(psi + branch * r.acos()));
                let rg = canonical::correlation_at_angles(lambda, a, b).unwrap();
                assert!((rg - r).abs() < 1e-9);
                if let Some(p) = canonical::at_angles(k, n, a, b) {
                    best = best.min(p.value);
                }
            }
        }
        best
    }

    #[test]
    fn the_curve_search_finds_the_best_transformation_with_the_given_correlation() {
        let k = kernels();
        let k = [&k[0], &k[1]];
        let n = 100.0;
        let free = canonical::best_transformation(k, n).unwrap();
        for (lambda, r) in [
            ([0.3, 1.2], 0.5),
            ([0.3, 1.2], -0.7),
            ([0.02, 2.0], 0.95),
            ([1e-4, 2.0], 0.3),
        ] {
            let p = best_with_correlation(k, lambda, n, r).unwrap();
            let g = canonical::genetic(&p.t, lambda);
            let rg = canonical::correlation(&g).unwrap();
            assert!((rg - r).abs() < 1e-8, "λ {lambda:?}: r_G {rg} for {r}");
            assert!(p.value >= free.value - 1e-9);
            let dense = dense_scan(k, lambda, n, r);
            assert!(
                p.value <= dense + 1e-7,
                "λ {lambda:?}, r {r}: {} vs a dense scan's {dense}",
                p.value
            );
        }
        assert!(best_with_correlation(k, [0.3, 1.2], n, 1.0).is_none());
    }

    #[test]
    fn a_zero_canonical_variance_gives_rank_one_or_the_limit_without_genetic_variance() {
        let k = kernels();
        let k = [&k[0], &k[1]];
        let n = 100.0;
        let free = canonical::best_transformation(k, n).unwrap();
        let plus = best_with_correlation(k, [0.0, 1.0], n, 1.0).unwrap();
        let minus = best_with_correlation(k, [0.0, 1.0], n, -1.0).unwrap();
        // One of the signs is the free optimum.
        assert!((plus.value.min(minus.value) - free.value).abs() < 1e-9);
        let limit = best_with_correlation(k, [0.0, 1.0], n, 0.2).unwrap();
        let g = canonical::genetic(&limit.t, [0.0, 1.0]);
        assert!(g[0][0].abs() < 1e-12 || g[1][1].abs() < 1e-12, "{g:?}");
        // Near the boundary the curve's optimum tends to the limit.
        let near = best_with_correlation(k, [1e-9, 1.0], n, 0.2).unwrap();
        assert!(
            (near.value - limit.value).abs() < 1e-2,
            "{} vs {}",
            near.value,
            limit.value
        );
    }
}
