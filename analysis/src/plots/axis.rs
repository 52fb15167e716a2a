//! Axis ranges and tick labels.

/// A range covering `values` with a margin; a single value gets a range around it.
pub fn padded(values: impl IntoIterator<Item = f64>) -> Option<(f64, f64)> {
    let (lo, hi) = values
        .into_iter()
        .filter(|v| v.is_finite())
        .fold(None, |acc: Option<(f64, f64)>, v| {
            Some(acc.map_or((v, v), |(a, b)| (a.min(v), b.max(v))))
        })?;
    let span = hi - lo;
    let pad = if span > 0.0 {
        span * 0.06
    } else if lo != 0.0 {
        lo.abs() * 0.1
    } else {
        0.5
    };
    Some((lo - pad, hi + pad))
}

/// A tick label with the fewest decimals that show the tick's value (ticks are round numbers on the axis
/// `span`, computed with rounding error).
pub fn tick(v: f64, span: f64) -> String {
    let tolerance = span.abs().max(f64::MIN_POSITIVE) * 1e-4;
    let decimals = (0..6usize)
        .find(|&d| {
            let scale = 10f64.powi(d as i32);
            ((v * scale).round() / scale - v).abs() <= tolerance
        })
        .unwrap_or(6);
    // Without "-0", which reads as a different number from "0".
    crate::format::fixed(v, decimals)
}

/// A generation tick: the integer, or nothing between integers.
pub fn generation_tick(v: f64) -> String {
    if (v - v.round()).abs() < 1e-6 && v >= -1e-6 {
        format!("{}", v.round() as i64)
    } else {
        String::new()
    }
}

/// The part of the line `y = a + b x` inside the square [lo, hi]^2, if any.
pub fn clip_line(a: f64, b: f64, lo: f64, hi: f64) -> Option<((f64, f64), (f64, f64))> {
    let (mut x0, mut x1) = (lo, hi);
    if b != 0.0 {
        let (xa, xb) = ((lo - a) / b, (hi - a) / b);
        x0 = x0.max(xa.min(xb));
        x1 = x1.min(xa.max(xb));
    } else if !(lo..=hi).contains(&a) {
        return None;
    }
    (x0 < x1).then_some(((x0, a + b * x0), (x1, a + b * x1)))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_ticks_and_clipping() {
        assert_eq!(padded([0.0, 10.0]), Some((-0.6, 10.6)));
        assert_eq!(padded([2.0, 2.0]), Some((1.8, 2.2)));
        assert_eq!(padded([f64::NAN]), None);
        assert_eq!(tick(-0.00001, 1.0), "0");
        assert_eq!(tick(12.0, 13.0), "12");
        assert_eq!(tick(0.6000000000000001, 1.6), "0.6");
        assert_eq!(tick(0.45, 0.5), "0.45");
        assert_eq!(generation_tick(3.0), "3");
        assert_eq!(generation_tick(2.5), "");
        // y = 2x in [0, 1]^2 leaves through the top at x = 0.5.
        assert_eq!(
            clip_line(0.0, 2.0, 0.0, 1.0),
            Some(((0.0, 0.0), (0.5, 1.0)))
        );
        assert_eq!(clip_line(5.0, 0.0, 0.0, 1.0), None);
    }
}
