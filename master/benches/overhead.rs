//! The master's own cost per generation (variation + database writes) against the generation's wall time,
//! and the speed-up from one to two local workers, on the quick config or another.
//!
//! `cargo bench -p master --bench overhead [-- --config master/benches/late-workload.toml] [--pairs N]`
//! (runs the experiment with one and with two local workers, N times each in alternating order; a few
//! minutes per pair). The output ends with the row of docs/performance-master.md, "Master (overhead and
//! scaling)".

use bench_rows::Table;
use std::process::Command;
use std::time::Instant;

struct Figures {
    total_s: f64,
    gens: Vec<(i64, f64, f64)>,
}

fn run(workers: u32, config: &str) -> Figures {
    let dir = tempfile::tempdir().expect("temp dir");
    let db = dir.path().join("bench.sqlite");
    let t = Instant::now();
    let status = Command::new(env!("CARGO_BIN_EXE_master"))
        .args(["run", "--config", config, "--db"])
        .arg(&db)
        .args(["--local-workers", &workers.to_string()])
        .env("RUST_LOG", "warn")
        .status()
        .expect("run master");
    assert!(status.success(), "master failed");
    let total_s = t.elapsed().as_secs_f64();
    let rt = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .expect("runtime");
    let gens = rt.block_on(async {
        let reader = lineage::Reader::open(&db).await.expect("open");
        let generations = reader
            .snapshot()
            .await
            .expect("read")
            .generations()
            .await
            .expect("generations");
        generations
            .iter()
            .map(|g| {
                (
                    i64::from(g.generation),
                    g.wall_seconds.unwrap_or(f64::NAN),
                    g.master_seconds.unwrap_or(f64::NAN),
                )
            })
            .collect::<Vec<_>>()
    });
    Figures { total_s, gens }
}

/// The value after `flag` on the command line, if any.
fn arg<'a>(args: &'a [String], flag: &str) -> Option<&'a str> {
    args.iter()
        .position(|a| a == flag)
        .and_then(|i| args.get(i + 1))
        .map(String::as_str)
}

fn sums(f: &Figures) -> (f64, f64) {
    f.gens
        .iter()
        .fold((0.0, 0.0), |(w, m), g| (w + g.1, m + g.2))
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let config = arg(&args, "--config")
        .map(|p| {
            // cargo runs benches in the package directory; a relative path means the workspace's.
            let path = std::path::Path::new(p);
            if path.is_absolute() || path.exists() {
                path.to_path_buf()
            } else {
                std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                    .join("..")
                    .join(path)
            }
        })
        .unwrap_or_else(|| {
            concat!(env!("CARGO_MANIFEST_DIR"), "/../experiments/quick.toml").into()
        });
    let config = config.to_str().expect("UTF-8 config path");
    // This host's speed drifts between minutes, so one pass of each is a ratio of two different machines.
    // Pairs alternate their order (1 then 2 workers, then 2 then 1, ...) so that a steady drift biases
    // every other pair the other way, and the median pair is the figure.
    let pairs: usize = arg(&args, "--pairs")
        .map(|p| p.parse().expect("--pairs N: a whole number"))
        .unwrap_or(1)
        .max(1);
    let mut ratios = Vec::with_capacity(pairs);
    // Per pair: generation wall time and the master's share of it (%), with one worker and with two.
    let mut measured: Vec<[f64; 4]> = Vec::with_capacity(pairs);
    for pair in 0..pairs {
        let (one, two) = if pair % 2 == 0 {
            let one = run(1, config);
            (one, run(2, config))
        } else {
            let two = run(2, config);
            (run(1, config), two)
        };
        println!(
            "pair {} of {pairs} ({}): {} generations",
            pair + 1,
            if pair % 2 == 0 {
                "1 worker first"
            } else {
                "2 workers first"
            },
            one.gens.len()
        );
        println!(
            "gen | 1 worker: wall s, master s, master % | 2 workers: wall s, master s, master %"
        );
        for ((g, w1, m1), (_, w2, m2)) in one.gens.iter().zip(&two.gens) {
            println!(
                "{g:3} | {w1:7.3} {m1:7.4} {:5.2}% | {w2:7.3} {m2:7.4} {:5.2}%",
                100.0 * m1 / w1,
                100.0 * m2 / w2
            );
        }
        let ((w1, m1), (w2, m2)) = (sums(&one), sums(&two));
        println!(
            "master overhead: {:.2}% of generation wall time with 1 worker, {:.2}% with 2",
            100.0 * m1 / w1,
            100.0 * m2 / w2
        );
        println!(
            "generation wall time: 1 worker {w1:.2} s, 2 workers {w2:.2} s, speed-up {:.2}x",
            w1 / w2
        );
        println!(
            "whole command (incl. start-up): 1 worker {:.2} s, 2 workers {:.2} s",
            one.total_s, two.total_s
        );
        ratios.push(w1 / w2);
        measured.push([w1, w2, 100.0 * m1 / w1, 100.0 * m2 / w2]);
    }
    if pairs > 1 {
        let mut sorted = ratios.clone();
        sorted.sort_by(f64::total_cmp);
        let median = if pairs % 2 == 1 {
            sorted[pairs / 2]
        } else {
            0.5 * (sorted[pairs / 2 - 1] + sorted[pairs / 2])
        };
        let list: Vec<String> = ratios.iter().map(|r| format!("{r:.2}")).collect();
        println!(
            "speed-up over {pairs} pairs: {} (median {median:.2}x, range {:.2}-{:.2}x)",
            list.join(", "),
            sorted[0],
            sorted[pairs - 1]
        );
    }
    print_row(
        arg(&args, "--config").unwrap_or("experiments/quick.toml"),
        &ratios,
        &measured,
    );
}

/// The docs' row: each pair's speed-up, their median, and the ranges of wall time and master's share.
fn print_row(workload: &str, ratios: &[f64], measured: &[[f64; 4]]) {
    let mut sorted = ratios.to_vec();
    sorted.sort_by(f64::total_cmp);
    let n = sorted.len();
    let median = 0.5 * (sorted[(n - 1) / 2] + sorted[n / 2]);
    let range = |k: usize, decimals: usize, unit: &str| {
        let column = measured.iter().map(|m| m[k]);
        let lo = column.clone().fold(f64::INFINITY, f64::min);
        let hi = column.fold(f64::NEG_INFINITY, f64::max);
        let (lo, hi) = (format!("{lo:.decimals$}"), format!("{hi:.decimals$}"));
        if lo == hi {
            format!("{lo} {unit}")
        } else {
            format!("{lo}–{hi} {unit}")
        }
    };
    let each: Vec<String> = ratios.iter().map(|r| format!("{r:.2}x")).collect();
    let mut table = Table::new(
        "| workload | pairs | speed-up of each pair | median | generation wall time, 1 worker | 2 workers | master's own time, 1 worker | 2 workers |",
        "|---|---:|---|---:|---:|---:|---:|---:|",
    );
    table.row(&[
        format!("`{workload}`"),
        n.to_string(),
        each.join(", "),
        format!("**{median:.2}x**"),
        range(0, 1, "s"),
        range(1, 1, "s"),
        range(2, 2, "%"),
        range(3, 2, "%"),
    ]);
    bench_rows::print(
        "docs/performance-master.md, \"Master (overhead and scaling)\"",
        &[&table],
    );
}
