//! A CPG network: one oscillator of two neurons (x, y) per joint, coupled through the x neurons.
//!
//! dx_i/dt = w_i y_i + sum_j w_ij x_j, dy_i/dt = -w_i x_i, with w_ij = -w_ji; x starts at +0.707 and y at
//! -0.707. The network is integrated with one classical Runge-Kutta step per control tick, and each joint
//! aims at a fraction of its range set by y_i ([`CpgOutput`]; clamp(y_i, -1, 1) by default).

use super::BrainError;
use crate::CpgOutput;
use robot::brain::CpgNetwork;

/// Initial x of every oscillator.
pub const X0: f64 = 0.707;
/// Initial y of every oscillator.
pub const Y0: f64 = -0.707;

/// A running CPG network.
#[derive(Debug, Clone)]
pub struct Cpg {
    /// w_i of each oscillator.
    w: Vec<f64>,
    /// Couplings (i, j, w_ij): dx_i/dt gets w_ij x_j.
    couplings: Vec<(usize, usize, f64)>,
    /// x of every oscillator, then y of every oscillator.
    state: Vec<f64>,
    /// Integration step (s): the control period.
    h: f64,
    /// Runge-Kutta stages and scratch state.
    scratch: [Vec<f64>; 5],
    /// How y becomes a target.
    output: CpgOutput,
}

impl Cpg {
    /// A network at its initial state, stepped every `h` seconds; rejects bad indices and weights.
    pub fn new(net: &CpgNetwork, h: f64) -> Result<Cpg, BrainError> {
        let n = net.oscillator_weights.len();
        if let Some(i) = net.oscillator_weights.iter().position(|w| !w.is_finite()) {
            return Err(BrainError::Invalid(format!(
                "CPG oscillator {i} has weight {}",
                net.oscillator_weights[i]
            )));
        }
        let mut couplings = Vec::with_capacity(2 * net.connections.len());
        for (k, c) in net.connections.iter().enumerate() {
            if c.from >= n || c.to >= n || c.from == c.to || !c.weight.is_finite() {
                return Err(BrainError::Invalid(format!(
                    "CPG connection {k} ({} -> {}, weight {}) must join two different joints of {n} \
                     with a finite weight",
                    c.from, c.to, c.weight
                )));
            }
            couplings.push((c.to, c.from, c.weight));
            couplings.push((c.from, c.to, -c.weight));
        }
        let mut state = vec![X0; n];
        state.extend(std::iter::repeat_n(Y0, n));
        Ok(Cpg {
            w: net.oscillator_weights.clone(),
            couplings,
            scratch: std::array::from_fn(|_| vec![0.0; 2 * n]),
            state,
            h,
            output: CpgOutput::Clamp,
        })
    }

    /// The same network with targets mapped from y by `output`.
    pub fn with_output(self, output: CpgOutput) -> Cpg {
        Cpg { output, ..self }
    }

    /// The x neurons.
    #[cfg(test)]
    pub fn x(&self) -> &[f64] {
        &self.state[..self.w.len()]
    }

    /// The y neurons.
    pub fn y(&self) -> &[f64] {
        &self.state[self.w.len()..]
    }

    /// Each joint's target in [-1, 1], from its y neuron.
    pub fn targets(&self, out: &mut [f64]) {
        for (o, y) in out.iter_mut().zip(self.y()) {
            *o = self.output.target(*y);
        }
    }

    /// The time derivative of `s` into `ds`.
    fn derivative(w: &[f64], couplings: &[(usize, usize, f64)], s: &[f64], ds: &mut [f64]) {
        let n = w.len();
        let (x, y) = s.split_at(n);
        let (dx, dy) = ds.split_at_mut(n);
        for i in 0..n {
            dx[i] = w[i] * y[i];
            dy[i] = -w[i] * x[i];
        }
        for &(i, j, wij) in couplings {
            dx[i] += wij * x[j];
        }
    }

    /// One classical Runge-Kutta step of length `h`.
    pub fn advance(&mut self) {
        let h = self.h;
        let [k1, k2, k3, k4, tmp] = &mut self.scratch;
        let s = &mut self.state;
        Self::derivative(&self.w, &self.couplings, s, k1);
        for ((t, s), k) in tmp.iter_mut().zip(s.iter()).zip(k1.iter()) {
            *t = s + 0.5 * h * k;
        }
        Self::derivative(&self.w, &self.couplings, tmp, k2);
        for ((t, s), k) in tmp.iter_mut().zip(s.iter()).zip(k2.iter()) {
            *t = s + 0.5 * h * k;
        }
        Self::derivative(&self.w, &self.couplings, tmp, k3);
        for ((t, s), k) in tmp.iter_mut().zip(s.iter()).zip(k3.iter()) {
            *t = s + h * k;
        }
        Self::derivative(&self.w, &self.couplings, tmp, k4);
        for (i, si) in s.iter_mut().enumerate() {
            *si += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use robot::brain::CpgConnection;

    fn net(w: Vec<f64>, connections: Vec<CpgConnection>) -> CpgNetwork {
        CpgNetwork {
            oscillator_weights: w,
            connections,
        }
    }

    #[test]
    fn a_lone_oscillator_is_harmonic_with_frequency_w() {
        // x = r sin(w t + p), y = r cos(w t + p) solves x' = w y, y' = -w x; from x0 = 0.707, y0 = -0.707.
        let w = 2.0;
        let h = 1.0 / 8.0;
        let mut c = Cpg::new(&net(vec![w], vec![]), h).unwrap();
        let r = (X0 * X0 + Y0 * Y0).sqrt();
        let p = X0.atan2(Y0);
        for k in 1..=80 {
            c.advance();
            let t = k as f64 * h;
            let (x, y) = (r * (w * t + p).sin(), r * (w * t + p).cos());
            // RK4 at h w = 0.25: phase error ~ (h w)^5 / 120 per step.
            assert!((c.x()[0] - x).abs() < 2e-3, "t {t}: x {} vs {x}", c.x()[0]);
            assert!((c.y()[0] - y).abs() < 2e-3, "t {t}: y {} vs {y}", c.y()[0]);
        }
    }

    #[test]
    fn rk4_keeps_the_energy_of_a_lone_oscillator() {
        let mut c = Cpg::new(&net(vec![1.0, -3.0], vec![]), 1.0 / 8.0).unwrap();
        let e0: Vec<f64> = (0..2)
            .map(|i| c.x()[i].powi(2) + c.y()[i].powi(2))
            .collect();
        // 30 s of control ticks.
        for _ in 0..240 {
            c.advance();
        }
        for (i, e0) in e0.iter().enumerate() {
            let e = c.x()[i].powi(2) + c.y()[i].powi(2);
            // RK4 loses (h w)^6 / 72 of the energy per step: 240 steps at h w = 0.375 lose ~0.9 %.
            assert!((e / e0 - 1.0).abs() < 0.02, "oscillator {i}: {e} vs {e0}");
            assert!(
                e < *e0,
                "RK4 on a centre is dissipative, never gaining energy"
            );
        }
    }

    #[test]
    fn couplings_are_antisymmetric() {
        let c = Cpg::new(
            &net(
                vec![0.0, 0.0],
                vec![CpgConnection {
                    from: 0,
                    to: 1,
                    weight: 0.5,
                }],
            ),
            0.1,
        )
        .unwrap();
        let mut ds = vec![0.0; 4];
        Cpg::derivative(&c.w, &c.couplings, &[1.0, 2.0, 0.0, 0.0], &mut ds);
        // dx_1 = w_10 x_0 = 0.5; dx_0 = w_01 x_1 = -0.5 * 2.
        assert_eq!(ds, vec![-1.0, 0.5, 0.0, 0.0]);
    }

    #[test]
    fn a_coupled_network_conserves_the_sum_of_squares() {
        // With w_ij = -w_ji the flow is a rotation: sum(x^2 + y^2) is invariant (up to RK4's tiny loss).
        let conns = vec![
            CpgConnection {
                from: 0,
                to: 1,
                weight: 0.8,
            },
            CpgConnection {
                from: 1,
                to: 2,
                weight: -0.4,
            },
            CpgConnection {
                from: 2,
                to: 0,
                weight: 0.3,
            },
        ];
        let mut c = Cpg::new(&net(vec![1.0, 0.5, -0.7], conns), 1.0 / 8.0).unwrap();
        let energy = |c: &Cpg| c.state.iter().map(|s| s * s).sum::<f64>();
        let e0 = energy(&c);
        for _ in 0..240 {
            c.advance();
        }
        assert!((energy(&c) / e0 - 1.0).abs() < 0.01);
    }

    #[test]
    fn bad_connections_are_rejected() {
        let bad = |from, to, weight| {
            Cpg::new(
                &net(vec![1.0, 1.0], vec![CpgConnection { from, to, weight }]),
                0.1,
            )
            .is_err()
        };
        assert!(bad(0, 2, 1.0));
        assert!(bad(1, 1, 1.0));
        assert!(bad(0, 1, f64::NAN));
        assert!(!bad(0, 1, 1.0));
    }

    #[test]
    fn targets_clamp_y() {
        let mut c = Cpg::new(&net(vec![1.0], vec![]), 0.1).unwrap();
        c.state[1] = -3.0;
        let mut out = [0.0];
        c.targets(&mut out);
        assert_eq!(out, [-1.0]);
    }

    #[test]
    fn each_output_law_maps_y_as_it_says() {
        let target = |output: CpgOutput, y: f64| {
            let mut c = Cpg::new(&net(vec![1.0], vec![]), 0.1)
                .unwrap()
                .with_output(output);
            c.state[1] = y;
            let mut out = [0.0];
            c.targets(&mut out);
            out[0]
        };
        for y in [-3.0, -0.5, -0.1, 0.0, 0.05, 0.2, 0.9, 3.0] {
            assert_eq!(target(CpgOutput::Clamp, y), y.clamp(-1.0, 1.0));
            let four = 4.0 * f64::tanh(y);
            assert_eq!(target(CpgOutput::FourTanh, y), four.clamp(-1.0, 1.0));
            assert_eq!(
                target(CpgOutput::FourTanhPositionMotor, y),
                2.0 * four.clamp(0.0, 1.0) - 1.0
            );
        }
        // 4 tanh saturates the range from |y| = atanh(1/4) = 0.255 on: nearly bang-bang.
        assert_eq!(target(CpgOutput::FourTanh, 0.26), 1.0);
        assert!(target(CpgOutput::FourTanh, 0.25) < 1.0);
        assert_eq!(target(CpgOutput::FourTanh, -0.26), -1.0);
        // Through the position motor, every y <= 0 aims at the lower end of the range.
        assert_eq!(target(CpgOutput::FourTanhPositionMotor, -0.01), -1.0);
        assert_eq!(target(CpgOutput::FourTanhPositionMotor, 0.0), -1.0);
        // Mid-range where 4 tanh(y) = 1/2.
        let mid = target(CpgOutput::FourTanhPositionMotor, 0.125f64.atanh());
        assert!(mid.abs() < 1e-12, "{mid}");
    }
}
