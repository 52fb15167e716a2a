//! Genotype by environment: a trait's heritability in each environment of a list, and its genetic
//! correlation between environments, the trait measured in two environments read as two traits (Falconer
//! 1952), from midparent-offspring cross-covariances pooled over an encoding's runs
//! ([`crate::stats::genetic_correlation`]). r_G near 1: the same genes make a robot good in both; clearly
//! below 1: the ranking of robots changes with the ground.

use super::bivariate::AnimalPair;
use super::estimate::Estimate;
use super::first_generation::{HeritabilityRow, heritability_rows};
use super::genetic_correlations::{Generations, column_records, not_estimable_note};
use super::pairs::LeftOut;
use crate::dataset::{Dataset, Individual, Run};
use crate::format::{number, with_interval};
use crate::stats::bootstrap::BootstrapConfig;
use crate::stats::genetic_correlation;
use crate::stats::seed;
use crate::table::{Cell, Table};
use crate::traits::Trait;

/// The genetic correlations of one trait between the environments of one encoding's runs.
#[derive(Debug, Clone, PartialEq)]
pub struct CrossEnvironment {
    /// Encoding.
    pub encoding: String,
    /// The trait.
    pub trait_: Trait,
    /// Which offspring generations are pooled.
    pub generations: Generations,
    /// The environments, in list order.
    pub environments: Vec<String>,
    /// Runs pooled.
    pub runs: usize,
    /// Offspring used (the trait known in every environment for it and its parents).
    pub records: usize,
    /// Families among them, the units resampled.
    pub families: usize,
    /// Offspring left out.
    pub left_out: LeftOut,
    /// The offspring-on-midparent h² in each environment over the same records.
    pub heritability: Vec<Option<f64>>,
    /// Every pair of environments.
    pub pairs: Vec<EnvironmentPair>,
}

/// r_G of a trait between two environments.
#[derive(Debug, Clone, PartialEq)]
pub struct EnvironmentPair {
    /// The first environment.
    pub x: String,
    /// The second.
    pub y: String,
    /// r_G, when estimable.
    pub r: Option<f64>,
    /// Its 95 % bootstrap interval over families.
    pub interval: Option<(f64, f64)>,
    /// Why there is no r_G or no interval (empty otherwise).
    pub note: String,
}

impl EnvironmentPair {
    /// Whether the interval lies wholly below 1: the environments rank robots differently.
    pub fn clearly_below_one(&self) -> bool {
        self.interval.is_some_and(|(_, high)| high < 1.0)
    }
}

/// The traits whose value differs between the environments of some individual (the body's traits are the
/// same in every environment, and the fitness is one of the traits).
pub fn varying_traits(dataset: &Dataset) -> Vec<Trait> {
    Trait::ALL
        .into_iter()
        .filter(|&t| t != Trait::FITNESS)
        .filter(|&t| {
            dataset.runs.iter().any(|r| {
                r.environments.values.values().any(|per| {
                    let mut known = per.iter().flatten().filter_map(|v| v[t.index()]);
                    known.next().is_some_and(|first| known.any(|v| v != first))
                })
            })
        })
        .collect()
}

/// The value of `t` for individual `i` of `run` in the environment named `name`.
fn in_environment(run: &Run, i: &Individual, t: Trait, name: &str) -> Option<f64> {
    let k = run.environments.names.iter().position(|n| n == name)?;
    run.environments.values.get(&i.id)?.get(k)?.as_ref()?[t.index()]
}

/// r_G of each trait between every pair of environments, per encoding, with intervals seeded from
/// `bootstrap.seed`, the encoding, the trait and the generations.
pub fn cross_environment(
    dataset: &Dataset,
    traits: &[Trait],
    generations: Generations,
    bootstrap: &BootstrapConfig,
) -> Vec<CrossEnvironment> {
    let environments = dataset.environment_names();
    if environments.len() < 2 {
        return Vec::new();
    }
    let mut out = Vec::new();
    for encoding in dataset.encodings() {
        for &t in traits {
            let (records, left_out, runs) = column_records(
                dataset,
                &encoding,
                environments.len(),
                generations,
                |run, i, k| in_environment(run, i, t, &environments[k]),
            );
            let mut rng = seed::stream(
                bootstrap.seed,
                &[
                    "cross-environment correlation",
                    &encoding,
                    t.name(),
                    generations.stem(),
                ],
            );
            let m = genetic_correlation::estimate(&records, Some((bootstrap, &mut rng)));
            let pairs = m
                .pairs
                .iter()
                .map(|p| {
                    let (r, interval) = match &p.value {
                        Ok(e) => (Some(e.r), e.ci.as_ref().ok().map(|c| (c.lower, c.upper))),
                        Err(_) => (None, None),
                    };
                    EnvironmentPair {
                        x: environments[p.x].clone(),
                        y: environments[p.y].clone(),
                        r,
                        interval,
                        note: not_estimable_note(&environments, p),
                    }
                })
                .collect();
            out.push(CrossEnvironment {
                encoding: encoding.clone(),
                trait_: t,
                generations,
                environments: environments.clone(),
                runs,
                records: m.records,
                families: m.families,
                left_out,
                heritability: m.heritability.clone(),
                pairs,
            });
        }
    }
    out
}

/// The first-generation h² of `traits` in each environment, with bootstrap intervals: the first-generation
/// table of the runs as evaluated in that environment alone.
pub fn heritability_by_environment(
    dataset: &Dataset,
    traits: &[Trait],
    bootstrap: &BootstrapConfig,
) -> Vec<(String, Vec<HeritabilityRow>)> {
    dataset
        .environment_names()
        .into_iter()
        .map(|name| {
            let rows = heritability_rows(&dataset.in_environment(&name), traits, 1, bootstrap);
            (name, rows)
        })
        .collect()
}

/// h² [95 % interval] per encoding and trait (rows) and environment (columns).
pub fn heritability_table(by_environment: &[(String, Vec<HeritabilityRow>)]) -> Table {
    let mut columns = vec!["encoding", "trait"];
    columns.extend(by_environment.iter().map(|(n, _)| n.as_str()));
    let mut t = Table::new(
        "heritability_by_environment",
        "First-generation h² (generation 1 on 0) in each environment [95 % interval]",
        &columns,
    );
    let Some((_, first)) = by_environment.first() else {
        return t;
    };
    for (k, row) in first.iter().enumerate() {
        let mut cells = vec![Cell::text(&row.encoding), Cell::text(row.trait_.name())];
        for (_, rows) in by_environment {
            cells.push(Cell::text(rows.get(k).map_or("-".to_string(), |r| {
                Estimate::midparent(&r.value).short_text()
            })));
        }
        t.push(cells);
    }
    t
}

/// Every pair of environments of every trait and encoding, one row each; with the bivariate animal model's
/// fits `animal` (any that match a row by encoding, trait and environments), its r_G beside Falconer's.
pub fn correlation_table(results: &[CrossEnvironment], animal: &[AnimalPair]) -> Table {
    let mut columns = vec![
        "encoding",
        "trait",
        "generations",
        "environment_x",
        "environment_y",
        "records",
        "families",
        "r_g",
        "ci_low",
        "ci_high",
        "r_g_text",
        "note",
    ];
    let with_animal = !animal.is_empty();
    if with_animal {
        columns.extend([
            "animal_records",
            "animal_r_g",
            "animal_ci_low",
            "animal_ci_high",
            "animal_r_g_text",
            "animal_loglik_ratio_r_g_1",
            "animal_note",
        ]);
    }
    let mut t = Table::new(
        "cross_environment_correlations",
        if with_animal {
            "Genetic correlation r_G of a trait between two environments: Falconer's [95 % bootstrap \
             interval over families] and the bivariate animal model's [95 % profile-likelihood interval]"
        } else {
            "Genetic correlation r_G of a trait between two environments [95 % bootstrap interval over families]"
        },
        &columns,
    );
    for c in results {
        for p in &c.pairs {
            let mut cells = vec![
                Cell::text(&c.encoding),
                Cell::text(c.trait_.name()),
                Cell::text(c.generations.label()),
                Cell::text(&p.x),
                Cell::text(&p.y),
                Cell::int(c.records as i64),
                Cell::int(c.families as i64),
                Cell::opt(p.r),
                Cell::opt(p.interval.map(|i| i.0)),
                Cell::opt(p.interval.map(|i| i.1)),
                Cell::text(r_text(p)),
                Cell::text(&p.note),
            ];
            if with_animal {
                cells.extend(animal_cells(matching(animal, c, p)));
            }
            t.push(cells);
        }
    }
    t
}

/// The animal model's fit of the same encoding, trait and environments as a row of Falconer's.
fn matching<'a>(
    animal: &'a [AnimalPair],
    c: &CrossEnvironment,
    p: &EnvironmentPair,
) -> Option<&'a AnimalPair> {
    animal
        .iter()
        .find(|a| a.encoding == c.encoding && a.trait_ == c.trait_ && a.x == p.x && a.y == p.y)
}

fn animal_cells(a: Option<&AnimalPair>) -> Vec<Cell> {
    let Some(a) = a else {
        return vec![Cell::Empty; 7];
    };
    let lrt = a.fit.as_ref().ok().and_then(|e| {
        let c = e.correlation.as_ref().ok()?;
        Some(2.0 * (e.log_likelihood - c.log_likelihood_at_one))
    });
    vec![
        Cell::int(a.records as i64),
        Cell::opt(a.r()),
        Cell::opt(a.interval().map(|i| i.0)),
        Cell::opt(a.interval().map(|i| i.1)),
        Cell::text(animal_text(a)),
        Cell::opt(lrt),
        Cell::text(a.note()),
    ]
}

fn r_text(p: &EnvironmentPair) -> String {
    match (p.r, p.interval) {
        (Some(r), Some((l, u))) => with_interval(r, l, u),
        (Some(r), None) => format!("{} (no interval)", number(r)),
        _ => "not estimable".to_string(),
    }
}

/// The animal model's r_G [interval], or "not estimable".
pub fn animal_text(a: &AnimalPair) -> String {
    match (a.r(), a.interval()) {
        (Some(r), Some((l, u))) => with_interval(r, l, u),
        _ => "not estimable".to_string(),
    }
}

/// The reading in words: for each encoding and trait, the pairs of environments whose r_G is clearly below
/// 1 by Falconer's estimator, by the bivariate animal model (`animal`, when fitted) or by both, or that none
/// is.
pub fn reading(results: &[CrossEnvironment], animal: &[AnimalPair]) -> Vec<String> {
    results
        .iter()
        .map(|c| {
            let (mut both, mut falconer, mut model) = (Vec::new(), Vec::new(), Vec::new());
            for p in &c.pairs {
                let a = matching(animal, c, p);
                let below = (p.clearly_below_one(), a.is_some_and(|a| a.clearly_below_one()));
                let text = match a {
                    Some(a) => format!(
                        "{} and {} ({}; animal model {})",
                        p.x,
                        p.y,
                        r_text(p),
                        animal_text(a)
                    ),
                    None => format!("{} and {} ({})", p.x, p.y, r_text(p)),
                };
                match below {
                    (true, true) => both.push(text),
                    (true, false) => falconer.push(text),
                    (false, true) => model.push(text),
                    (false, false) => {}
                }
            }
            let estimable = c.pairs.iter().filter(|p| p.r.is_some()).count();
            let what = format!("{}, {} encoding", c.trait_.name(), c.encoding);
            if animal.is_empty() {
                return falconer_only(&what, estimable, c.records, &falconer);
            }
            let mut clauses = Vec::new();
            if !both.is_empty() {
                clauses.push(format!("by both estimators between {}", both.join(", ")));
            }
            if !falconer.is_empty() {
                clauses.push(format!(
                    "by Falconer's alone between {}",
                    falconer.join(", ")
                ));
            }
            if !model.is_empty() {
                clauses.push(format!(
                    "by the animal model alone between {}",
                    model.join(", ")
                ));
            }
            if clauses.is_empty() {
                format!(
                    "{what}: no r_G is clearly below 1 by either estimator; these environments rank robots \
                     alike as far as {} offspring and the whole pedigree tell.",
                    c.records
                )
            } else {
                format!(
                    "{what}: r_G is clearly below 1 {}: the ranking of robots changes with the ground.",
                    clauses.join("; ")
                )
            }
        })
        .collect()
}

/// The reading of Falconer's estimates alone.
fn falconer_only(what: &str, estimable: usize, records: usize, below: &[String]) -> String {
    if estimable == 0 {
        format!("{what}: r_G is not estimable ({records} offspring).")
    } else if below.is_empty() {
        format!(
            "{what}: no r_G is clearly below 1; these environments rank robots alike as far as \
             {records} offspring tell."
        )
    } else {
        format!(
            "{what}: r_G is clearly below 1 between {}: the ranking of robots changes with the ground.",
            below.join(", ")
        )
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::dataset::{Environments, Status};
    use robot::Shares;

    /// A run of `n` parent pairs in generation 0 and one child each in generation 1, in two environments:
    /// speed in "a" is the genetic value g, in "b" it is `b_of(g)`; the child inherits the midparent g.
    pub(crate) fn run(n: usize, b_of: impl Fn(f64) -> f64) -> Run {
        let mut individuals = Vec::new();
        let mut values = std::collections::HashMap::new();
        let mut traits_of = |id: i64, speed_a: f64, speed_b: f64| {
            let mut a = [None; Trait::COUNT];
            a[Trait::SPEED.index()] = Some(speed_a);
            a[Trait::SIZE.index()] = Some(5.0);
            let mut b = a;
            b[Trait::SPEED.index()] = Some(speed_b);
            values.insert(id, vec![Some(a), Some(b)]);
            let mut mean = a;
            mean[Trait::SPEED.index()] = Some((speed_a + speed_b) / 2.0);
            mean
        };
        for p in 0..2 * n {
            // Genetic values spread over [0, 1), with a small "environmental" wobble per individual.
            let g = (p as f64 * 0.618_034).fract();
            let wobble = ((p * 7919) % 13) as f64 / 130.0;
            let traits = traits_of(p as i64, g + wobble, b_of(g) + wobble);
            individuals.push(Individual {
                id: p as i64,
                generation: 0,
                position: p as u32,
                parents: Vec::new(),
                shares: None,
                status: Status::Ok,
                traits,
            });
        }
        for c in 0..n {
            let (pa, pb) = (2 * c, 2 * c + 1);
            let g = ((pa as f64 * 0.618_034).fract() + (pb as f64 * 0.618_034).fract()) / 2.0;
            let wobble = ((c * 104_729) % 11) as f64 / 110.0;
            let id = (2 * n + c) as i64;
            let traits = traits_of(id, g + wobble, b_of(g) + wobble);
            individuals.push(Individual {
                id,
                generation: 1,
                position: c as u32,
                parents: vec![pa as i64, pb as i64],
                shares: Some(Shares {
                    body: 0.5,
                    brain: 0.5,
                }),
                status: Status::Ok,
                traits,
            });
        }
        let mut r = Run::new(
            "x.sqlite".into(),
            1,
            "gxe".into(),
            "tree".into(),
            "speed".into(),
            0,
            1,
            (2 * n) as u32,
            2,
            true,
            individuals,
        );
        r.environments = Environments {
            names: vec!["a".into(), "b".into()],
            values,
        };
        r
    }

    fn bootstrap() -> BootstrapConfig {
        BootstrapConfig {
            replicates: 200,
            ..BootstrapConfig::default()
        }
    }

    #[test]
    fn a_trait_the_environments_reverse_has_r_g_near_minus_one_and_the_reading_says_so() {
        let d = Dataset {
            runs: vec![run(150, |g| 1.0 - g)],
        };
        assert_eq!(varying_traits(&d), [Trait::SPEED]);
        let c = cross_environment(&d, &[Trait::SPEED], Generations::First, &bootstrap());
        assert_eq!(c.len(), 1);
        let p = &c[0].pairs[0];
        let r = p.r.unwrap();
        assert!(r < -0.8, "r_G {r}");
        assert!(p.clearly_below_one());
        assert!(
            reading(&c, &[])[0].contains("clearly below 1 between a and b"),
            "{:?}",
            reading(&c, &[])
        );
    }

    #[test]
    fn a_trait_the_environments_only_shift_has_r_g_near_one() {
        let d = Dataset {
            runs: vec![run(150, |g| 2.0 * g + 0.3)],
        };
        let c = cross_environment(&d, &[Trait::SPEED], Generations::First, &bootstrap());
        let p = &c[0].pairs[0];
        let r = p.r.unwrap();
        assert!(r > 0.85, "r_G {r}");
        assert!(!p.clearly_below_one(), "{:?}", p.interval);
        let (low, high) = p.interval.unwrap();
        assert!(low < r && r < high);
        let h = heritability_by_environment(&d, &[Trait::SPEED], &bootstrap());
        assert_eq!(h.len(), 2);
        let table = heritability_table(&h);
        assert_eq!(table.rows.len(), 1);
    }

    #[test]
    fn the_animal_model_stands_beside_falconer_in_the_table_and_the_reading() {
        use crate::stats::animal::Inheritance;
        use crate::study::bivariate::animal_cross_environment;
        let d = Dataset {
            runs: vec![run(150, |g| 1.0 - g)],
        };
        let c = cross_environment(&d, &[Trait::SPEED], Generations::First, &bootstrap());
        let animal =
            animal_cross_environment(&d, &[Trait::SPEED], Inheritance::Mendelian, |_| {}).unwrap();
        assert_eq!(animal.len(), 1);
        let a = &animal[0];
        assert_eq!((a.records, a.animals), (450, 450));
        assert!(a.r().unwrap() < -0.8, "{a:?}");
        assert!(a.clearly_below_one());
        let words = reading(&c, &animal);
        assert!(
            words[0].contains("clearly below 1 by both estimators between a and b"),
            "{words:?}"
        );
        assert!(words[0].contains("animal model"), "{words:?}");
        let table = correlation_table(&c, &animal);
        let column = table
            .columns
            .iter()
            .position(|c| c == "animal_r_g")
            .unwrap();
        assert!(
            matches!(table.rows[0][column], Cell::Num(_)),
            "{:?}",
            table.rows[0]
        );
        // Without the animal model the table keeps Falconer's columns alone.
        assert!(
            !correlation_table(&c, &[])
                .columns
                .iter()
                .any(|c| c.starts_with("animal"))
        );
    }

    #[test]
    fn a_run_evaluated_in_one_environment_alone_reads_its_traits_there() {
        let r = run(3, |g| 1.0 - g);
        let b = r.in_environment("b").unwrap();
        let child = &b.generations[1][0];
        let expected = r.environments.values[&child.id][1].unwrap();
        assert_eq!(child.traits, expected);
        assert!(r.in_environment("c").is_none());
    }
}
