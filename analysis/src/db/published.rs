//! A published dataset read back: the tables `analysis export` writes (`--out`, and `--environments` for each
//! individual's results in every environment of a list), as the runs the databases would give, for the
//! analyses that need only the individuals, their parents and their traits.
//!
//! What the tables do not hold stays empty: crossover shares (so only the Mendelian animal model), the runs'
//! seeds, configs and engines. A run's fitness trait is taken to be speed when every fitness equals the
//! speed, and is "fitness" otherwise.

use super::super::dataset::{Dataset, Individual, Run, Status};
use super::super::error::{AnalysisError, Result};
use super::super::traits::Trait;
use std::collections::{BTreeMap, HashMap};
use std::io::Read;
use std::path::{Path, PathBuf};

type Row = HashMap<String, String>;

/// A run's rows by (database, run index).
type Key = (String, u32);

/// The runs of the individuals table at `individuals`, each with its results in every environment from the
/// table at `environments` when given. Either may be gzip-compressed (a name ending in `.gz`).
pub fn read_published(individuals: &Path, environments: Option<&Path>) -> Result<Dataset> {
    let rows = read_table(individuals)?;
    let stem = individuals
        .file_name()
        .map(|n| {
            n.to_string_lossy()
                .split('.')
                .next()
                .unwrap_or("")
                .to_string()
        })
        .unwrap_or_default();
    let mut runs: BTreeMap<Key, (Row, Vec<Individual>)> = BTreeMap::new();
    for (line, row) in rows.iter().enumerate() {
        let at = |reason: String| bad(individuals, line, reason);
        let key = (database(row, &stem), field(row, "run").map_err(at)?);
        let individual = individual(row).map_err(at)?;
        runs.entry(key)
            .or_insert_with(|| (row.clone(), Vec::new()))
            .1
            .push(individual);
    }
    let mut grounds = match environments {
        Some(path) => environment_rows(path, &stem)?,
        None => HashMap::new(),
    };
    let mut out = Vec::with_capacity(runs.len());
    for (key, (first, individuals_of)) in runs {
        let mut run =
            run_of(&key, &first, individuals_of).map_err(|reason| AnalysisError::BadInput {
                path: individuals.to_path_buf(),
                reason: format!("run {} of {}: {reason}", key.1, key.0),
            })?;
        if let Some(g) = grounds.remove(&key) {
            set_environments(&mut run, g);
        }
        out.push(run);
    }
    Ok(Dataset { runs: out })
}

fn bad(path: &Path, line: usize, reason: String) -> AnalysisError {
    AnalysisError::BadInput {
        path: path.to_path_buf(),
        reason: format!("row {}: {reason}", line + 1),
    }
}

/// The rows of a CSV file (gzip-compressed when its name ends in `.gz`) as maps from column to text.
fn read_table(path: &Path) -> Result<Vec<Row>> {
    let fail = |reason: String| AnalysisError::BadInput {
        path: path.to_path_buf(),
        reason,
    };
    let bytes = std::fs::read(path).map_err(|e| fail(e.to_string()))?;
    let text = if path.extension().is_some_and(|e| e == "gz") {
        let mut text = String::new();
        flate2::read::GzDecoder::new(&bytes[..])
            .read_to_string(&mut text)
            .map_err(|e| fail(e.to_string()))?;
        text
    } else {
        String::from_utf8(bytes).map_err(|e| fail(e.to_string()))?
    };
    let mut lines = text.lines();
    let header = split(lines.next().ok_or_else(|| fail("empty".into()))?);
    Ok(lines
        .filter(|l| !l.is_empty())
        .map(|l| header.iter().cloned().zip(split(l)).collect())
        .collect())
}

/// One CSV line's fields (a quoted field may hold commas and doubled quotes).
fn split(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        let last = out.last_mut().expect("a field");
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                chars.next();
                last.push('"');
            }
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(String::new()),
            c => last.push(c),
        }
    }
    out
}

fn text<'a>(row: &'a Row, column: &str) -> std::result::Result<&'a str, String> {
    row.get(column)
        .map(String::as_str)
        .ok_or_else(|| format!("no column {column}"))
}

fn field<T: std::str::FromStr>(row: &Row, column: &str) -> std::result::Result<T, String> {
    let v = text(row, column)?;
    v.parse()
        .map_err(|_| format!("{column} = {v:?} is not a number"))
}

/// The row's database: its `database` column (tables of several databases), else the file's stem.
fn database(row: &Row, stem: &str) -> String {
    row.get("database")
        .cloned()
        .unwrap_or_else(|| stem.to_string())
}

/// Every trait's value in a row (none where empty or not a number).
fn traits(row: &Row) -> [Option<f64>; Trait::COUNT] {
    Trait::ALL.map(|t| {
        row.get(t.name())
            .and_then(|v| v.parse().ok())
            .filter(|v: &f64| v.is_finite())
    })
}

fn individual(row: &Row) -> std::result::Result<Individual, String> {
    let mut parents = Vec::new();
    for column in ["parent1_id", "parent2_id"] {
        if !text(row, column)?.is_empty() {
            parents.push(field(row, column)?);
        }
    }
    let status = text(row, "status")?;
    Ok(Individual {
        id: field(row, "id")?,
        generation: field(row, "generation")?,
        position: field(row, "position")?,
        parents,
        shares: None,
        status: Status::parse(status).ok_or_else(|| format!("status {status:?}"))?,
        traits: traits(row),
    })
}

fn run_of(
    key: &Key,
    first: &Row,
    individuals: Vec<Individual>,
) -> std::result::Result<Run, String> {
    let generations = individuals
        .iter()
        .map(|i| i.generation + 1)
        .max()
        .unwrap_or(0);
    let population = individuals.iter().filter(|i| i.generation == 0).count() as u32;
    let speed = |i: &Individual| (i.traits[Trait::FITNESS.index()], i.get(Trait::SPEED));
    let fitness = if individuals.iter().all(|i| {
        let (f, s) = speed(i);
        f.is_none() || f == s
    }) {
        "speed"
    } else {
        "fitness"
    };
    Ok(Run::new(
        PathBuf::from(format!("{}.sqlite", key.0)),
        field(first, "experiment_id")?,
        text(first, "experiment")?.to_string(),
        text(first, "encoding")?.to_string(),
        fitness.to_string(),
        key.1,
        0,
        population,
        generations,
        true,
        individuals,
    ))
}

/// Per run: the environments' names by index, and each individual's rows by environment index.
type Grounds = (BTreeMap<usize, String>, HashMap<i64, BTreeMap<usize, Row>>);

fn environment_rows(path: &Path, stem: &str) -> Result<HashMap<Key, Grounds>> {
    let mut by_run: HashMap<Key, Grounds> = HashMap::new();
    for (line, row) in read_table(path)?.into_iter().enumerate() {
        let at = |reason: String| bad(path, line, reason);
        let key = (database(&row, stem), field(&row, "run").map_err(at)?);
        let k: usize = field(&row, "environment").map_err(at)?;
        let id: i64 = field(&row, "id").map_err(at)?;
        let (names, values) = by_run.entry(key).or_default();
        names.insert(k, text(&row, "name").map_err(at)?.to_string());
        values.entry(id).or_default().insert(k, row);
    }
    Ok(by_run)
}

fn set_environments(run: &mut Run, (names, values): Grounds) {
    let order: Vec<usize> = names.keys().copied().collect();
    run.environments.names = names.into_values().collect();
    run.environments.values = values
        .into_iter()
        .map(|(id, rows)| {
            let per = order
                .iter()
                .map(|k| {
                    rows.get(k)
                        .filter(|r| r.get("status").is_some_and(|s| s == "ok"))
                        .map(traits)
                })
                .collect();
            (id, per)
        })
        .collect();
}
