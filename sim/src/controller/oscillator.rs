//! The tree encoding's open-loop oscillators: target = amplitude * sin(2 pi (t / period - phase)).

use super::BrainError;
use robot::brain::Oscillator;

/// One oscillator per joint, evaluated at the tick time.
#[derive(Debug, Clone)]
pub struct Oscillators {
    genes: Vec<Oscillator>,
}

impl Oscillators {
    /// Checks the genes: a period must be positive and every gene finite.
    pub fn new(genes: &[Oscillator]) -> Result<Oscillators, BrainError> {
        for (i, g) in genes.iter().enumerate() {
            let finite = g.period.is_finite() && g.phase.is_finite() && g.amplitude.is_finite();
            if !finite || g.period <= 0.0 {
                return Err(BrainError::Invalid(format!(
                    "oscillator {i} has period {}, phase {}, amplitude {}: the period must be positive \
                     and every gene finite",
                    g.period, g.phase, g.amplitude
                )));
            }
        }
        Ok(Oscillators {
            genes: genes.to_vec(),
        })
    }

    /// Each joint's target at time `t`, clamped to the joint's range.
    pub fn targets(&self, t: f64, out: &mut [f64]) {
        for (o, g) in out.iter_mut().zip(&self.genes) {
            *o = g.output(t).clamp(-1.0, 1.0);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn follows_the_gene_formula() {
        let o = Oscillators::new(&[Oscillator {
            period: 2.0,
            phase: 0.25,
            amplitude: 0.5,
        }])
        .unwrap();
        let mut out = [0.0];
        o.targets(0.0, &mut out);
        // sin(2 pi (0 - 0.25)) = -1.
        assert!((out[0] + 0.5).abs() < 1e-12);
        o.targets(1.0, &mut out);
        assert!((out[0] - 0.5).abs() < 1e-12);
    }

    #[test]
    fn rejects_a_zero_period() {
        let bad = Oscillator {
            period: 0.0,
            phase: 0.0,
            amplitude: 1.0,
        };
        assert!(
            matches!(Oscillators::new(&[bad]), Err(BrainError::Invalid(m)) if m.contains("period"))
        );
    }
}
