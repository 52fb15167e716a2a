//! One-dimensional searches on a bracket: Brent's minimisation (golden section with parabolic steps) and
//! Brent's root finder. Both need no derivatives and converge on any continuous function, which is what a
//! likelihood evaluated by a factorisation offers.

/// Golden-section fraction (3 − √5) / 2.
const GOLDEN: f64 = 0.381_966_011_250_105_1;

/// The minimum of `f` on `[a, b]`, starting from `x` inside with `f(x) = fx` (the best of a grid), to an
/// absolute tolerance `tol` on the abscissa. Returns (x, f(x)). Only interior points are evaluated: the caller
/// compares the result with the ends.
pub fn minimize(
    mut f: impl FnMut(f64) -> f64,
    mut a: f64,
    mut b: f64,
    x: f64,
    fx: f64,
    tol: f64,
) -> (f64, f64) {
    let (mut x, mut w, mut v) = (x, x, x);
    let (mut fx, mut fw, mut fv) = (fx, fx, fx);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..200 {
        let middle = 0.5 * (a + b);
        let tol1 = tol;
        let tol2 = 2.0 * tol1;
        if (x - middle).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 {
            // A parabola through x, w and v.
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let previous = e;
            if p.abs() < (0.5 * q * previous).abs() && p > q * (a - x) && p < q * (b - x) {
                e = d;
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = tol1.copysign(middle - x);
                }
                golden = false;
            }
        }
        if golden {
            e = if x >= middle { a - x } else { b - x };
            d = GOLDEN * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = f(u);
        if fu <= fx {
            if u >= x {
                a = x;
            } else {
                b = x;
            }
            (v, w, x) = (w, x, u);
            (fv, fw, fx) = (fw, fx, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, w) = (w, u);
                (fv, fw) = (fw, fu);
            } else if fu <= fv || v == x || v == w {
                v = u;
                fv = fu;
            }
        }
    }
    (x, fx)
}

/// A root of `g` in `[a, b]`, where `g(a) = ga` and `g(b) = gb` have opposite signs (or one is zero), to an
/// absolute tolerance `tol`.
pub fn root(
    mut g: impl FnMut(f64) -> f64,
    mut a: f64,
    mut b: f64,
    mut ga: f64,
    mut gb: f64,
    tol: f64,
) -> f64 {
    if ga == 0.0 {
        return a;
    }
    if gb == 0.0 {
        return b;
    }
    let (mut c, mut gc) = (b, gb);
    let mut d = b - a;
    let mut e = d;
    for _ in 0..200 {
        if (gb > 0.0) == (gc > 0.0) {
            (c, gc) = (a, ga);
            d = b - a;
            e = d;
        }
        if gc.abs() < gb.abs() {
            (a, b, c) = (b, c, b);
            (ga, gb, gc) = (gb, gc, gb);
        }
        let tol1 = 2.0 * f64::EPSILON * b.abs() + 0.5 * tol;
        let half = 0.5 * (c - b);
        if half.abs() <= tol1 || gb == 0.0 {
            return b;
        }
        if e.abs() >= tol1 && ga.abs() > gb.abs() {
            // Secant or inverse quadratic interpolation.
            let s = gb / ga;
            let (mut p, mut q);
            if a == c {
                p = 2.0 * half * s;
                q = 1.0 - s;
            } else {
                let qa = ga / gc;
                let r = gb / gc;
                p = s * (2.0 * half * qa * (qa - r) - (b - a) * (r - 1.0));
                q = (qa - 1.0) * (r - 1.0) * (s - 1.0);
            }
            if p > 0.0 {
                q = -q;
            }
            p = p.abs();
            if 2.0 * p < (3.0 * half * q - (tol1 * q).abs()).min((e * q).abs()) {
                e = d;
                d = p / q;
            } else {
                d = half;
                e = d;
            }
        } else {
            d = half;
            e = d;
        }
        (a, ga) = (b, gb);
        b += if d.abs() > tol1 {
            d
        } else {
            tol1.copysign(half)
        };
        gb = g(b);
    }
    b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn minimises_smooth_and_kinked_functions_to_the_tolerance() {
        let mut calls = 0;
        let (x, fx) = minimize(
            |x| {
                calls += 1;
                (x - 0.3217f64).powi(2) + 1.0
            },
            0.0,
            1.0,
            0.4,
            (0.4f64 - 0.3217).powi(2) + 1.0,
            1e-6,
        );
        assert!((x - 0.3217).abs() < 2e-6, "{x}");
        assert!((fx - 1.0).abs() < 1e-10);
        assert!(calls < 15, "a parabola takes few steps, took {calls}");
        let (x, _) = minimize(|x| (x - 0.61f64).abs(), 0.5, 0.8, 0.6, 0.01, 1e-6);
        assert!((x - 0.61).abs() < 1e-5, "{x}");
        // A minimum at the end: the search closes in on it from inside.
        let (x, _) = minimize(|x| x, 0.0, 0.2, 0.1, 0.1, 1e-6);
        assert!(x < 1e-5, "{x}");
    }

    #[test]
    fn finds_roots_inside_the_bracket() {
        let g = |x: f64| x.powi(3) - 0.2;
        let r = root(g, 0.0, 1.0, g(0.0), g(1.0), 1e-9);
        assert!((r - 0.2f64.cbrt()).abs() < 1e-8, "{r}");
        let g = |x: f64| 0.7 - x;
        let r = root(g, 0.0, 1.0, g(0.0), g(1.0), 1e-9);
        assert!((r - 0.7).abs() < 1e-8, "{r}");
        assert_eq!(root(g, 0.7, 1.0, 0.0, -0.3, 1e-9), 0.7);
    }
}
