//! The answer first: is one encoding more heritable than another, trait by trait?
//!
//! For every pair of encodings and every trait of the first-generation table, the difference of their h²
//! ([`compare`](crate::stats::compare::compare)), with its interval, a permutation p-value and a verdict.

use super::first_generation::HeritabilityRow;
use super::pairs::offspring_pairs;
use crate::dataset::Dataset;
use crate::stats::bootstrap::BootstrapConfig;
use crate::stats::compare::{self, CompareError, Comparison};
use crate::stats::heritability::Pair;
use crate::table::{Cell, Table};
use crate::traits::Trait;

/// The comparison of one trait between two encodings.
#[derive(Debug, Clone, PartialEq)]
pub struct ComparisonRow {
    /// Trait.
    pub trait_: Trait,
    /// The first encoding (A), earlier in the data set's order.
    pub encoding_a: String,
    /// The second encoding (B).
    pub encoding_b: String,
    /// The comparison, or why there is none.
    pub value: Result<Comparison, CompareError>,
}

/// Compares every pair of encodings (in the data set's order, A before B) on every trait of
/// `first_generation` (in its order), for offspring generation `offspring`: the generation those rows were
/// computed for, so that h²_A and h²_B are the table's. Streams are named by `bootstrap.seed`, the purpose,
/// the trait, both encodings and the generation.
pub fn comparison_rows(
    dataset: &Dataset,
    first_generation: &[HeritabilityRow],
    offspring: usize,
    bootstrap: &BootstrapConfig,
) -> Vec<ComparisonRow> {
    let encodings = dataset.encodings();
    let generation = offspring.to_string();
    let mut rows = Vec::new();
    for t in traits_of(first_generation) {
        let by_run: Vec<Vec<Vec<Pair>>> = encodings
            .iter()
            .map(|e| runs_pairs(dataset, e, t, offspring))
            .collect();
        for i in 0..encodings.len() {
            for j in i + 1..encodings.len() {
                let (a, b) = (&encodings[i], &encodings[j]);
                let labels = ["encoding-comparison", t.name(), a, b, &generation];
                rows.push(ComparisonRow {
                    trait_: t,
                    encoding_a: a.clone(),
                    encoding_b: b.clone(),
                    value: compare::compare(&by_run[i], &by_run[j], bootstrap, &labels),
                });
            }
        }
    }
    rows
}

/// The traits of the rows, each once, in their first order.
fn traits_of(rows: &[HeritabilityRow]) -> Vec<Trait> {
    let mut traits = Vec::new();
    for r in rows {
        if !traits.contains(&r.trait_) {
            traits.push(r.trait_);
        }
    }
    traits
}

/// The pairs of every run of `encoding`, one list per run, as the first-generation table pools them.
pub(crate) fn runs_pairs(
    dataset: &Dataset,
    encoding: &str,
    t: Trait,
    offspring: usize,
) -> Vec<Vec<Pair>> {
    dataset
        .runs_of(encoding)
        .map(|run| offspring_pairs(run, t, offspring).pairs)
        .collect()
}

/// The rows as the table `encoding_comparison`; a comparison that failed has empty numbers and says why in
/// its verdict.
pub fn comparison_table(rows: &[ComparisonRow]) -> Table {
    let mut t = Table::new(
        "encoding_comparison",
        "Heritability compared between encodings: h²_A − h²_B with its bootstrap interval and permutation p-value",
        &[
            "trait",
            "encoding_a",
            "encoding_b",
            "h2_a",
            "h2_b",
            "difference",
            "ci_low",
            "ci_high",
            "p_value",
            "verdict",
        ],
    );
    for r in rows {
        let mut cells = vec![
            Cell::text(r.trait_.name()),
            Cell::text(&r.encoding_a),
            Cell::text(&r.encoding_b),
        ];
        match &r.value {
            Ok(c) => {
                let d = crate::format::decimals_for(c.interval.upper - c.interval.lower);
                cells.extend([
                    Cell::rounded(c.h2_a, d),
                    Cell::rounded(c.h2_b, d),
                    Cell::rounded(c.difference, d),
                    Cell::rounded(c.interval.lower, d),
                    Cell::rounded(c.interval.upper, d),
                    Cell::num(c.p_value),
                    Cell::text(c.verdict.word(&r.encoding_a, &r.encoding_b)),
                ]);
            }
            Err(why) => {
                cells.extend(std::iter::repeat_n(Cell::Empty, 6));
                cells.push(Cell::text(format!("undefined: {why}")));
            }
        }
        t.push(cells);
    }
    t
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::dataset::{Individual, Run, Status};
    use crate::study::first_generation::heritability_rows;

    fn individual(
        id: i64,
        generation: u32,
        parents: &[i64],
        fitness: f64,
        size: f64,
    ) -> Individual {
        let mut traits = [None; Trait::COUNT];
        traits[Trait::FITNESS.index()] = Some(fitness);
        traits[Trait::SIZE.index()] = Some(size);
        Individual {
            id,
            generation,
            position: id as u32,
            parents: parents.to_vec(),
            shares: None,
            status: Status::Ok,
            traits,
        }
    }

    /// A run of 20 parents and 20 children whose fitness follows the midparent with slope `h2`; size is
    /// the same in every individual, so its h² is undefined.
    pub(crate) fn run(encoding: &str, index: u32, h2: f64) -> Run {
        let mut v = Vec::new();
        for k in 0..20 {
            v.push(individual(k + 1, 0, &[], f64::from(k as u32 % 7), 3.0));
        }
        for k in 0..20i64 {
            let (p, q) = (k % 20 + 1, (k * 7 + 3) % 20 + 1);
            let mid =
                (v[p as usize - 1].traits[0].unwrap() + v[q as usize - 1].traits[0].unwrap()) / 2.0;
            let wiggle = if k % 2 == 0 { 0.3 } else { -0.3 };
            v.push(individual(21 + k, 1, &[p, q], h2 * mid + wiggle, 3.0));
        }
        Run::new(
            format!("{encoding}.sqlite").into(),
            1,
            "t".into(),
            encoding.into(),
            "speed".into(),
            index,
            1,
            20,
            2,
            true,
            v,
        )
    }

    #[test]
    fn every_pair_of_encodings_and_trait_gets_a_row() {
        let dataset = Dataset {
            runs: vec![
                run("tree", 0, 0.9),
                run("cppn", 0, 0.1),
                run("tree", 1, 0.9),
                run("cppn", 1, 0.1),
                run("lsystem", 0, 0.5),
            ],
        };
        let config = BootstrapConfig {
            replicates: 200,
            ..BootstrapConfig::default()
        };
        let traits = [Trait::FITNESS, Trait::SIZE];
        let first = heritability_rows(&dataset, &traits, 1, &config);
        let rows = comparison_rows(&dataset, &first, 1, &config);
        let order: Vec<(&str, &str, &str)> = rows
            .iter()
            .map(|r| {
                (
                    r.trait_.name(),
                    r.encoding_a.as_str(),
                    r.encoding_b.as_str(),
                )
            })
            .collect();
        assert_eq!(
            order,
            [
                ("fitness", "cppn", "lsystem"),
                ("fitness", "cppn", "tree"),
                ("fitness", "lsystem", "tree"),
                ("size", "cppn", "lsystem"),
                ("size", "cppn", "tree"),
                ("size", "lsystem", "tree"),
            ]
        );
        // h² of each side is the first-generation table's.
        let h2 = |e: &str| {
            first
                .iter()
                .find(|r| r.encoding == e && r.trait_ == Trait::FITNESS)
                .and_then(|r| r.value.h2())
                .unwrap()
        };
        let cppn_tree = rows[1].value.as_ref().unwrap();
        assert_eq!((cppn_tree.h2_a, cppn_tree.h2_b), (h2("cppn"), h2("tree")));
        assert_eq!(cppn_tree.verdict, compare::Verdict::BHigher);
        assert!(rows[3].value.is_err());

        let table = comparison_table(&rows);
        assert_eq!(table.name, "encoding_comparison");
        assert_eq!(table.columns.len(), 10);
        assert_eq!(table.rows.len(), 6);
        assert_eq!(table.rows[1][9], Cell::text("tree"));
        assert_eq!(table.rows[3][3], Cell::Empty);
        let Cell::Text(why) = &table.rows[3][9] else {
            panic!("{:?}", table.rows[3])
        };
        assert!(why.starts_with("undefined: h² of A is undefined"), "{why}");
    }
}
