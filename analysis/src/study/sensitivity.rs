//! A sensitivity study: the same encodings run under several named profiles (sets of settings), with their
//! first-generation heritability side by side, so a reader sees which choices the conclusions depend on;
//! each profile after the first is compared with the first as encodings are compared with each other
//! ([`compare`](crate::stats::compare::compare)).

use super::encoding_comparison::runs_pairs;
use super::first_generation::heritability_rows;
use crate::dataset::Dataset;
use crate::report::default_traits;
use crate::stats::bootstrap::BootstrapConfig;
use crate::stats::compare;
use crate::stats::heritability::Heritability;
use crate::table::{Cell, Table};
use crate::traits::Trait;

/// First-generation h² with its interval per encoding and trait, one column group per profile (in the order
/// given), and for every profile after the first its difference from the first with the interval and
/// p-value of [`compare`](crate::stats::compare::compare). Traits are those every profile has values for;
/// an estimate missing in a profile is left empty.
pub fn sensitivity_table(profiles: &[(String, Dataset)], bootstrap: &BootstrapConfig) -> Table {
    let mut traits: Option<Vec<Trait>> = None;
    for (_, d) in profiles {
        let (t, _) = default_traits(d);
        traits = Some(match traits {
            None => t,
            Some(all) => all.into_iter().filter(|x| t.contains(x)).collect(),
        });
    }
    let traits = traits.unwrap_or_default();
    let rows: Vec<_> = profiles
        .iter()
        .map(|(_, d)| heritability_rows(d, &traits, 1, bootstrap))
        .collect();
    let mut columns = vec!["encoding".to_string(), "trait".to_string()];
    for (name, _) in profiles {
        for c in ["h2", "ci_low", "ci_high"] {
            columns.push(format!("{name}_{c}"));
        }
    }
    let base = profiles.first().map_or("", |(name, _)| name.as_str());
    for (name, _) in profiles.iter().skip(1) {
        for c in ["", "_ci_low", "_ci_high", "_p"] {
            columns.push(format!("{name}_minus_{base}{c}"));
        }
    }
    let column_refs: Vec<&str> = columns.iter().map(String::as_str).collect();
    let mut table = Table::new(
        "sensitivity",
        "First-generation heritability under each profile (h², 95% bootstrap interval)",
        &column_refs,
    );
    let mut encodings: Vec<String> = Vec::new();
    for (_, d) in profiles {
        for e in d.encodings() {
            if !encodings.contains(&e) {
                encodings.push(e);
            }
        }
    }
    for encoding in &encodings {
        for &t in &traits {
            let mut cells = vec![Cell::text(encoding), Cell::text(t.name())];
            for profile_rows in &rows {
                let found = profile_rows
                    .iter()
                    .find(|r| &r.encoding == encoding && r.trait_ == t);
                match found.map(|r| &r.value) {
                    Some(Heritability::Defined(e)) => match &e.ci {
                        Ok(ci) => {
                            let d = crate::format::decimals_for(ci.upper - ci.lower);
                            cells.extend([
                                Cell::rounded(e.h2(), d),
                                Cell::rounded(ci.lower, d),
                                Cell::rounded(ci.upper, d),
                            ]);
                        }
                        Err(_) => cells.extend([Cell::num(e.h2()), Cell::Empty, Cell::Empty]),
                    },
                    _ => cells.extend([Cell::Empty, Cell::Empty, Cell::Empty]),
                }
            }
            if let Some((base_name, base)) = profiles.first() {
                let base_pairs = runs_pairs(base, encoding, t, 1);
                for (name, d) in profiles.iter().skip(1) {
                    let labels = ["profile-comparison", t.name(), encoding, name, base_name];
                    let pairs = runs_pairs(d, encoding, t, 1);
                    match compare::compare(&pairs, &base_pairs, bootstrap, &labels) {
                        Ok(c) => {
                            let d =
                                crate::format::decimals_for(c.interval.upper - c.interval.lower);
                            cells.extend([
                                Cell::rounded(c.difference, d),
                                Cell::rounded(c.interval.lower, d),
                                Cell::rounded(c.interval.upper, d),
                                Cell::num(c.p_value),
                            ]);
                        }
                        Err(_) => cells.extend(std::iter::repeat_n(Cell::Empty, 4)),
                    }
                }
            }
            table.push(cells);
        }
    }
    table
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::study::encoding_comparison::tests::run;

    #[test]
    fn each_profile_after_the_first_is_compared_with_it() {
        let profile = |h2: f64| Dataset {
            runs: vec![run("tree", 0, h2), run("tree", 1, h2)],
        };
        let profiles = vec![
            ("default".to_string(), profile(0.9)),
            ("other".to_string(), profile(0.1)),
        ];
        let config = BootstrapConfig {
            replicates: 200,
            ..BootstrapConfig::default()
        };
        let t = sensitivity_table(&profiles, &config);
        let col = |name: &str| {
            t.columns
                .iter()
                .position(|c| c == name)
                .unwrap_or_else(|| panic!("no {name}: {:?}", t.columns))
        };
        let row = t
            .rows
            .iter()
            .find(|r| r[1] == Cell::text("fitness"))
            .expect("a fitness row");
        let num = |c: &Cell| match c {
            Cell::Num(v) | Cell::Fixed(v, _) => *v,
            other => panic!("{other:?}"),
        };
        let difference = num(&row[col("other_minus_default")]);
        let expected = num(&row[col("other_h2")]) - num(&row[col("default_h2")]);
        assert!(
            (difference - expected).abs() < 1e-12,
            "{difference} vs {expected}"
        );
        assert!(
            num(&row[col("other_minus_default_ci_high")]) < 0.0,
            "{row:?}"
        );
        assert!(num(&row[col("other_minus_default_p")]) < 0.05, "{row:?}");
    }
}
