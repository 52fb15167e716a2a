//! Does the study's heritability (first generation, and late) depend on the physics' approximations?
//!
//! `cargo bench -p sim --bench heritability [-- --threads 2 --fixture first-generation|late-generation
//! --runs N --reference-hz 2000 --fresh true --dump FILE --export-models DIR]` (engine options as in the other
//! benches change the candidate; `--runs N` takes the fixture's first N runs of each encoding, all by default;
//! `--dump` writes every robot's traits and parents as TSV, `--export-models` every robot as an MJCF model and
//! gait for `benches/mujoco/cross_engine.py`)
//!
//! The fidelity gate judges the default physics against a converged reference on moving and evolved
//! robots. The study's first-generation table (docs/study.md) is made of other robots: generations 0 and 1,
//! which mostly hardly move. This bench asks the gate's question of those robots and of the figure the
//! table reports. It takes generations 0 and 1 of runs of the paper study at scale `small`
//! (`benches/fixtures/first-generation-*.jsonl`: every individual with its parents' ids and the speed and
//! balance the study stored), simulates each with the candidate and with the gate's reference, and prints
//! per encoding:
//!
//! - how many robots the candidate reproduces bit for bit against the study's stored traits (the master,
//!   the worker and this bench run the same simulation);
//! - Spearman's rho of speed and of balance between candidate and reference, and the median relative speed
//!   error over the robots faster than 0.5 cm/s at the reference;
//! - h² of speed and of balance (the least-squares slope of offspring on midparent, as `analysis` computes
//!   it) under each physics over the same pairs, and the 95 % bootstrap interval of their difference;
//! - the same difference between the candidate and the candidate at a step 0.01 % longer, a change no
//!   physical model feels: what one evaluation's own noise does to h², the yardstick for the first.
//!
//! The reference's traits are kept in `benches/fixtures/first-generation-reference.tsv` (committed; 35
//! minutes on two cores for the 1,600 robots), keyed by robot and fingerprint under a first line naming the
//! reference's step and engine, so that a stale file is never used; `--fresh true` recomputes it.
//!
//! `--fixture late-generation` asks the same of the last two generations (48 and 49) of the one-run paper
//! study's tree and L-system runs (`late-generation-*.jsonl`; evolved robots, whose evaluations repeat
//! worse): the figure the per-generation panels report. A fixture is `NAME-ENCODING.jsonl` for each encoding that
//! has one, its reference `NAME-reference.tsv`; an offspring is an individual whose parents are all in it.
//!
//! The output ends with the rows of docs/study-physics.md, "Do the results depend on the physics?" (the
//! table of the fixture asked for).

mod common;

use bench_rows::Table;
use common::{
    Options, ReferenceSolve, bootstrap, describe, fingerprint, fixture_path, fixture_rows, median,
    par_map, reference_physics, spearman,
};
use robot::brain::Phenotype;
use sim::{Physics, Settings, evaluate_with};
use std::collections::HashMap;
use std::fmt::Write as _;
use std::path::PathBuf;
use std::time::Instant;

/// Speed (cm/s) above which a robot counts for the relative error, as in the fidelity gate.
const MOVING: f64 = 0.5;

/// One individual of the fixture.
struct Individual {
    run: u64,
    id: u64,
    generation: u64,
    parents: Vec<u64>,
    phenotype: Phenotype,
    /// Speed and balance the study stored.
    stored: Traits,
}

/// The two behavioural traits (NaN for a failed evaluation).
#[derive(Debug, Clone, Copy, PartialEq)]
struct Traits {
    speed: f64,
    balance: f64,
}

impl Traits {
    const FAILED: Traits = Traits {
        speed: f64::NAN,
        balance: f64::NAN,
    };

    fn get(&self, t: Trait) -> f64 {
        match t {
            Trait::Speed => self.speed,
            Trait::Balance => self.balance,
        }
    }
}

/// A trait that depends on the physics (size, limbs, proportion and coverage are the body's alone).
#[derive(Debug, Clone, Copy)]
enum Trait {
    Speed,
    Balance,
}

impl Trait {
    const ALL: [Trait; 2] = [Trait::Speed, Trait::Balance];

    fn name(self) -> &'static str {
        match self {
            Trait::Speed => "speed",
            Trait::Balance => "balance",
        }
    }
}

/// Reads a number the export wrote as text (Python's `repr`, which round-trips exactly).
fn exact(v: &serde_json::Value, what: &str) -> f64 {
    v.as_str()
        .and_then(|s| s.parse().ok())
        .unwrap_or_else(|| panic!("{what}: expected a number as text, got {v}"))
}

/// The fixture's individuals of `encoding` in runs below `runs`, or `None` when it has no file for it.
fn individuals(fixture: &str, encoding: &str, runs: u64) -> Option<Vec<Individual>> {
    // The study's decode settings: the paper's configs at their defaults with the 50-module cap.
    let settings = robot::DecodeSettings::default().with_max_modules(common::FIXTURE_MAX_MODULES);
    let count = |row: &serde_json::Value, key: &str| {
        row[key]
            .as_u64()
            .unwrap_or_else(|| panic!("{encoding}: {key} missing in {row}"))
    };
    let file = format!("{fixture}-{encoding}.jsonl");
    if !fixture_path(&file).exists() {
        return None;
    }
    let robots = fixture_rows(&file, &settings)
        .into_iter()
        .map(|(row, phenotype)| Individual {
            run: count(&row, "run"),
            id: count(&row, "id"),
            generation: count(&row, "generation"),
            parents: row["parents"]
                .as_array()
                .map(|a| a.iter().filter_map(serde_json::Value::as_u64).collect())
                .unwrap_or_default(),
            phenotype,
            stored: Traits {
                speed: exact(&row["speed"], "speed"),
                balance: exact(&row["balance"], "balance"),
            },
        })
        .filter(|i| i.run < runs)
        .collect();
    Some(robots)
}

/// One robot's traits under `settings` and `physics`.
fn traits_of(robot: &Individual, settings: &Settings, physics: &Physics) -> Traits {
    evaluate_with(&robot.phenotype, settings, physics).map_or(Traits::FAILED, |e| Traits {
        speed: e.traits.speed,
        balance: e.traits.balance,
    })
}

/// Every robot's traits under `settings` and `physics`.
fn simulate(
    robots: &[Individual],
    settings: &Settings,
    physics: &Physics,
    threads: usize,
) -> Vec<Traits> {
    par_map(robots.len(), threads, |i| {
        traits_of(&robots[i], settings, physics)
    })
}

/// The parent-offspring pairs: each individual whose parents are all in the fixture and whose traits and
/// parents' traits are finite under every physics, as its index and its parents' indices.
fn pairs(robots: &[Individual], physics: [&[Traits]; 3]) -> Vec<(usize, Vec<usize>)> {
    let index: HashMap<(u64, u64), usize> = robots
        .iter()
        .enumerate()
        .map(|(i, r)| ((r.run, r.id), i))
        .collect();
    let finite = |i: usize| {
        physics
            .iter()
            .all(|p| p[i].speed.is_finite() && p[i].balance.is_finite())
    };
    robots
        .iter()
        .enumerate()
        .filter(|(_, r)| !r.parents.is_empty())
        .filter_map(|(i, r)| {
            let parents: Option<Vec<usize>> = r
                .parents
                .iter()
                .map(|p| index.get(&(r.run, *p)).copied())
                .collect();
            let parents = parents?;
            (finite(i) && parents.iter().all(|&p| finite(p))).then_some((i, parents))
        })
        .collect()
}

/// The least-squares slope of offspring on midparent over `sample` (indices into `pairs`; a single parent
/// is its own midparent, as in `analysis`).
fn h2(pairs: &[(usize, Vec<usize>)], traits: &[Traits], t: Trait, sample: &[usize]) -> f64 {
    let points: Vec<(f64, f64)> = sample
        .iter()
        .map(|&k| {
            let (child, parents) = &pairs[k];
            let mid = parents.iter().map(|&p| traits[p].get(t)).sum::<f64>() / parents.len() as f64;
            (mid, traits[*child].get(t))
        })
        .collect();
    let n = points.len() as f64;
    let mx = points.iter().map(|p| p.0).sum::<f64>() / n;
    let my = points.iter().map(|p| p.1).sum::<f64>() / n;
    let sxy: f64 = points.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = points.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// The reference's traits computed earlier, by robot key ([`key`]), for the engine named in the file's first
/// line.
struct Cache {
    path: PathBuf,
    header: String,
    traits: HashMap<String, Traits>,
}

impl Cache {
    /// The committed file, or an empty cache when `fresh`, when there is none, or when it was made by another
    /// reference.
    fn open(fixture: &str, header: String, fresh: bool) -> Cache {
        let path = fixture_path(&format!("{fixture}-reference.tsv"));
        let text = if fresh {
            String::new()
        } else {
            std::fs::read_to_string(&path).unwrap_or_default()
        };
        let mut lines = text.lines();
        let traits = if lines.next() == Some(header.as_str()) {
            lines
                .filter_map(|l| {
                    let mut f = l.split('\t');
                    let key = f.next()?.to_string();
                    let speed = f.next()?.parse().ok()?;
                    let balance = f.next()?.parse().ok()?;
                    Some((key, Traits { speed, balance }))
                })
                .collect()
        } else {
            HashMap::new()
        };
        Cache {
            path,
            header,
            traits,
        }
    }

    fn save(&self) {
        let mut lines: Vec<String> = self
            .traits
            .iter()
            .map(|(k, t)| format!("{k}\t{}\t{}", t.speed, t.balance))
            .collect();
        lines.sort();
        let text = format!("{}\n{}\n", self.header, lines.join("\n"));
        if let Err(e) = std::fs::write(&self.path, text) {
            println!("  (could not save {}: {e})", self.path.display());
        }
    }
}

/// A robot's key in the cache: encoding, run, id and the fingerprint of what it decodes to.
fn key(encoding: &str, robot: &Individual) -> String {
    format!(
        "{encoding}/{}/{}#{:016x}",
        robot.run,
        robot.id,
        fingerprint(&robot.phenotype)
    )
}

/// The h² of trait `t` under `other` minus that under `base`, over every pair and with its bootstrap interval.
fn h2_difference(
    pairs: &[(usize, Vec<usize>)],
    base: &[Traits],
    other: &[Traits],
    t: Trait,
) -> (f64, f64, f64) {
    let all: Vec<usize> = (0..pairs.len()).collect();
    let (lo, hi) = bootstrap(&all, |s| h2(pairs, other, t, s) - h2(pairs, base, t, s));
    (h2(pairs, other, t, &all) - h2(pairs, base, t, &all), lo, hi)
}

/// The three evaluations of every robot of one encoding.
struct Runs<'a> {
    candidate: &'a [Traits],
    nudged: &'a [Traits],
    reference: &'a [Traits],
}

/// The rows of the docs' table, in order; [`report`] gives each encoding's column.
const ROWS: [&str; 10] = [
    "default reproduces the study's stored traits, bit for bit",
    "speed: rho default vs reference (vs itself nudged)",
    "speed: median error, robots faster than 0.5 cm/s",
    "h² speed: default / reference",
    "h² speed: reference - default (95 %)",
    "h² speed: nudged - default (95 %)",
    "balance: rho default vs reference",
    "h² balance: default / reference",
    "h² balance: reference - default (95 %)",
    "h² balance: nudged - default (95 %)",
];

/// Prints one encoding's figures and returns its column of the docs' table ([`ROWS`]).
fn report(encoding: &str, robots: &[Individual], runs: &Runs) -> Vec<String> {
    let Runs {
        candidate,
        nudged,
        reference,
    } = *runs;
    let same = (0..robots.len())
        .filter(|&i| candidate[i] == robots[i].stored)
        .count();
    let run_count = robots
        .iter()
        .map(|r| r.run)
        .collect::<std::collections::BTreeSet<_>>()
        .len();
    println!(
        "{encoding}: {} robots of {run_count} runs; the candidate reproduces the study's stored speed and \
         balance bit for bit on {same} of them",
        robots.len(),
    );
    let mut column = vec![format!("{same} of {}", robots.len())];
    let both: Vec<usize> = (0..robots.len())
        .filter(|&i| {
            [candidate, nudged, reference]
                .iter()
                .all(|v| v[i].speed.is_finite())
        })
        .collect();
    let mut rhos = Vec::new();
    for t in Trait::ALL {
        let pick = |v: &[Traits]| -> Vec<f64> { both.iter().map(|&i| v[i].get(t)).collect() };
        let (r, r_nudged) = (
            spearman(&pick(candidate), &pick(reference)),
            spearman(&pick(candidate), &pick(nudged)),
        );
        println!(
            "  {:<8} rho candidate vs reference {r:.3}, vs itself nudged {r_nudged:.3} (over {} robots)",
            t.name(),
            both.len()
        );
        rhos.push((r, r_nudged));
    }
    let errors: Vec<f64> = both
        .iter()
        .filter(|&&i| reference[i].speed > MOVING)
        .map(|&i| (candidate[i].speed - reference[i].speed).abs() / reference[i].speed)
        .collect();
    println!(
        "  median relative speed error {:.1} % over the {} robots faster than {MOVING} cm/s at the reference",
        100.0 * median(&errors),
        errors.len()
    );
    column.push(format!("{:.3} ({:.3})", rhos[0].0, rhos[0].1));
    column.push(format!(
        "{:.1} % ({} robots)",
        100.0 * median(&errors),
        errors.len()
    ));
    let mut h2_cells = Vec::new();
    let pairs = pairs(robots, [candidate, nudged, reference]);
    if pairs.is_empty() {
        println!("  no parent-offspring pair with finite traits under every physics");
    }
    let all: Vec<usize> = (0..pairs.len()).collect();
    for t in Trait::ALL.into_iter().filter(|_| !pairs.is_empty()) {
        let (c, r) = (
            h2(&pairs, candidate, t, &all),
            h2(&pairs, reference, t, &all),
        );
        let (d, lo, hi) = h2_difference(&pairs, candidate, reference, t);
        let (dn, lon, hin) = h2_difference(&pairs, candidate, nudged, t);
        println!(
            "  h² {:<8} candidate {c:.3}, reference {r:.3}: reference - candidate {d:+.3} (95 % {lo:+.3} to \
             {hi:+.3}); nudged - candidate {dn:+.3} ({lon:+.3} to {hin:+.3}); {} pairs",
            t.name(),
            pairs.len()
        );
        h2_cells.push([
            format!("{c:.3} / {r:.3}"),
            format!("{d:+.3} ({lo:+.3} to {hi:+.3})"),
            format!("{dn:+.3} ({lon:+.3} to {hin:+.3})"),
        ]);
    }
    let h2_of = |k: usize| h2_cells.get(k).cloned().unwrap_or_default();
    column.extend(h2_of(0));
    column.push(format!("{:.3}", rhos[1].0));
    column.extend(h2_of(1));
    column
}

fn main() {
    let opts = Options::from_env();
    let threads: usize = opts.get("threads").unwrap_or(2);
    let runs: u64 = opts.get("runs").unwrap_or(u64::MAX);
    let reference_hz: f64 = opts.get("reference-hz").unwrap_or(2000.0);
    let candidate = opts.physics();
    let candidate_settings = opts.settings();
    // The same nudge as the fidelity gate's: a step 0.01 % longer.
    let nudged_settings = Settings {
        timestep: candidate_settings.timestep * 1.0001,
        ..candidate_settings.clone()
    };
    let reference_settings = Settings {
        timestep: 1.0 / reference_hz,
        ..candidate_settings.clone()
    };
    let reference_engine = reference_physics(ReferenceSolve::Forward);
    println!(
        "candidate: 1/{:.0} s, {}",
        1.0 / candidate_settings.timestep,
        describe(&candidate)
    );
    let header = format!(
        "# reference: 1/{reference_hz} s, {}, {} s",
        describe(&reference_engine),
        reference_settings.duration
    );
    println!("{}", &header[2..]);
    let fixture: String = opts
        .get("fixture")
        .unwrap_or_else(|| "first-generation".to_string());
    let mut cache = Cache::open(&fixture, header, opts.get("fresh").unwrap_or(false));
    let mut dump = String::from(
        "encoding\trun\tid\tgeneration\tstored_speed\tcandidate_speed\tnudged_speed\treference_speed\t\
         stored_balance\tcandidate_balance\tnudged_balance\treference_balance\tparents\n",
    );
    let mut columns = Vec::new();
    for encoding in ["tree", "lsystem"] {
        let Some(robots) = individuals(&fixture, encoding, runs) else {
            continue;
        };
        let started = Instant::now();
        let candidate_traits = simulate(&robots, &candidate_settings, &candidate, threads);
        let nudged = simulate(&robots, &nudged_settings, &candidate, threads);
        print!(
            "  ({encoding}: candidate and nudged {:.0} s wall on {threads} threads",
            started.elapsed().as_secs_f64()
        );
        // The fingerprint formats the whole robot, so each key is made once.
        let keys: Vec<String> = robots.iter().map(|r| key(encoding, r)).collect();
        let missing: Vec<usize> = (0..robots.len())
            .filter(|&i| !cache.traits.contains_key(&keys[i]))
            .collect();
        if !missing.is_empty() {
            let started = Instant::now();
            let traits = par_map(missing.len(), threads, |k| {
                traits_of(&robots[missing[k]], &reference_settings, &reference_engine)
            });
            for (&i, t) in missing.iter().zip(traits) {
                cache.traits.insert(keys[i].clone(), t);
            }
            cache.save();
            print!(
                ", reference for {} robots {:.0} s",
                missing.len(),
                started.elapsed().as_secs_f64()
            );
        }
        println!(")");
        let reference: Vec<Traits> = keys.iter().map(|k| cache.traits[k]).collect();
        let runs = Runs {
            candidate: &candidate_traits,
            nudged: &nudged,
            reference: &reference,
        };
        columns.push((encoding, report(encoding, &robots, &runs)));
        common::export_models(
            opts.get("export-models"),
            robots
                .iter()
                .map(|r| (format!("{encoding}/{}/{}", r.run, r.id), &r.phenotype)),
            &candidate_settings,
        );
        for (i, robot) in robots.iter().enumerate() {
            let _ = writeln!(
                dump,
                "{encoding}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}\t{}",
                robot.run,
                robot.id,
                robot.generation,
                robot.stored.speed,
                candidate_traits[i].speed,
                nudged[i].speed,
                reference[i].speed,
                robot.stored.balance,
                candidate_traits[i].balance,
                nudged[i].balance,
                reference[i].balance,
                robot
                    .parents
                    .iter()
                    .map(u64::to_string)
                    .collect::<Vec<_>>()
                    .join(",")
            );
        }
    }
    if let Some(path) = opts.get::<String>("dump") {
        std::fs::write(&path, dump).unwrap_or_else(|e| panic!("{path}: {e}"));
        println!("wrote {path}");
    }
    print_rows(&fixture, &columns);
}

/// The docs' table of `fixture`: one column per encoding.
fn print_rows(fixture: &str, columns: &[(&str, Vec<String>)]) {
    let names: Vec<&str> = columns
        .iter()
        .map(|(e, _)| if *e == "lsystem" { "L-system" } else { *e })
        .collect();
    let mut table = Table::new(
        &format!("| | {} |", names.join(" | ")),
        &format!("|---|{}", "---:|".repeat(columns.len())),
    );
    for (k, label) in ROWS.iter().enumerate() {
        let cells: Vec<String> = columns.iter().map(|(_, c)| c[k].clone()).collect();
        table.row(&[vec![label.to_string()], cells].concat());
    }
    bench_rows::print(
        &format!("docs/study-physics.md, \"Do the results depend on the physics?\" ({fixture})"),
        &[&table],
    );
}
