//! A sensitivity study: the same encodings run under several named profiles (sets of settings), with their
//! first-generation heritability side by side, so a reader sees which choices the conclusions depend on.

use super::first_generation::heritability_rows;
use crate::dataset::Dataset;
use crate::report::default_traits;
use crate::stats::bootstrap::BootstrapConfig;
use crate::stats::heritability::Heritability;
use crate::table::{Cell, Table};
use crate::traits::Trait;

/// First-generation h² with its interval per encoding and trait, one column group per profile (in the order
/// given). Traits are those every profile has values for; an estimate missing in a profile is left empty.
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
                    Some(Heritability::Defined(e)) => {
                        cells.push(Cell::num(e.h2()));
                        match &e.ci {
                            Ok(ci) => cells.extend([Cell::num(ci.lower), Cell::num(ci.upper)]),
                            Err(_) => cells.extend([Cell::Empty, Cell::Empty]),
                        }
                    }
                    _ => cells.extend([Cell::Empty, Cell::Empty, Cell::Empty]),
                }
            }
            table.push(cells);
        }
    }
    table
}
