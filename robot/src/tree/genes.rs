//! Oscillator genes: their ranges, random draws, checks and Gaussian perturbation.

use super::error::TreeError;
use crate::brain::Oscillator;
use crate::rng::standard_normal;
use rand::{Rng, RngExt};

/// Shortest oscillator period, in seconds.
pub const PERIOD_MIN: f64 = 0.25;
/// Longest oscillator period, in seconds.
pub const PERIOD_MAX: f64 = 5.0;

/// Oscillator genes drawn as the paper's random individuals have them: period U(0.25, 5), phase and
/// amplitude U(0, 1).
pub fn random_oscillator(rng: &mut impl Rng) -> Oscillator {
    let period = rng.random_range(PERIOD_MIN..PERIOD_MAX);
    let phase = rng.random::<f64>();
    let amplitude = rng.random::<f64>();
    Oscillator {
        period,
        phase,
        amplitude,
    }
}

/// Checks that every gene is finite and in range; `path` names the joint in the error.
pub fn check(osc: &Oscillator, path: impl FnOnce() -> String) -> Result<(), TreeError> {
    let problem = if !(PERIOD_MIN..=PERIOD_MAX).contains(&osc.period) {
        Some(("period", osc.period, "[0.25, 5]"))
    } else if !(0.0..1.0).contains(&osc.phase) {
        Some(("phase", osc.phase, "[0, 1)"))
    } else if !(0.0..=1.0).contains(&osc.amplitude) {
        Some(("amplitude", osc.amplitude, "[0, 1]"))
    } else {
        None
    };
    match problem {
        None => Ok(()),
        Some((gene, value, range)) => Err(TreeError::BadGene {
            gene,
            value,
            range,
            path: path(),
        }),
    }
}

/// Adds N(0, sigma) to each gene, then brings it back into range: amplitude and period clamped, phase
/// wrapped (it is an angle). Draws three normals in the order period, phase, amplitude.
pub fn perturb(osc: &mut Oscillator, sigma: f64, rng: &mut impl Rng) {
    let dp = sigma * standard_normal(rng);
    let dh = sigma * standard_normal(rng);
    let da = sigma * standard_normal(rng);
    osc.period = clamp_or(osc.period + dp, PERIOD_MIN, PERIOD_MAX, osc.period);
    osc.phase = wrap_unit(osc.phase + dh, osc.phase);
    osc.amplitude = clamp_or(osc.amplitude + da, 0.0, 1.0, osc.amplitude);
}

/// `x` clamped to [lo, hi], or `fallback` when `x` is NaN (a NaN sigma from a config must not spread).
fn clamp_or(x: f64, lo: f64, hi: f64, fallback: f64) -> f64 {
    if x.is_nan() {
        fallback.clamp(lo, hi)
    } else {
        x.clamp(lo, hi)
    }
}

/// `x` wrapped into [0, 1), or `fallback` when `x` is not finite.
pub(crate) fn wrap_unit(x: f64, fallback: f64) -> f64 {
    if !x.is_finite() {
        return if (0.0..1.0).contains(&fallback) {
            fallback
        } else {
            0.0
        };
    }
    let w = x - x.floor();
    // A tiny negative x gives 1 - epsilon, which can round up to exactly 1.
    if w >= 1.0 { 0.0 } else { w }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::rng::{Purpose, stream};

    #[test]
    fn random_genes_are_in_range() {
        let mut rng = stream(3, Purpose::Genesis, 0, 0);
        for _ in 0..10_000 {
            let o = random_oscillator(&mut rng);
            check(&o, String::new).unwrap();
        }
    }

    #[test]
    fn perturbation_clamps_and_wraps() {
        let mut rng = stream(4, Purpose::Mutation, 0, 0);
        let mut saw = [false; 4];
        for _ in 0..10_000 {
            let mut o = Oscillator {
                period: 4.9,
                phase: 0.95,
                amplitude: 0.05,
            };
            let before = o;
            perturb(&mut o, 0.3, &mut rng);
            check(&o, String::new).unwrap();
            saw[0] |= o.period == PERIOD_MAX;
            saw[1] |= o.amplitude == 0.0;
            // Wrapped past 1: the new phase is small although the old one was 0.95.
            saw[2] |= o.phase < 0.5;
            saw[3] |= o.period != before.period && o.period < PERIOD_MAX;
        }
        assert_eq!(saw, [true; 4]);
    }

    #[test]
    fn phase_wrapping_never_reaches_one() {
        assert_eq!(wrap_unit(-1e-18, 0.5), 0.0);
        assert_eq!(wrap_unit(1.0, 0.5), 0.0);
        assert_eq!(wrap_unit(1.25, 0.5), 0.25);
        assert_eq!(wrap_unit(-0.25, 0.5), 0.75);
        assert_eq!(wrap_unit(f64::NAN, 0.5), 0.5);
        assert_eq!(wrap_unit(f64::INFINITY, 7.0), 0.0);
    }

    #[test]
    fn a_nan_sigma_leaves_genes_valid() {
        let mut rng = stream(5, Purpose::Mutation, 0, 0);
        let mut o = Oscillator {
            period: 1.0,
            phase: 0.5,
            amplitude: 0.5,
        };
        perturb(&mut o, f64::NAN, &mut rng);
        assert_eq!(
            o,
            Oscillator {
                period: 1.0,
                phase: 0.5,
                amplitude: 0.5
            }
        );
    }

    #[test]
    fn check_names_the_gene() {
        let bad = Oscillator {
            period: 1.0,
            phase: 1.0,
            amplitude: 0.5,
        };
        let err = check(&bad, || "core.front".into()).unwrap_err();
        assert!(matches!(err, TreeError::BadGene { gene: "phase", .. }));
        assert!(err.to_string().contains("core.front"), "{err}");
        let nan = Oscillator {
            period: f64::NAN,
            ..bad
        };
        assert!(matches!(
            check(&nan, String::new),
            Err(TreeError::BadGene { gene: "period", .. })
        ));
    }
}
