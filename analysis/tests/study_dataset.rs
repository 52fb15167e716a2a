//! The published dataset of the paper study (`docs/study/paper/data/`) reads back: every individual of both
//! arms is there, and the report's tables committed beside it follow from its rows (the first-generation h²
//! and the median speed of the last generation, recomputed from the table here).

use flate2::read::GzDecoder;
use std::collections::HashMap;
use std::io::Read;
use std::path::{Path, PathBuf};

fn paper() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/study/paper")
}

/// A CSV file's rows as maps from column name to text (quoted fields may hold commas).
fn read_csv(text: &str) -> Vec<HashMap<String, String>> {
    let mut lines = text.lines();
    let header = split(lines.next().expect("a header"));
    lines
        .map(|l| header.iter().cloned().zip(split(l)).collect())
        .collect()
}

fn split(line: &str) -> Vec<String> {
    let mut out = vec![String::new()];
    let mut quoted = false;
    let mut chars = line.chars().peekable();
    while let Some(c) = chars.next() {
        match c {
            '"' if quoted && chars.peek() == Some(&'"') => {
                chars.next();
                out.last_mut().unwrap().push('"');
            }
            '"' => quoted = !quoted,
            ',' if !quoted => out.push(String::new()),
            c => out.last_mut().unwrap().push(c),
        }
    }
    out
}

fn dataset() -> Vec<HashMap<String, String>> {
    let file = std::fs::File::open(paper().join("data/paper-study.csv.gz")).unwrap();
    let mut text = String::new();
    GzDecoder::new(file).read_to_string(&mut text).unwrap();
    read_csv(&text)
}

fn table(name: &str) -> Vec<HashMap<String, String>> {
    read_csv(&std::fs::read_to_string(paper().join("tables").join(name)).unwrap())
}

fn number(row: &HashMap<String, String>, column: &str) -> f64 {
    row[column]
        .parse()
        .unwrap_or_else(|_| panic!("{column} = {:?}", row[column]))
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    let n = v.len();
    if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    }
}

#[test]
fn the_committed_dataset_holds_every_individual_and_gives_the_reports_numbers() {
    let rows = dataset();
    assert_eq!(rows.len(), 100_000, "two arms of 10 runs of 50 x 100");
    let mut per_generation: HashMap<(String, String, String), usize> = HashMap::new();
    for r in &rows {
        *per_generation
            .entry((
                r["encoding"].clone(),
                r["run"].clone(),
                r["generation"].clone(),
            ))
            .or_default() += 1;
        assert_eq!(r["status"], "ok", "no evaluation of the study failed");
        assert_eq!(
            r["generation"] == "0",
            r["parent1_id"].is_empty(),
            "only generation 0 has no parents"
        );
    }
    assert_eq!(per_generation.len(), 2 * 10 * 50);
    assert!(per_generation.values().all(|&n| n == 100));

    // Pooled first-generation slopes of offspring on midparent, as in tables/first_generation.csv.
    let key = |r: &HashMap<String, String>, id: &str| (r["database"].clone(), id.to_string());
    let by_id: HashMap<(String, String), &HashMap<String, String>> =
        rows.iter().map(|r| (key(r, &r["id"]), r)).collect();
    let first = table("first_generation.csv");
    for (encoding, t) in [
        ("tree", "size"),
        ("lsystem", "proportion"),
        ("tree", "speed"),
    ] {
        let (mut x, mut y) = (Vec::new(), Vec::new());
        for child in rows
            .iter()
            .filter(|r| r["encoding"] == encoding && r["generation"] == "1")
        {
            let parent = |c: &str| by_id[&key(child, &child[c])];
            x.push((number(parent("parent1_id"), t) + number(parent("parent2_id"), t)) / 2.0);
            y.push(number(child, t));
        }
        let n = x.len() as f64;
        let (mx, my) = (x.iter().sum::<f64>() / n, y.iter().sum::<f64>() / n);
        let sxy: f64 = x.iter().zip(&y).map(|(a, b)| (a - mx) * (b - my)).sum();
        let sxx: f64 = x.iter().map(|a| (a - mx) * (a - mx)).sum();
        let row = first
            .iter()
            .find(|r| r["encoding"] == encoding && r["trait"] == t)
            .unwrap();
        let reported = number(row, "h2");
        assert_eq!(x.len(), 1000, "{encoding} {t}");
        assert!(
            (sxy / sxx - reported).abs() < 1e-9,
            "{encoding} {t}: {} from the data, {reported} in the report",
            sxy / sxx
        );
    }

    // Median over runs of each run's median speed in generation 49, as in tables/series_speed.csv.
    let series = table("series_speed.csv");
    for encoding in ["tree", "lsystem"] {
        let per_run: Vec<f64> = (0..10)
            .map(|run| {
                median(
                    rows.iter()
                        .filter(|r| {
                            r["encoding"] == encoding
                                && r["run"] == run.to_string()
                                && r["generation"] == "49"
                        })
                        .map(|r| number(r, "speed"))
                        .collect(),
                )
            })
            .collect();
        let row = series
            .iter()
            .find(|r| r["encoding"] == encoding && r["generation"] == "49")
            .unwrap();
        let reported = number(row, "median");
        let from_data = median(per_run);
        assert!(
            (from_data - reported).abs() < 1e-12 * reported.abs().max(1.0),
            "{encoding}: {from_data} from the data, {reported} in the report"
        );
    }
}
