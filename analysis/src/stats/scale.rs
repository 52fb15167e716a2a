//! The log scale every estimator is also given on: log(x + c), with c one hundredth of the trait's median.
//!
//! Speed is strongly right-skewed (most first-generation robots barely move, a few move fast): on its raw
//! scale a handful of fast robots set the slope of a regression and dominate a variance. The logarithm turns
//! the multiplicative differences between gaits into additive ones, as the additive model assumes, and the
//! offset keeps robots that hardly move finite without letting them dominate the other end: at 1 % of the
//! median, a robot at speed 0 sits about 4.6 log units below the median one.

use serde::Serialize;

/// The scale the trait values are analysed on.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Scale {
    /// As stored.
    Raw,
    /// log(x + c), c = 1 % of the trait's median over the robots analysed.
    Log,
}

impl Scale {
    /// Its name in tables and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Scale::Raw => "raw",
            Scale::Log => "log",
        }
    }
}

/// The offset's share of the median.
pub const OFFSET_OF_MEDIAN: f64 = 0.01;

/// Why a trait has no log scale.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, thiserror::Error)]
pub enum NotLoggable {
    /// No values at all.
    #[error("no values")]
    Empty,
    /// A median that is not positive leaves no offset to take (a trait that is mostly zero or negative).
    #[error("its median is {median}, so log(x + 1 % of the median) is not defined")]
    MedianNotPositive {
        /// The median.
        median: f64,
    },
}

/// The offset c of log(x + c) for these values: 1 % of their median, which must be positive; values at or
/// below −c (only for a trait that can be negative) are outside the scale, and [`log`] gives `None` for them.
pub fn log_offset(values: &[f64]) -> Result<f64, NotLoggable> {
    let median = super::summary::median(values).ok_or(NotLoggable::Empty)?;
    if median > 0.0 {
        Ok(OFFSET_OF_MEDIAN * median)
    } else {
        Err(NotLoggable::MedianNotPositive { median })
    }
}

/// log(x + offset), or `None` where x + offset is not positive.
pub fn log(x: f64, offset: f64) -> Option<f64> {
    let shifted = x + offset;
    (shifted > 0.0).then(|| shifted.ln())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_offset_is_a_hundredth_of_the_median_and_zero_stays_finite() {
        let speeds = [0.0, 0.5, 1.0, 2.0, 40.0];
        let c = log_offset(&speeds).unwrap();
        assert_eq!(c, 0.01);
        assert_eq!(log(0.0, c), Some(0.01f64.ln()));
        assert_eq!(log(1.0, c), Some(1.01f64.ln()));
        assert_eq!(log(-0.01, c), None);
        assert_eq!(log_offset(&[]), Err(NotLoggable::Empty));
        assert_eq!(
            log_offset(&[0.0, 0.0, 1.0]).unwrap_err().to_string(),
            "its median is 0, so log(x + 1 % of the median) is not defined"
        );
    }
}
