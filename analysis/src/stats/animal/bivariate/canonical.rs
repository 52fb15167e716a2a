//! The canonical transformation of two traits, as 2 × 2 algebra.
//!
//! Any genetic covariance G₀ (positive semi-definite) and residual covariance R₀ (positive definite) of two
//! traits can be written G₀ = T Λ T', R₀ = T T' with Λ = diag(λ₁, λ₂) ≥ 0 (the eigenvalues of R₀⁻¹G₀) and
//! T invertible: the traits are T times two canonical traits that are independent, each with σ²_A = λ_k and
//! σ²_E = 1. With both traits recorded on the same animals with the same fixed effects, the REML
//! log-likelihood then splits (M = T⁻¹, n = N − p):
//!
//! ```text
//! −2ℓ = 2n log 2π + 2 log|A| + Σ_k [ log|C̃(λ_k)| + m_k' S(λ_k) m_k ] − 2n log|det M|
//! ```
//!
//! where m_k is row k of M and S(α) the 2 × 2 matrix y_i' P̃(α) y_j of the univariate equations at variance
//! ratio α (P̃ = σ²_E P of the model with σ²_A / σ²_E = α). Everything that needs the equations is a function
//! of one λ at a time ([`Kernel`]); what is left is the part −2ℓ = constant + [`Part`], written here.
//!
//! For given λ the best M has a closed form ([`best_transformation`]): its rows are the generalised
//! eigenvectors of (S(λ₁), S(λ₂)). With one more constraint, a given r_G, the best M is found along a curve
//! ([`super::constrained`]), through the angles of T's rows ([`at_angles`]).

/// A 2 × 2 matrix, by rows.
pub type Mat2 = [[f64; 2]; 2];

/// What the equations give at one canonical variance ratio α: log|C̃(α)| and S_ij = y_i' P̃(α) y_j.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Kernel {
    /// log|C̃(α)|.
    pub log_det: f64,
    /// y_i' P̃(α) y_j for the two (standardised) traits.
    pub s: Mat2,
}

/// The part of −2ℓ that depends on the parameters, and the transformation T that gives it.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Part {
    /// log|C̃(λ₁)| + log|C̃(λ₂)| + Σ_k m_k' S(λ_k) m_k − 2n log|det M|.
    pub value: f64,
    /// T = M⁻¹: the traits in terms of the canonical traits.
    pub t: Mat2,
}

/// G₀ = T Λ T'.
pub fn genetic(t: &Mat2, lambda: [f64; 2]) -> Mat2 {
    let mut g = [[0.0; 2]; 2];
    for (i, row) in g.iter_mut().enumerate() {
        for (j, v) in row.iter_mut().enumerate() {
            *v = (0..2).map(|k| t[i][k] * lambda[k] * t[j][k]).sum();
        }
    }
    g
}

/// R₀ = T T'.
pub fn residual(t: &Mat2) -> Mat2 {
    genetic(t, [1.0, 1.0])
}

/// The correlation of a covariance matrix, none when a variance is not positive.
pub fn correlation(m: &Mat2) -> Option<f64> {
    let d = m[0][0] * m[1][1];
    (m[0][0] > 0.0 && m[1][1] > 0.0).then(|| m[0][1] / d.sqrt())
}

/// |m|.
pub fn determinant(m: &Mat2) -> f64 {
    m[0][0] * m[1][1] - m[0][1] * m[1][0]
}

/// m⁻¹, none when m is singular.
pub fn inverse(m: &Mat2) -> Option<Mat2> {
    let d = determinant(m);
    (d != 0.0 && d.is_finite()).then(|| [[m[1][1] / d, -m[0][1] / d], [-m[1][0] / d, m[0][0] / d]])
}

/// The lower Cholesky factor of a symmetric positive definite matrix.
pub fn cholesky(m: &Mat2) -> Option<Mat2> {
    if m[0][0].is_nan() || m[0][0] <= 0.0 {
        return None;
    }
    let l00 = m[0][0].sqrt();
    let l10 = m[1][0] / l00;
    let rest = m[1][1] - l10 * l10;
    (rest > 0.0).then(|| [[l00, 0.0], [l10, rest.sqrt()]])
}

/// Eigenvalues (ascending) and unit eigenvectors (as rows, in the same order) of a symmetric matrix.
pub fn symmetric_eigen(m: &Mat2) -> ([f64; 2], [[f64; 2]; 2]) {
    let (a, b, c) = (m[0][0], 0.5 * (m[0][1] + m[1][0]), m[1][1]);
    let theta = 0.5 * (2.0 * b).atan2(a - c);
    let (s, co) = theta.sin_cos();
    let first = a * co * co + 2.0 * b * s * co + c * s * s;
    let second = a * s * s - 2.0 * b * s * co + c * co * co;
    if first <= second {
        ([first, second], [[co, s], [-s, co]])
    } else {
        ([second, first], [[-s, co], [co, s]])
    }
}

/// The best transformation for canonical variances whose kernels are `k`, in closed form.
///
/// Setting the derivative of Σ_k m_k'S_k m_k − 2n log|det M| to zero gives m_j'S_k m_k = n δ_jk, so both
/// rows are generalised eigenvectors of (S₁, S₂), scaled to m_k'S_k m_k = n. With S₂ = LL', the eigenvectors
/// q of L⁻¹S₁L⁻ᵀ (eigenvalues γ) give u = L⁻ᵀq with u'S₁u = γ and u'S₂u = 1; of the two ways to assign them
/// the better gives the first canonical trait the smaller γ, and then
/// Σ_k m_k'S_k m_k − 2n log|det M| = 2n − 2n log n + n log γ_min + n log|S₂|.
/// None when a kernel's S is not positive definite (traits that are one trait up to scale).
pub fn best_transformation(k: [&Kernel; 2], n: f64) -> Option<Part> {
    let l = cholesky(&k[1].s)?;
    let l_inv = inverse(&l)?;
    // C = L⁻¹ S₁ L⁻ᵀ.
    let c = product(&product(&l_inv, &k[0].s), &transpose(&l_inv));
    let (gamma, q) = symmetric_eigen(&c);
    if gamma[0].is_nan() || gamma[0] <= 0.0 {
        return None;
    }
    let l_inv_t = transpose(&l_inv);
    let u = |q: &[f64; 2]| [0, 1].map(|i| l_inv_t[i][0] * q[0] + l_inv_t[i][1] * q[1]);
    let (rho1, rho2) = ((n / gamma[0]).sqrt(), n.sqrt());
    let m = [u(&q[0]).map(|v| rho1 * v), u(&q[1]).map(|v| rho2 * v)];
    let t = inverse(&m)?;
    let f = 2.0 * n - 2.0 * n * n.ln() + n * gamma[0].ln() + n * determinant(&k[1].s).ln();
    Some(Part {
        value: k[0].log_det + k[1].log_det + f,
        t,
    })
}

/// The best transformation whose rows of T point at angles `alpha` (trait 1) and `beta` (trait 2) in the
/// plane of the canonical traits, the rows' lengths at their best: the closed form of the scales.
///
/// With T = D V, V's rows (cos α, sin α) and (cos β, sin β) and D diagonal, M = V⁻¹D⁻¹ and
/// Σ_k m_k'S_k m_k = δ'Bδ with δ = diag(D⁻¹) and B = Σ_k (w_k w_k') ∘ S_k, w_k row k of V⁻¹. Minimising
/// δ'Bδ − 2n log(δ₁δ₂) + 2n log|det V| over δ > 0 gives (Bδ)_i δ_i = n, δ₂/δ₁ = √(B₁₁/B₂₂), and the value
/// 2n − 2n log n + 2n log(√(b₁₁b₂₂) + b₁₂) − 2n log|sin(β − α)| with b = det(V)² B. None for parallel rows.
pub fn at_angles(k: [&Kernel; 2], n: f64, alpha: f64, beta: f64) -> Option<Part> {
    let (sa, ca) = alpha.sin_cos();
    let (sb, cb) = beta.sin_cos();
    let d = (beta - alpha).sin();
    let (s1, s2) = (&k[0].s, &k[1].s);
    let bxx = sb * sb * s1[0][0] + cb * cb * s2[0][0];
    let byy = sa * sa * s1[1][1] + ca * ca * s2[1][1];
    let bxy = -(sb * sa * s1[0][1] + cb * ca * s2[0][1]);
    let q = (bxx * byy).sqrt() + bxy;
    if q.is_nan() || q <= 0.0 || d.abs() < 1e-12 {
        return None;
    }
    let f = 2.0 * n - 2.0 * n * n.ln() + 2.0 * n * q.ln() - 2.0 * n * d.abs().ln();
    // δ₁² = n / (B₁₁ + B₁₂ √(B₁₁/B₂₂)), B = b / d².
    let ratio = (bxx / byy).sqrt();
    let delta1 = (n * d * d / (bxx + bxy * ratio)).sqrt();
    let delta2 = delta1 * ratio;
    let t = [[ca / delta1, sa / delta1], [cb / delta2, sb / delta2]];
    Some(Part {
        value: k[0].log_det + k[1].log_det + f,
        t,
    })
}

/// The angles of T's rows: the inverse of [`at_angles`]'s parameterisation.
#[cfg(test)]
pub fn angles(t: &Mat2) -> (f64, f64) {
    (t[0][1].atan2(t[0][0]), t[1][1].atan2(t[1][0]))
}

/// r_G = cos(ψ(α) − ψ(β)) of rows at angles α and β, ψ(θ) the angle of (√λ₁ cos θ, √λ₂ sin θ): the
/// genetic correlation depends on the rows' directions and Λ, not on their lengths.
#[cfg(test)]
pub fn correlation_at_angles(lambda: [f64; 2], alpha: f64, beta: f64) -> Option<f64> {
    let (sa, ca) = alpha.sin_cos();
    let (sb, cb) = beta.sin_cos();
    let gxx = lambda[0] * ca * ca + lambda[1] * sa * sa;
    let gyy = lambda[0] * cb * cb + lambda[1] * sb * sb;
    let gxy = lambda[0] * ca * cb + lambda[1] * sa * sb;
    (gxx > 0.0 && gyy > 0.0).then(|| gxy / (gxx * gyy).sqrt())
}

/// The transformation of a given (G₀, R₀): M with M R₀ M' = I and M G₀ M' = Λ, and Λ. None unless R₀ is
/// positive definite and G₀ positive semi-definite.
pub fn canonical_of(genetic: &Mat2, residual: &Mat2) -> Option<(Mat2, [f64; 2])> {
    let l = cholesky(residual)?;
    let l_inv = inverse(&l)?;
    let c = product(&product(&l_inv, genetic), &transpose(&l_inv));
    let (lambda, q) = symmetric_eigen(&c);
    if lambda[0] < -1e-12 * lambda[1].abs().max(1e-300) {
        return None;
    }
    // M = Q' L⁻¹, Q's columns the eigenvectors (here q's rows).
    let m = product(&q, &l_inv);
    Some((m, lambda.map(|v| v.max(0.0))))
}

/// The part of −2ℓ at a transformation M and canonical variances whose kernels are `k`.
pub fn part_at(k: [&Kernel; 2], n: f64, m: &Mat2) -> f64 {
    let quadratic: f64 = (0..2)
        .map(|c| {
            let s = &k[c].s;
            let row = &m[c];
            (0..2)
                .map(|i| (0..2).map(|j| row[i] * s[i][j] * row[j]).sum::<f64>())
                .sum::<f64>()
        })
        .sum();
    k[0].log_det + k[1].log_det + quadratic - 2.0 * n * determinant(m).abs().ln()
}

/// a b.
pub fn product(a: &Mat2, b: &Mat2) -> Mat2 {
    [0, 1].map(|i| [0, 1].map(|j| a[i][0] * b[0][j] + a[i][1] * b[1][j]))
}

/// a'.
pub fn transpose(a: &Mat2) -> Mat2 {
    [[a[0][0], a[1][0]], [a[0][1], a[1][1]]]
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kernels() -> [Kernel; 2] {
        [
            Kernel {
                log_det: 1.5,
                s: [[80.0, 31.0], [31.0, 60.0]],
            },
            Kernel {
                log_det: -0.25,
                s: [[95.0, 12.0], [12.0, 70.0]],
            },
        ]
    }

    #[test]
    fn the_closed_form_is_the_minimum_over_the_angles_and_its_own_value() {
        let k = kernels();
        let n = 100.0;
        let best = best_transformation([&k[0], &k[1]], n).unwrap();
        // Its value is the part at its own M.
        let m = inverse(&best.t).unwrap();
        assert!((part_at([&k[0], &k[1]], n, &m) - best.value).abs() < 1e-9);
        // And at its own angles, through the other parameterisation.
        let (a, b) = angles(&best.t);
        let same = at_angles([&k[0], &k[1]], n, a, b).unwrap();
        assert!((same.value - best.value).abs() < 1e-9, "{same:?} {best:?}");
        for i in 0..2 {
            for j in 0..2 {
                assert!((same.t[i][j] - best.t[i][j]).abs() < 1e-9);
            }
        }
        // No pair of angles does better.
        let steps = 180;
        for i in 0..steps {
            for j in 0..2 * steps {
                let (a, b) = (
                    i as f64 * std::f64::consts::PI / steps as f64,
                    j as f64 * std::f64::consts::PI / steps as f64,
                );
                if let Some(p) = at_angles([&k[0], &k[1]], n, a, b) {
                    assert!(p.value >= best.value - 1e-9, "{a} {b}: {}", p.value);
                }
            }
        }
    }

    #[test]
    fn a_given_covariance_pair_goes_to_its_canonical_form_and_back() {
        let g = [[0.6, 0.25], [0.25, 0.4]];
        let r = [[0.5, -0.1], [-0.1, 0.7]];
        let (m, lambda) = canonical_of(&g, &r).unwrap();
        let t = inverse(&m).unwrap();
        let (g2, r2) = (genetic(&t, lambda), residual(&t));
        for i in 0..2 {
            for j in 0..2 {
                assert!((g2[i][j] - g[i][j]).abs() < 1e-12);
                assert!((r2[i][j] - r[i][j]).abs() < 1e-12);
            }
        }
        let (a, b) = angles(&t);
        let rg = correlation_at_angles(lambda, a, b).unwrap();
        assert!((rg - correlation(&g).unwrap()).abs() < 1e-12);
        // A singular G₀: one canonical variance is zero.
        let (_, lambda) = canonical_of(&[[1.0, 2.0], [2.0, 4.0]], &r).unwrap();
        assert!(lambda[0].abs() < 1e-12);
        assert!(canonical_of(&g, &[[1.0, 1.0], [1.0, 1.0]]).is_none());
    }
}
