//! Number formatting for tables and figure labels: four significant digits by default, an estimate with the
//! digits its interval supports, and measured trait values in fixed notation.

/// `v` with four significant digits, e.g. 0.6123, 12.35, 4, -0.001235, 1.235e-5.
pub fn number(v: f64) -> String {
    if !v.is_finite() {
        return String::from("undefined");
    }
    if v == 0.0 {
        return String::from("0");
    }
    let magnitude = v.abs().log10().floor() as i32;
    if !(-4..6).contains(&magnitude) {
        return format!("{v:.3e}");
    }
    let decimals = (3 - magnitude).max(0) as usize;
    let s = format!("{v:.decimals$}");
    let s = if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    };
    if s == "-0" { String::from("0") } else { s }
}

/// Decimals that show an interval of `width` to two significant digits (0.11 → 2, 0.011 → 3), at most six;
/// none for an empty or undefined width.
pub fn decimals_for(width: f64) -> Option<usize> {
    if !(width.is_finite() && width > 0.0) {
        return None;
    }
    Some((1 - width.log10().floor() as i32).clamp(0, 6) as usize)
}

/// [`decimals_for`] the interval from `lower` to `upper`, when it has both ends.
pub fn interval_decimals(lower: Option<f64>, upper: Option<f64>) -> Option<usize> {
    decimals_for(upper? - lower?)
}

/// `v` rounded to `decimals`, with no "-0".
pub fn fixed(v: f64, decimals: usize) -> String {
    if !v.is_finite() {
        return String::from("undefined");
    }
    let s = format!("{v:.decimals$}");
    if s.trim_start_matches('-')
        .chars()
        .all(|c| c == '0' || c == '.')
    {
        s.trim_start_matches('-').to_string()
    } else {
        s
    }
}

/// An estimate with its interval at the digits the interval supports: "0.85 [0.79, 0.90]". A zero-width
/// interval falls back to four significant digits.
pub fn with_interval(value: f64, lower: f64, upper: f64) -> String {
    match decimals_for(upper - lower) {
        Some(d) => format!(
            "{} [{}, {}]",
            fixed(value, d),
            fixed(lower, d),
            fixed(upper, d)
        ),
        None => format!("{} [{}, {}]", number(value), number(lower), number(upper)),
    }
}

/// A measured value (a speed in cm/s, a size) for a caption: three significant figures in fixed notation,
/// never finer than a thousandth, so a robot that barely moves reads "< 0.001", not "4.959e-6".
pub fn measured(v: f64) -> String {
    if !v.is_finite() {
        return String::from("undefined");
    }
    if v == 0.0 {
        return String::from("0");
    }
    if v.abs() < 0.0005 {
        return String::from(if v > 0.0 { "< 0.001" } else { "> -0.001" });
    }
    let magnitude = v.abs().log10().floor() as i32;
    let s = fixed(v, (2 - magnitude).clamp(0, 3) as usize);
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

/// `v` for a machine-readable file: shortest round-trip representation.
pub fn exact(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        String::new()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn four_significant_digits() {
        assert_eq!(number(0.612345), "0.6123");
        assert_eq!(number(12.3456), "12.35");
        assert_eq!(number(4.0), "4");
        assert_eq!(number(-0.00123456), "-0.001235");
        assert_eq!(number(123456.0), "123456");
        assert_eq!(number(0.000012345), "1.234e-5");
        assert_eq!(number(-0.00001), "-1.000e-5");
        assert_eq!(number(0.0), "0");
        assert_eq!(number(f64::NAN), "undefined");
        assert_eq!(exact(0.1), "0.1");
        assert_eq!(exact(f64::NAN), "");
    }

    #[test]
    fn an_estimate_shows_the_digits_its_interval_supports() {
        assert_eq!(with_interval(0.8485, 0.7942, 0.9027), "0.85 [0.79, 0.90]");
        assert_eq!(
            with_interval(0.8485, 0.8401, 0.8599),
            "0.849 [0.840, 0.860]"
        );
        assert_eq!(with_interval(12.34, 3.0, 25.0), "12 [3, 25]");
        assert_eq!(with_interval(-0.004, -0.3, 0.2), "0.00 [-0.30, 0.20]");
        assert_eq!(with_interval(0.5, 0.5, 0.5), "0.5 [0.5, 0.5]");
        assert_eq!(decimals_for(0.0), None);
        assert_eq!(decimals_for(1e-12), Some(6));
    }

    #[test]
    fn measured_values_have_three_figures_and_no_exponent() {
        assert_eq!(measured(4.959e-6), "< 0.001");
        assert_eq!(measured(0.0123456), "0.012");
        assert_eq!(measured(0.123456), "0.123");
        assert_eq!(measured(2.5), "2.5");
        assert_eq!(measured(12.3456), "12.3");
        assert_eq!(measured(1234.6), "1235");
        assert_eq!(measured(0.0), "0");
        assert_eq!(measured(-0.0001), "> -0.001");
    }
}
