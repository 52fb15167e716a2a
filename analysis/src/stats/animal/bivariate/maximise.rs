//! The maximum of a smooth function of two canonical heritabilities on the box [0, upper]²: projected
//! Newton steps from finite differences on a 3 × 3 stencil, with a backtracking line search.
//!
//! Each function value costs a factorisation of the mixed-model equations for each coordinate that is new,
//! and the stencil's nine points have only three values of each coordinate: six factorisations give the
//! gradient and the Hessian. At a face of the box the stencil is one-sided, and a coordinate whose
//! derivative points out of the box is held there (the maximum is then on that face).

/// Step of the finite differences.
const STEP: f64 = 1e-4;

/// Convergence: a step shorter than this in both coordinates.
pub const TOLERANCE: f64 = 1e-7;

/// The longest step in either coordinate (the function is not quadratic far from the maximum).
const LONGEST_STEP: f64 = 0.2;

/// Iterations before giving up.
pub const ITERATIONS: usize = 100;

/// Halvings of a step before the line search gives up.
const HALVINGS: usize = 30;

/// Where the search stopped.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Maximum {
    /// The point.
    pub x: [f64; 2],
    /// The function there.
    pub value: f64,
}

/// The search did not settle within [`ITERATIONS`] iterations.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NotConverged {
    /// The best point reached.
    pub last: Maximum,
}

/// The maximum of `f` on [0, upper]² from `start` (which must have a finite value). `f` returns −∞ where it
/// cannot be evaluated; the search then steps back.
pub fn maximise(
    mut f: impl FnMut([f64; 2]) -> f64,
    start: [f64; 2],
    upper: f64,
) -> Result<Maximum, NotConverged> {
    let mut at = Maximum {
        x: start.map(|v| v.clamp(0.0, upper)),
        value: f(start.map(|v| v.clamp(0.0, upper))),
    };
    for _ in 0..ITERATIONS {
        let (gradient, hessian) = derivatives(&mut f, at, upper);
        let free = [0, 1].map(|k| {
            let held_low = at.x[k] <= 0.0 && gradient[k] <= 0.0;
            let held_high = at.x[k] >= upper && gradient[k] >= 0.0;
            !(held_low || held_high)
        });
        let direction = newton_direction(gradient, hessian, free);
        match line_search(&mut f, at, direction, upper) {
            Some(next) => {
                let moved = (0..2).all(|k| (next.x[k] - at.x[k]).abs() < TOLERANCE);
                at = next;
                if moved {
                    return Ok(at);
                }
            }
            // No step along the direction gains anything: the maximum within rounding.
            None => return Ok(at),
        }
    }
    Err(NotConverged { last: at })
}

/// The three points of a coordinate's stencil and the weights of the first derivative at `x` (one of them):
/// central inside the box, one-sided within a step of a face.
fn stencil(x: f64, upper: f64) -> ([f64; 3], [f64; 3], usize) {
    let h = STEP;
    if x - h >= 0.0 && x + h <= upper {
        ([x - h, x, x + h], [-0.5 / h, 0.0, 0.5 / h], 1)
    } else if x - h < 0.0 {
        ([x, x + h, x + 2.0 * h], [-1.5 / h, 2.0 / h, -0.5 / h], 0)
    } else {
        ([x - 2.0 * h, x - h, x], [0.5 / h, -2.0 / h, 1.5 / h], 2)
    }
}

/// Gradient and Hessian at `at` by finite differences on the 3 × 3 stencil.
fn derivatives(
    f: &mut impl FnMut([f64; 2]) -> f64,
    at: Maximum,
    upper: f64,
) -> ([f64; 2], [[f64; 2]; 2]) {
    let (p0, w0, c0) = stencil(at.x[0], upper);
    let (p1, w1, c1) = stencil(at.x[1], upper);
    let mut grid = [[0.0; 3]; 3];
    for i in 0..3 {
        for j in 0..3 {
            grid[i][j] = if i == c0 && j == c1 {
                at.value
            } else {
                f([p0[i], p1[j]])
            };
        }
    }
    let second = [1.0, -2.0, 1.0].map(|w| w / (STEP * STEP));
    let mut g = [0.0; 2];
    let mut h = [[0.0; 2]; 2];
    for i in 0..3 {
        g[0] += w0[i] * grid[i][c1];
        g[1] += w1[i] * grid[c0][i];
        h[0][0] += second[i] * grid[i][c1];
        h[1][1] += second[i] * grid[c0][i];
        for j in 0..3 {
            h[0][1] += w0[i] * w1[j] * grid[i][j];
        }
    }
    h[1][0] = h[0][1];
    (g, h)
}

/// The Newton step on the free coordinates, or a gradient step where the Hessian is not negative definite
/// there; at most [`LONGEST_STEP`] in either coordinate.
fn newton_direction(g: [f64; 2], h: [[f64; 2]; 2], free: [bool; 2]) -> [f64; 2] {
    let mut d = [0.0; 2];
    match free {
        [true, true] => {
            let det = h[0][0] * h[1][1] - h[0][1] * h[1][0];
            if h[0][0] < 0.0 && det > 0.0 {
                d = [
                    -(h[1][1] * g[0] - h[0][1] * g[1]) / det,
                    -(-h[1][0] * g[0] + h[0][0] * g[1]) / det,
                ];
            } else {
                d = g;
            }
        }
        [true, false] | [false, true] => {
            let k = usize::from(free[1]);
            d[k] = if h[k][k] < 0.0 { -g[k] / h[k][k] } else { g[k] };
        }
        [false, false] => {}
    }
    let longest = d[0].abs().max(d[1].abs());
    if longest > LONGEST_STEP {
        d = d.map(|v| v * LONGEST_STEP / longest);
    }
    d
}

/// The first of the step, its half, its quarter, ... (projected on the box) that raises `f`.
fn line_search(
    f: &mut impl FnMut([f64; 2]) -> f64,
    at: Maximum,
    direction: [f64; 2],
    upper: f64,
) -> Option<Maximum> {
    if direction == [0.0, 0.0] {
        return None;
    }
    let mut scale = 1.0;
    for _ in 0..HALVINGS {
        let x = [0, 1].map(|k| (at.x[k] + scale * direction[k]).clamp(0.0, upper));
        if x == at.x {
            return None;
        }
        let value = f(x);
        if value > at.value {
            return Some(Maximum { x, value });
        }
        scale *= 0.5;
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn finds_interior_and_face_maxima() {
        let mut calls = 0;
        let f = |x: [f64; 2]| {
            calls += 1;
            -((x[0] - 0.3).powi(2) + 2.0 * (x[1] - 0.6).powi(2) + (x[0] - 0.3) * (x[1] - 0.6))
                + 0.1 * (x[0] * x[1]).powi(3)
        };
        let m = maximise(f, [0.1, 0.9], 0.999).unwrap();
        assert!(calls < 200, "{calls} evaluations");
        // The cubic term moves the maximum a little; check stationarity by comparison.
        for dx in [[1e-3, 0.0], [-1e-3, 0.0], [0.0, 1e-3], [0.0, -1e-3]] {
            let y = [m.x[0] + dx[0], m.x[1] + dx[1]];
            let g = |x: [f64; 2]| {
                -((x[0] - 0.3).powi(2) + 2.0 * (x[1] - 0.6).powi(2) + (x[0] - 0.3) * (x[1] - 0.6))
                    + 0.1 * (x[0] * x[1]).powi(3)
            };
            assert!(g(y) <= m.value + 1e-12, "{m:?}");
        }
        // A maximum outside the box along x₀ < 0: held at the face x₀ = 0.
        let f = |x: [f64; 2]| -((x[0] + 0.2).powi(2) + (x[1] - 0.5).powi(2));
        let m = maximise(f, [0.5, 0.1], 0.999).unwrap();
        assert_eq!(m.x[0], 0.0);
        assert!((m.x[1] - 0.5).abs() < 1e-6, "{m:?}");
        // And at the upper corner.
        let f = |x: [f64; 2]| x[0] + x[1];
        let m = maximise(f, [0.5, 0.1], 0.999).unwrap();
        assert_eq!(m.x, [0.999, 0.999]);
    }
}
