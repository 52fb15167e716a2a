//! Number formatting for tables and figure labels: four significant digits, no trailing zeros.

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
}
