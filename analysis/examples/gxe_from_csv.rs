//! The genotype-by-environment r_G of a study from its published dataset (`analysis export --out ...
//! --environments ...`, e.g. docs/study/gxe/data/), without the databases: Falconer's cross-covariance
//! estimator with its bootstrap interval (the report's table, to check that the dataset reads back into the
//! same runs) and the bivariate animal model with its profile-likelihood interval, both by the code the
//! report runs, printed as a Markdown table.
//!
//! ```sh
//! cargo run --release -p analysis --example gxe_from_csv -- \
//!     docs/study/gxe/data/gxe-study.csv.gz docs/study/gxe/data/gxe-study-environments.csv.gz
//! ```
//!
//! The dataset has no crossover shares, so the animal model's A is the Mendelian one (the report's too).

use analysis::stats::animal::Inheritance;
use analysis::stats::bootstrap::BootstrapConfig;
use analysis::study::bivariate::animal_cross_environment;
use analysis::study::environments::{CrossEnvironment, animal_text, cross_environment, reading};
use analysis::study::genetic_correlations::Generations;
use analysis::{Dataset, Individual, Run, Status, Trait};
use std::collections::{BTreeMap, HashMap};
use std::io::Read;
use std::path::PathBuf;
use std::time::Instant;

type Row = HashMap<String, String>;

/// A gzip-compressed (or plain) CSV file's rows as maps from column name to text.
fn read_csv(path: &str) -> Result<Vec<Row>, String> {
    let bytes = std::fs::read(path).map_err(|e| format!("{path}: {e}"))?;
    let mut text = String::new();
    if path.ends_with(".gz") {
        flate2::read::GzDecoder::new(&bytes[..])
            .read_to_string(&mut text)
            .map_err(|e| format!("{path}: {e}"))?;
    } else {
        text = String::from_utf8(bytes).map_err(|e| format!("{path}: {e}"))?;
    }
    let mut lines = text.lines();
    let header = split(lines.next().ok_or(format!("{path}: empty"))?);
    Ok(lines
        .filter(|l| !l.is_empty())
        .map(|l| header.iter().cloned().zip(split(l)).collect())
        .collect())
}

/// One CSV line's fields (quoted fields may hold commas and doubled quotes).
fn split(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                chars.next();
                out.last_mut().expect("a field").push('"');
            }
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(String::new()),
            c => out.last_mut().expect("a field").push(c),
        }
    }
    out
}

fn field<T: std::str::FromStr>(row: &Row, column: &str) -> Result<T, String> {
    row.get(column)
        .ok_or(format!("no column {column}"))?
        .parse()
        .map_err(|_| format!("{column} = {:?} is not a number", row[column]))
}

/// Every trait's value in a row (none where empty).
fn traits(row: &Row) -> [Option<f64>; Trait::COUNT] {
    Trait::ALL.map(|t| row.get(t.name()).and_then(|v| v.parse().ok()))
}

/// The runs of the individuals' table, each with its results in every environment.
fn dataset(individuals: &[Row], environments: &[Row]) -> Result<Dataset, String> {
    type Key = (String, u32);
    let mut runs: BTreeMap<Key, (Row, Vec<Individual>)> = BTreeMap::new();
    for row in individuals {
        let key = (row["database"].clone(), field(row, "run")?);
        let parents = ["parent1_id", "parent2_id"]
            .iter()
            .filter(|c| !row[**c].is_empty())
            .map(|c| field(row, c))
            .collect::<Result<Vec<i64>, _>>()?;
        let individual = Individual {
            id: field(row, "id")?,
            generation: field(row, "generation")?,
            position: field(row, "position")?,
            parents,
            shares: None,
            status: Status::parse(&row["status"]).ok_or(format!("status {}", row["status"]))?,
            traits: traits(row),
        };
        runs.entry(key)
            .or_insert_with(|| (row.clone(), Vec::new()))
            .1
            .push(individual);
    }
    // By run: the environments' names by index, and each individual's rows by environment index.
    type Grounds = (BTreeMap<usize, String>, HashMap<i64, BTreeMap<usize, Row>>);
    let mut by_run: HashMap<Key, Grounds> = HashMap::new();
    for row in environments {
        let key = (row["database"].clone(), field(row, "run")?);
        let (names, values) = by_run.entry(key).or_default();
        let k: usize = field(row, "environment")?;
        names.insert(k, row["name"].clone());
        values
            .entry(field(row, "id")?)
            .or_default()
            .insert(k, row.clone());
    }
    let mut out = Vec::new();
    for (key, (first, individuals)) in runs {
        let generations = individuals
            .iter()
            .map(|i| i.generation + 1)
            .max()
            .unwrap_or(0);
        let population = individuals.iter().filter(|i| i.generation == 0).count() as u32;
        let mut run = Run::new(
            PathBuf::from(format!("{}.sqlite", key.0)),
            field(&first, "experiment_id")?,
            first["experiment"].clone(),
            first["encoding"].clone(),
            "speed".into(),
            key.1,
            0,
            population,
            generations,
            true,
            individuals,
        );
        if let Some((names, values)) = by_run.remove(&key) {
            let count = names.len();
            run.environments.names = names.into_values().collect();
            run.environments.values = values
                .into_iter()
                .map(|(id, rows)| {
                    let per = (0..count)
                        .map(|k| rows.get(&k).filter(|r| r["status"] == "ok").map(traits))
                        .collect();
                    (id, per)
                })
                .collect();
        }
        out.push(run);
    }
    Ok(Dataset { runs: out })
}

fn falconer_text(c: &CrossEnvironment, x: &str, y: &str) -> String {
    c.pairs
        .iter()
        .find(|p| p.x == x && p.y == y)
        .map_or("-".into(), |p| match (p.r, p.interval) {
            (Some(r), Some((l, u))) => analysis::format::with_interval(r, l, u),
            _ => "not estimable".into(),
        })
}

fn main() -> Result<(), String> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let [individuals, environments] = &args[..] else {
        return Err("usage: gxe_from_csv INDIVIDUALS.csv.gz ENVIRONMENTS.csv.gz".into());
    };
    let d = dataset(&read_csv(individuals)?, &read_csv(environments)?)?;
    eprintln!(
        "{} runs, {} individuals, environments {:?}",
        d.runs.len(),
        d.runs
            .iter()
            .map(|r| r.generations.iter().flatten().count())
            .sum::<usize>(),
        d.environment_names()
    );
    let traits = [Trait::SPEED, "balance".parse().map_err(|e| format!("{e}"))?];
    let first = cross_environment(&d, &traits, Generations::First, &BootstrapConfig::default());
    let started = Instant::now();
    let animal = animal_cross_environment(&d, &traits, Inheritance::Mendelian, |p| {
        eprintln!(
            "{} {} {}–{}: {} ({} records, {:.1} s so far)",
            p.encoding,
            p.trait_.name(),
            p.x,
            p.y,
            animal_text(p),
            p.records,
            started.elapsed().as_secs_f64()
        );
    })
    .map_err(|e| e.to_string())?;
    println!(
        "| trait | encoding | environments | Falconer | animal model | difference | animal model h² | \
         ℓ ratio at r_G = 1 | factorisations |"
    );
    println!("|---|---|---|---|---|---:|---|---:|---:|");
    for c in &first {
        for a in animal
            .iter()
            .filter(|a| a.encoding == c.encoding && a.trait_ == c.trait_)
        {
            let (h2, lrt, factorisations) = match &a.fit {
                Ok(e) => (
                    format!("{:.2}, {:.2}", e.heritability[0], e.heritability[1]),
                    e.correlation.as_ref().map_or("-".into(), |g| {
                        format!("{:.2}", 2.0 * (e.log_likelihood - g.log_likelihood_at_one))
                    }),
                    e.factorisations.to_string(),
                ),
                Err(e) => (e.to_string(), "-".into(), "-".into()),
            };
            let falconer = c
                .pairs
                .iter()
                .find(|p| p.x == a.x && p.y == a.y)
                .and_then(|p| p.r);
            let difference = match (a.r(), falconer) {
                (Some(m), Some(f)) => format!("{:+.3}", m - f),
                _ => "-".into(),
            };
            println!(
                "| {} | {} | {}–{} | {} | {} | {difference} | {h2} | {lrt} | {factorisations} |",
                c.trait_.name(),
                c.encoding,
                a.x,
                a.y,
                falconer_text(c, &a.x, &a.y),
                animal_text(a),
            );
        }
    }
    println!();
    for line in reading(&first, &animal) {
        println!("{line}\n");
    }
    eprintln!(
        "the animal model: {:.1} s for {} fits",
        started.elapsed().as_secs_f64(),
        animal.len()
    );
    Ok(())
}
