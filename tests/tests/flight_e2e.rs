//! Every run in flight at once gives the databases of the same runs run one after another
//! (`--concurrent-runs 1`): a study of three arms (tree, L-system with its innovation registry, hybrid) of
//! three runs each on 1, 2 and 4 local workers, and killed with kill -9 at three points mid-flight and run
//! again; the runs of one experiment (`master run --runs 4`) likewise, killed and continued with
//! `master resume`. The databases are compared row for row, ids, parents, genotypes and traits as bits, the
//! runs' rows and each generation's row (its rowid and encoding state) included. `--concurrent-runs 0` and
//! arms that would share a database stop the master before anything is written.

mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::sync::OnceLock;
use std::time::Duration;
use support::db::{contents, evaluated, read};
use support::{binary, master, spawn_master, wait_until};

const ARMS: [&str; 3] = ["tree", "lsystem", "hybrid"];
const RUNS: usize = 3;
const POPULATION: usize = 6;
const GENERATIONS: usize = 3;

/// A small arm config of `encoding` (its database is set by the study).
fn arm_config(encoding: &str) -> String {
    format!(
        "name = \"flight-{encoding}\"\nencoding = \"{encoding}\"\nseed = 41\npopulation_size = {POPULATION}\n\
         generations = {GENERATIONS}\ndatabase = \"unused.sqlite\"\n[sim]\nduration = 0.5\n"
    )
}

/// The study file in `dir`: the three arms, three runs each.
fn study_file(dir: &Path) -> PathBuf {
    let mut study = format!("name = \"flight\"\nruns = {RUNS}\n");
    for arm in ARMS {
        std::fs::write(dir.join(format!("{arm}.toml")), arm_config(arm)).unwrap();
        study.push_str(&format!(
            "[[arm]]\nname = \"{arm}\"\nconfig = \"{arm}.toml\"\n"
        ));
    }
    let path = dir.join("study.toml");
    std::fs::write(&path, study).unwrap();
    path
}

/// `master study` of `study` into `out` at the paper scale (the configs as written) on `workers` local
/// workers, with `extra` arguments.
fn study_args(study: &Path, out: &Path, workers: usize, extra: &[&str]) -> Vec<String> {
    let mut args: Vec<String> = [
        "study",
        "--config",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--scale",
        "paper",
        "--local-workers",
        &workers.to_string(),
    ]
    .map(String::from)
    .into();
    args.extend(extra.iter().map(|s| s.to_string()));
    args
}

/// Runs the master with `args`, its report program a no-op: these tests are about the databases.
fn run_master(args: &[String]) -> Output {
    Command::new(binary("master"))
        .args(args)
        .env("HEREDITY_ANALYSIS", "true")
        .env("RUST_LOG", "info")
        .stdin(Stdio::null())
        .output()
        .unwrap()
}

fn ok(out: &Output, what: &str) {
    assert!(
        out.status.success(),
        "{what} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Everything a database holds that a run defines: every individual and evaluation (ids, parents,
/// genotypes, traits as bits), every run's row (id, run, seed, finished) and every generation's row (its
/// rowid, encoding state, evaluated or not).
fn everything(db: &Path) -> Vec<String> {
    let c = read(db).unwrap();
    let mut rows = contents(db);
    rows.extend(c.experiments.iter().map(|e| {
        format!(
            "experiment {} {} {} {} {} {} {}",
            e.id, e.name, e.run, e.seed, e.runs, e.finished, e.config_json
        )
    }));
    rows.extend(c.generations.iter().map(|g| {
        format!(
            "generation {} {} {:?} {}",
            g.experiment_id, g.generation, g.encoding_state, g.completed
        )
    }));
    let rowids = lineage::testing::query(
        db,
        "SELECT rowid, experiment_id, generation FROM generations ORDER BY rowid",
    );
    let rowids = support::db::block_on(rowids).unwrap();
    rows.extend(rowids.iter().map(|r| format!("generation row {r:?}")));
    rows
}

fn arm_db(out: &Path, arm: &str) -> PathBuf {
    out.join(format!("{arm}.sqlite"))
}

/// The study run one after another on one worker, each arm's database as [`everything`].
struct Reference {
    _dir: tempfile::TempDir,
    study: PathBuf,
    arms: Vec<Vec<String>>,
}

fn reference() -> &'static Reference {
    static REFERENCE: OnceLock<Reference> = OnceLock::new();
    REFERENCE.get_or_init(|| {
        let dir = tempfile::tempdir().unwrap();
        let study = study_file(dir.path());
        let out = dir.path().join("one-after-another");
        let o = run_master(&study_args(&study, &out, 1, &["--concurrent-runs", "1"]));
        ok(&o, "the study one run after another");
        let arms: Vec<Vec<String>> = ARMS
            .iter()
            .map(|a| {
                let db = arm_db(&out, a);
                let c = read(&db).unwrap();
                assert_eq!(c.individuals.len(), RUNS * POPULATION * GENERATIONS, "{a}");
                assert!(c.experiments.iter().all(|e| e.finished), "{a}");
                everything(&db)
            })
            .collect();
        Reference {
            _dir: dir,
            study,
            arms,
        }
    })
}

fn assert_same_as_reference(out: &Path, what: &str) {
    let reference = reference();
    for (arm, expected) in ARMS.iter().zip(&reference.arms) {
        let got = everything(&arm_db(out, arm));
        assert_eq!(got.len(), expected.len(), "{what}, arm {arm}");
        for (g, e) in got.iter().zip(expected) {
            assert_eq!(g, e, "{what}, arm {arm}");
        }
    }
}

#[test]
fn every_run_in_flight_gives_the_databases_of_the_runs_one_after_another() {
    let reference = reference();
    let dir = tempfile::tempdir().unwrap();
    for workers in [1, 2, 4] {
        let out = dir.path().join(format!("in-flight-{workers}"));
        let o = run_master(&study_args(&reference.study, &out, workers, &[]));
        ok(&o, &format!("the study in flight on {workers} workers"));
        let log = String::from_utf8_lossy(&o.stderr);
        assert!(log.contains("concurrent_runs=all"), "{log}");
        assert_same_as_reference(&out, &format!("every run in flight on {workers} workers"));
    }
    // A cap between one and all.
    let out = dir.path().join("four-in-flight");
    let o = run_master(&study_args(
        &reference.study,
        &out,
        2,
        &["--concurrent-runs", "4"],
    ));
    ok(&o, "the study four runs at a time");
    assert_same_as_reference(&out, "four runs in flight on 2 workers");
}

/// Evaluated individuals over every arm's database of `out`.
fn evaluated_in(out: &Path) -> i64 {
    ARMS.iter()
        .map(|a| arm_db(out, a))
        .filter(|p| p.exists())
        .map(|p| evaluated(&p))
        .sum()
}

#[test]
fn a_study_killed_mid_flight_and_run_again_gives_the_databases_of_the_runs_one_after_another() {
    let reference = reference();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("killed");
    let args = study_args(&reference.study, &out, 2, &[]);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let total = (ARMS.len() * RUNS * POPULATION * GENERATIONS) as i64;
    let mut interrupted = 0;
    // Three kills: early in the first generations, mid-study, near the end.
    for (k, at) in [total / 8, total / 2, total * 7 / 8]
        .into_iter()
        .enumerate()
    {
        let mut m = spawn_master(&args, &dir.path().join(format!("killed-{k}.log")));
        let reached = wait_until(Duration::from_secs(300), || {
            evaluated_in(&out) >= at || m.child.try_wait().unwrap().is_some()
        });
        assert!(
            reached,
            "kill {k}: the master neither stored {at} results nor ended"
        );
        if m.child.try_wait().unwrap().is_none() {
            interrupted += 1;
        }
        m.kill();
    }
    assert!(
        interrupted >= 2,
        "only {interrupted} of 3 kills found the study running"
    );
    let partly: Vec<(u32, bool)> = read(&arm_db(&out, "tree"))
        .unwrap()
        .experiments
        .iter()
        .map(|e| (e.run, e.finished))
        .collect();
    assert_eq!(
        partly.len(),
        RUNS,
        "every run's row is written up front: {partly:?}"
    );
    let o = run_master(&study_args(&reference.study, &out, 2, &[]));
    ok(&o, "the killed study run again");
    assert_same_as_reference(&out, "killed three times and run again");
}

/// A config of four runs in `dir`, its database beside it.
fn runs_config(dir: &Path) -> (PathBuf, PathBuf) {
    let db = dir.join("runs.sqlite");
    let cfg = dir.join("runs.toml");
    let text = arm_config("lsystem").replace(
        "database = \"unused.sqlite\"",
        &format!("runs = 4\ndatabase = \"{}\"", db.display()),
    );
    std::fs::write(&cfg, text).unwrap();
    (cfg, db)
}

#[test]
fn the_runs_of_one_experiment_in_flight_killed_and_resumed_are_those_run_one_after_another() {
    let dir = tempfile::tempdir().unwrap();
    let one = tempfile::tempdir_in(dir.path()).unwrap();
    let (cfg, db) = runs_config(one.path());
    let cfg = cfg.to_str().unwrap();
    let o = run_master(
        &[
            "run",
            "--config",
            cfg,
            "--local-workers",
            "1",
            "--concurrent-runs",
            "1",
        ]
        .map(String::from),
    );
    ok(&o, "four runs one after another");
    let expected = everything(&db);
    assert_eq!(
        read(&db).unwrap().individuals.len(),
        4 * POPULATION * GENERATIONS
    );

    let all = tempfile::tempdir_in(dir.path()).unwrap();
    let (cfg, db) = runs_config(all.path());
    let args = [
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--local-workers",
        "2",
    ]
    .map(String::from);
    let args_ref: Vec<&str> = args.iter().map(String::as_str).collect();
    let mut m = spawn_master(&args_ref, &dir.path().join("runs-killed.log"));
    let half = (2 * POPULATION * GENERATIONS) as i64;
    let reached = wait_until(Duration::from_secs(300), || {
        (db.exists() && evaluated(&db) >= half) || m.child.try_wait().unwrap().is_some()
    });
    assert!(reached, "the runs neither stored {half} results nor ended");
    m.kill();
    let o = run_master(
        &[
            "resume",
            "--db",
            db.to_str().unwrap(),
            "--local-workers",
            "2",
        ]
        .map(String::from),
    );
    ok(&o, "master resume of the runs in flight");
    assert_eq!(
        everything(&db),
        expected,
        "in flight, killed and resumed vs one after another"
    );
}

#[test]
fn no_run_in_flight_or_arms_sharing_a_database_stop_the_master_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let study = study_file(dir.path());
    let out = dir.path().join("out");
    let zero = ["--concurrent-runs", "0"];
    let o = run_master(&study_args(&study, &out, 1, &zero));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("--concurrent-runs") && err.contains("at least 1"),
        "{err}"
    );
    assert!(!out.exists(), "nothing is written");

    let (cfg, db) = runs_config(dir.path());
    let o = master(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--concurrent-runs",
        "0",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--concurrent-runs"));
    assert!(!db.exists(), "nothing is written");
    // A database to resume, left byte for byte as it was.
    std::fs::write(&db, b"").unwrap();
    let o = master(&[
        "resume",
        "--db",
        db.to_str().unwrap(),
        "--concurrent-runs",
        "0",
    ]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("--concurrent-runs"));
    assert_eq!(std::fs::read(&db).unwrap(), b"");

    // Two arms whose databases would be one file where names ignore case.
    let shared = dir.path().join("shared.toml");
    std::fs::write(
        &shared,
        "name = \"shared\"\nruns = 1\n[[arm]]\nname = \"tree\"\nconfig = \"tree.toml\"\n\
         [[arm]]\nname = \"Tree\"\nconfig = \"tree.toml\"\n",
    )
    .unwrap();
    let o = run_master(&study_args(&shared, &out, 1, &[]));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("share one database") && err.contains("\"Tree\""),
        "{err}"
    );
    assert!(!out.exists(), "nothing is written");
}
