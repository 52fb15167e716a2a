//! An estimate of h² as the tables beside each other show it: the value with its interval, or why there is
//! none, whichever estimator gave it.

use super::animal::{AnimalRow, Scope};
use super::realised::RealisedRow;
use crate::format;
use crate::stats::heritability::Heritability;
use crate::traits::Trait;
use serde::Serialize;

/// One estimator's h² of one trait over one scope (a run, or an encoding's runs pooled).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct Estimate {
    /// The estimate, when there is one.
    pub h2: Option<f64>,
    /// Lower end of its interval.
    pub ci_low: Option<f64>,
    /// Upper end of its interval.
    pub ci_high: Option<f64>,
    /// Why there is no estimate or no interval, or that it was not computed.
    pub note: Option<String>,
}

impl Estimate {
    /// Why there is no estimate.
    pub fn missing(why: impl Into<String>) -> Estimate {
        Estimate {
            note: Some(why.into()),
            ..Estimate::default()
        }
    }

    /// The paper's estimator: the offspring-on-midparent slope with its bootstrap interval.
    pub fn midparent(h: &Heritability) -> Estimate {
        match h {
            Heritability::Defined(e) => {
                let (ci_low, ci_high, note) = match &e.ci {
                    Ok(ci) => (Some(ci.lower), Some(ci.upper), None),
                    Err(why) => (None, None, Some(why.to_string())),
                };
                Estimate {
                    h2: Some(e.h2()),
                    ci_low,
                    ci_high,
                    note,
                }
            }
            Heritability::Undefined(why) => Estimate::missing(format!("undefined: {why}")),
        }
    }

    /// The animal model's h² of `t` over `scope` with its profile-likelihood interval, from `rows` (none:
    /// the model was not fitted).
    pub fn animal(rows: Option<&[AnimalRow]>, encoding: &str, t: Trait, scope: &Scope) -> Estimate {
        let Some(rows) = rows else {
            return Estimate::missing("not computed");
        };
        let row = rows
            .iter()
            .find(|r| r.encoding == encoding && r.trait_name == t.name() && r.scope == *scope);
        match row {
            None => Estimate::missing("not computed"),
            Some(r) => match r.fit.outcome.estimate() {
                Some(e) => Estimate {
                    h2: Some(e.h2),
                    ci_low: Some(e.interval.lower),
                    ci_high: Some(e.interval.upper),
                    note: (!r.note.is_empty()).then(|| r.note.clone()),
                },
                None => Estimate::missing(r.note.clone()),
            },
        }
    }

    /// The realised h² of a row with its interval.
    pub fn realised(row: &RealisedRow) -> Estimate {
        Estimate {
            h2: row.h2,
            ci_low: row.ci_low,
            ci_high: row.ci_high,
            note: (!row.note.is_empty()).then(|| row.note.clone()),
        }
    }

    /// As [`Estimate::text`], a missing value said in its first words ("not estimable", "undefined").
    pub fn short_text(&self) -> String {
        match (self.h2, &self.note) {
            (None, Some(note)) => note.split(':').next().unwrap_or(note).trim().to_string(),
            _ => self.text(),
        }
    }

    /// "0.85 [0.79, 0.90]" at the digits the interval supports; the value alone without an interval; the
    /// note without a value.
    pub fn text(&self) -> String {
        match (self.h2, self.ci_low, self.ci_high) {
            (Some(h), Some(l), Some(u)) => format::with_interval(h, l, u),
            (Some(h), ..) => format!("{} (no interval)", format::number(h)),
            (None, ..) => self.note.clone().unwrap_or_else(|| "—".into()),
        }
    }
}
