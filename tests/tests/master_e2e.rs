//! The master with real worker processes on 127.0.0.1: a run to the end, determinism across worker counts and
//! across a kill -9 plus resume (also one between the last result and marking the generation done), a worker killed mid-generation, and configs the master must refuse.

mod support;

use lineage::{ExperimentRow, IndividualRow, Status};
use std::path::{Path, PathBuf};
use std::time::Duration;
use support::db::{contents, encoding_states, evaluated, individuals, read};
use support::{Proc, master, spawn_master, start_worker, wait_until};

const POPULATION: i64 = 8;
const GENERATIONS: i64 = 5;

fn config(dir: &Path, name: &str, extra: &str) -> PathBuf {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(
        &path,
        format!(
            "name = \"e2e\"\nencoding = \"tree\"\nseed = 11\npopulation_size = {POPULATION}\n\
             generations = {GENERATIONS}\ndatabase = \"{}\"\n{extra}\n[sim]\nduration = 2.0\n",
            dir.join("default.sqlite").display()
        ),
    )
    .unwrap();
    path
}

/// An L-system experiment of the same size, with CPPN structural mutations frequent enough that every
/// generation hands out new innovation numbers (so a registry not restored on resume would show).
fn lsystem_config(dir: &Path, name: &str) -> PathBuf {
    let path = dir.join(format!("{name}.toml"));
    std::fs::write(
        &path,
        format!(
            "name = \"e2e-lsystem\"\nencoding = \"lsystem\"\nseed = 12\npopulation_size = {POPULATION}\n\
             generations = {GENERATIONS}\ndatabase = \"{}\"\n[lsystem.cppn]\np_add_node = 0.3\n\
             p_add_link = 0.5\np_perturb_weights = 0.2\n[sim]\nduration = 2.0\n",
            dir.join("default.sqlite").display()
        ),
    )
    .unwrap();
    path
}

/// Integrity of a finished run: full generations, parents from the previous generation, nothing pending.
fn assert_integrity(db: &Path) {
    assert_integrity_of(db, POPULATION, GENERATIONS);
}

/// [`assert_integrity`] of a run of `population` robots and `generations` generations.
fn assert_integrity_of(db: &Path, population: i64, generations: i64) {
    let c = read(db).unwrap();
    let per_gen: Vec<(i64, i64)> = (0..generations)
        .map(|g| {
            let n = c
                .individuals
                .iter()
                .filter(|i| i64::from(i.generation) == g)
                .count();
            (g, n as i64)
        })
        .collect();
    let expected: Vec<(i64, i64)> = (0..generations).map(|g| (g, population)).collect();
    assert_eq!(per_gen, expected, "individuals per generation");
    assert_eq!(c.individuals.len() as i64, population * generations);
    let by_id: std::collections::HashMap<i64, &IndividualRow> =
        c.individuals.iter().map(|i| (i.id, i)).collect();
    for child in &c.individuals {
        match child.parents {
            None => assert_eq!(child.generation, 0, "{} has no parents", child.id),
            Some((a, b)) => {
                assert_ne!(a, b, "{} has one parent twice", child.id);
                for p in [a, b] {
                    let parent = by_id.get(&p).expect("a parent in the database");
                    assert_eq!(parent.generation + 1, child.generation, "{}", child.id);
                    assert_eq!(parent.experiment_id, child.experiment_id, "{}", child.id);
                }
            }
        }
    }
    assert!(
        c.individuals.iter().all(|i| i.status != Status::Pending),
        "individuals never evaluated"
    );
    assert!(c.experiments.iter().all(|e| e.finished));
    assert!(c.generations.iter().all(|g| g.completed));
    let size = sim::TRAITS.iter().position(|t| t.name == "size").unwrap();
    let ok = c
        .individuals
        .iter()
        .filter(|i| i.status == Status::Ok && i.fitness.is_some() && i.traits[size] >= Some(1.0))
        .count() as i64;
    assert!(
        ok > population * generations / 2,
        "most robots evaluate fine, got {ok}"
    );
}

fn run_master(args: &[&str]) {
    let out = master(args);
    assert!(
        out.status.success(),
        "master {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// The arguments of `master run --config CFG --db DB --worker URL...`.
fn run_args(cfg: &str, db: &Path, workers: &[&Proc]) -> Vec<String> {
    let mut args: Vec<String> = ["run", "--config", cfg, "--db"].map(String::from).into();
    args.push(db.to_str().unwrap().to_string());
    for w in workers {
        args.extend(["--worker".to_string(), w.url()]);
    }
    args
}

/// Runs the experiment of `cfg` to the end on `workers` into `db`.
fn run_on(cfg: &str, db: &Path, workers: &[&Proc]) {
    let args = run_args(cfg, db, workers);
    run_master(&args.iter().map(String::as_str).collect::<Vec<_>>());
}

/// Starts the experiment of `cfg`, kills the master (kill -9) once `at_least` results are stored, and checks
/// that the run was really cut short.
fn run_and_kill(cfg: &str, db: &Path, worker: &Proc, at_least: i64) {
    let args = run_args(cfg, db, &[worker]);
    let log = db.with_extension("log");
    let mut m = spawn_master(&args.iter().map(String::as_str).collect::<Vec<_>>(), &log);
    let reached = wait_until(Duration::from_secs(120), || {
        db.exists() && evaluated(db) >= at_least
    });
    assert!(reached, "the master never stored {at_least} results");
    m.kill();
    let done = evaluated(db);
    assert!(
        done < POPULATION * GENERATIONS,
        "killed too late to test resume ({done} done)"
    );
}

/// `master resume --db DB --worker URL`, to completion.
fn resume_on(db: &Path, worker: &Proc) {
    run_master(&[
        "resume",
        "--db",
        db.to_str().unwrap(),
        "--worker",
        &worker.url(),
    ]);
}

#[test]
fn results_do_not_depend_on_worker_count_or_a_kill_and_resume() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), "det", "");
    let cfg = cfg.to_str().unwrap();
    let a = start_worker("127.0.0.1:0", 1);
    let b = start_worker("127.0.0.1:0", 1);

    let one = dir.path().join("one.sqlite");
    run_on(cfg, &one, &[&a]);
    assert_integrity(&one);
    let two = dir.path().join("two.sqlite");
    run_on(cfg, &two, &[&a, &b]);
    assert_integrity(&two);
    let reference = contents(&one);
    assert_eq!(reference.len() as i64, POPULATION * GENERATIONS);
    assert_eq!(contents(&two), reference, "1 worker vs 2 workers");

    // Kill the master once about half the evaluations are stored, then resume on another worker.
    let resumed = dir.path().join("resumed.sqlite");
    run_and_kill(cfg, &resumed, &a, POPULATION * GENERATIONS / 2);
    resume_on(&resumed, &b);
    assert_integrity(&resumed);
    assert_eq!(
        contents(&resumed),
        reference,
        "uninterrupted vs killed and resumed"
    );

    // Running a finished experiment again changes nothing.
    run_on(cfg, &one, &[&a]);
    assert_eq!(contents(&one), reference);

    // A master stopped after storing a generation's last result but before marking it done: the resumed
    // run marks it and finishes, with nothing re-evaluated.
    let unmarked = dir.path().join("unmarked.sqlite");
    std::fs::copy(&one, &unmarked).unwrap();
    support::db::block_on(lineage::testing::execute(
        &unmarked,
        &format!(
            "UPDATE generations SET completed_at = NULL WHERE generation = {};
             UPDATE experiments SET finished_at = NULL",
            GENERATIONS - 1
        ),
    ))
    .unwrap();
    resume_on(&unmarked, &b);
    assert_integrity(&unmarked);
    assert_eq!(
        contents(&unmarked),
        reference,
        "resumed after the last result"
    );
}

#[test]
fn an_environment_reaches_the_workers_and_its_results_do_not_depend_on_worker_count() {
    let dir = tempfile::tempdir().unwrap();
    let flat = config(dir.path(), "flat", "");
    let slope = config(
        dir.path(),
        "slope",
        "[sim.environment]\nkind = \"slope\"\nangle = 20.0\ndirection = 45.0\nfriction = 0.5\n",
    );
    let a = start_worker("127.0.0.1:0", 1);
    let b = start_worker("127.0.0.1:0", 1);
    let on_flat = dir.path().join("flat.sqlite");
    run_on(flat.to_str().unwrap(), &on_flat, &[&a, &b]);
    let one = dir.path().join("slope-one.sqlite");
    run_on(slope.to_str().unwrap(), &one, &[&a]);
    let two = dir.path().join("slope-two.sqlite");
    run_on(slope.to_str().unwrap(), &two, &[&a, &b]);
    assert_integrity(&two);
    let reference = contents(&one);
    assert_eq!(
        contents(&two),
        reference,
        "1 worker vs 2 workers on a slope"
    );
    assert_ne!(
        reference,
        contents(&on_flat),
        "the slope changed nothing: it never reached the workers"
    );
}

/// Two environments of a list, the fitness the lower of the two, in a population large enough for the
/// report's genetic correlations between them to have intervals.
const TWO_ENVIRONMENTS: &str = "environment_fitness = \"min\"\n\
    [[environments]]\nname = \"flat\"\n\
    [[environments]]\nname = \"hill\"\nkind = \"slope\"\nangle = 10.0\n";
const GXE_POPULATION: i64 = 30;
const GXE_GENERATIONS: i64 = 3;

#[test]
fn a_run_in_two_environments_on_two_local_workers_killed_and_resumed_is_the_one_worker_run() {
    let dir = tempfile::tempdir().unwrap();
    let sized = std::fs::read_to_string(config(dir.path(), "two", TWO_ENVIRONMENTS))
        .unwrap()
        .replace(
            &format!("population_size = {POPULATION}\ngenerations = {GENERATIONS}"),
            &format!("population_size = {GXE_POPULATION}\ngenerations = {GXE_GENERATIONS}"),
        );
    let cfg = dir.path().join("two.toml");
    std::fs::write(&cfg, sized).unwrap();
    let cfg = cfg.to_str().unwrap();
    let total = GXE_POPULATION * GXE_GENERATIONS;
    let a = start_worker("127.0.0.1:0", 1);
    let one = dir.path().join("one.sqlite");
    run_on(cfg, &one, &[&a]);
    assert_integrity_of(&one, GXE_POPULATION, GXE_GENERATIONS);
    let reference = contents(&one);

    let resumed = dir.path().join("resumed.sqlite");
    let local = |command: &str| {
        let mut args = vec![command];
        if command == "run" {
            args.extend(["--config", cfg]);
        }
        args.extend(["--db", resumed.to_str().unwrap(), "--local-workers", "2"]);
        args.into_iter().map(String::from).collect::<Vec<_>>()
    };
    let args = local("run");
    let mut m = spawn_master(
        &args.iter().map(String::as_str).collect::<Vec<_>>(),
        &dir.path().join("resumed.log"),
    );
    assert!(wait_until(Duration::from_secs(120), || {
        resumed.exists() && evaluated(&resumed) >= total / 2
    }));
    m.kill();
    assert!(evaluated(&resumed) < total, "killed too late");
    run_master(
        &local("resume")
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert_integrity_of(&resumed, GXE_POPULATION, GXE_GENERATIONS);
    assert_eq!(
        contents(&resumed),
        reference,
        "one worker vs two, killed and resumed"
    );

    // Every evaluated individual has a result in each environment; its fitness is the lower speed, its
    // speed the mean, and the body's traits are the same in both.
    let c = read(&one).unwrap();
    let speed = sim::TRAITS.iter().position(|t| t.name == "speed").unwrap();
    let size = sim::TRAITS.iter().position(|t| t.name == "size").unwrap();
    let mut differ = 0;
    for i in c.individuals.iter().filter(|i| i.status == Status::Ok) {
        let e: Vec<_> = c
            .environment_results
            .iter()
            .filter(|r| r.individual_id == i.id)
            .collect();
        assert_eq!(
            e.iter().map(|r| r.name.as_str()).collect::<Vec<_>>(),
            ["flat", "hill"]
        );
        let (flat, hill) = (e[0].traits[speed].unwrap(), e[1].traits[speed].unwrap());
        assert_eq!(i.fitness, Some(flat.min(hill)), "{}", i.id);
        assert_eq!(i.traits[speed], Some((flat + hill) / 2.0), "{}", i.id);
        assert_eq!(e[0].traits[size], i.traits[size]);
        assert_eq!(e[1].traits[size], i.traits[size]);
        differ += usize::from(flat != hill);
    }
    assert!(differ > 0, "the slope changes how far robots go");

    // The report has the genotype-by-environment section, with a finite r_G and interval for a trait the
    // slope changes (over every generation: the first alone has too few families).
    let dataset = support::db::block_on(analysis::db::load_all(&[&one])).unwrap();
    let out = dir.path().join("report");
    let options = analysis::report::ReportOptions {
        gallery: None,
        bodies: None,
        trajectories: None,
        replays: false,
        ..Default::default()
    };
    analysis::report::write_report(&dataset, &out, &options).unwrap();
    let md = std::fs::read_to_string(out.join("report.md")).unwrap();
    assert!(md.contains("## Genotype by environment"), "no G×E section");
    let csv =
        std::fs::read_to_string(out.join("tables/cross_environment_correlations_all.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let finite = |line: &str| {
        let cells: Vec<&str> = line.split(',').collect();
        ["r_g", "ci_low", "ci_high"]
            .iter()
            .all(|c| cells[column(c)].parse::<f64>().is_ok_and(f64::is_finite))
    };
    assert!(
        csv.lines().skip(1).any(finite),
        "no finite r_G with an interval:\n{csv}"
    );
    assert!(out.join("figures/reaction_norms_speed.png").exists());
    // Each environment's own heritability over the whole pedigree and from each generation to the next.
    let animal =
        std::fs::read_to_string(out.join("tables/heritability_by_environment_animal.csv")).unwrap();
    assert_eq!(
        animal.lines().next().unwrap(),
        "encoding,trait,generations,records,flat,hill"
    );
    assert!(
        out.join("figures/heritability_by_environment_speed.png")
            .exists()
    );
    // The estimators' commands read one environment's traits with --environment: the h² the report's
    // table of that environment is made from.
    let h2_of = |args: &[&str]| {
        let mut all = vec![
            "heritability",
            "--db",
            one.to_str().unwrap(),
            "--trait",
            "speed",
        ];
        all.extend(args);
        let o = support::analysis(&all);
        (o.status.success(), o)
    };
    let (ok, o) = h2_of(&["--method", "midparent", "--environment", "hill", "--json"]);
    assert!(ok, "{}", String::from_utf8_lossy(&o.stderr));
    let json: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let on_hill = json["rows"][0]["h2"].as_f64().unwrap();
    let rows = analysis::study::first_generation::heritability_rows(
        &dataset.in_environment("hill"),
        &[analysis::Trait::SPEED],
        1,
        &analysis::stats::bootstrap::BootstrapConfig::default(),
    );
    let analysis::stats::heritability::Heritability::Defined(expected) = &rows[0].value else {
        panic!("no h² on the hill: {:?}", rows[0].value);
    };
    assert_eq!(on_hill, expected.h2());
    for (args, expected) in [
        (
            &["--method", "midparent", "--environment", "crater"][..],
            "theirs are flat, hill",
        ),
        (
            &["--method", "realised", "--environment", "hill"][..],
            "--environment does not apply",
        ),
    ] {
        let (ok, o) = h2_of(args);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!ok && o.status.code() != Some(101), "{args:?}: {err}");
        assert!(err.contains(expected), "{args:?}: {err}");
    }
    // Beside Falconer's r_G of the first generation, the bivariate animal model's over the whole pedigree,
    // and the reading weighs both.
    let first =
        std::fs::read_to_string(out.join("tables/cross_environment_correlations.csv")).unwrap();
    let header = first.lines().next().unwrap();
    assert!(
        header.split(',').any(|h| h == "animal_r_g"),
        "no animal model in {header}"
    );
    assert!(
        md.contains("either estimator")
            || md.contains("by both estimators")
            || md.contains("alone between"),
        "the reading does not weigh the animal model"
    );

    // The export has the results in each environment, one row per individual and environment, as stored.
    let (table, by_ground) = (dir.path().join("all.csv"), dir.path().join("grounds.csv"));
    let exported = support::analysis(&[
        "export",
        "--db",
        one.to_str().unwrap(),
        "--out",
        table.to_str().unwrap(),
        "--environments",
        by_ground.to_str().unwrap(),
    ]);
    assert!(exported.status.success(), "{exported:?}");
    let text = std::fs::read_to_string(&by_ground).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    let column = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), c.environment_results.len());
    for r in &c.environment_results {
        let row = rows
            .iter()
            .find(|row| {
                row[column("id")] == r.individual_id.to_string()
                    && row[column("environment")] == r.environment.to_string()
            })
            .unwrap_or_else(|| panic!("no row of individual {} in {}", r.individual_id, r.name));
        assert_eq!(row[column("name")], r.name);
        assert_eq!(row[column("speed")].parse::<f64>().ok(), r.traits[speed]);
    }
    // Without --environments the export says that there is more to write.
    let plain = support::analysis(&[
        "export",
        "--db",
        one.to_str().unwrap(),
        "--out",
        table.to_str().unwrap(),
    ]);
    assert!(
        String::from_utf8_lossy(&plain.stderr).contains("--environments FILE writes them"),
        "{plain:?}"
    );
}

#[test]
fn an_lsystem_run_resumes_exactly_with_its_innovation_registry() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = lsystem_config(dir.path(), "lsys");
    let cfg = cfg.to_str().unwrap();
    let a = start_worker("127.0.0.1:0", 1);

    let one = dir.path().join("one.sqlite");
    run_on(cfg, &one, &[&a]);
    assert_integrity(&one);
    let reference = contents(&one);
    let states = encoding_states(&one);
    assert_eq!(states.len() as i64, GENERATIONS);
    // The registry is saved with every generation and hands out new numbers as the run goes on.
    let counters: Vec<String> = states
        .iter()
        .map(|(_, s)| {
            let s = s
                .as_deref()
                .expect("an L-system generation stores its registry");
            let v: serde_json::Value = serde_json::from_str(s).unwrap();
            v["next_innovation"].to_string()
        })
        .collect();
    assert_ne!(counters.first(), counters.last(), "{counters:?}");

    // Kill after generation 1 is complete, so that at least two generations are bred after the resume.
    let resumed = dir.path().join("resumed.sqlite");
    run_and_kill(cfg, &resumed, &a, 2 * POPULATION);
    let bred = read(&resumed).unwrap().generations.len() as i64;
    assert!(
        bred < GENERATIONS,
        "killed too late to test resume ({bred} generations bred)"
    );
    resume_on(&resumed, &a);
    assert_integrity(&resumed);
    assert_eq!(
        contents(&resumed),
        reference,
        "uninterrupted vs killed and resumed"
    );
    assert_eq!(encoding_states(&resumed), states);
}

#[test]
fn a_worker_killed_mid_generation_loses_nothing_and_a_restarted_one_rejoins() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), "faults", "");
    let cfg = cfg.to_str().unwrap();
    let steady = start_worker("127.0.0.1:0", 1);
    let mut victim = start_worker("127.0.0.1:0", 1);
    let victim_addr = victim.addr.clone().unwrap();

    let db = dir.path().join("faults.sqlite");
    let log = dir.path().join("faults.log");
    let mut m = spawn_master(
        &[
            "run",
            "--config",
            cfg,
            "--db",
            db.to_str().unwrap(),
            "--worker",
            &steady.url(),
            "--worker",
            &victim.url(),
        ],
        &log,
    );
    // Kill the victim in the middle of generation 1.
    assert!(wait_until(Duration::from_secs(120), || {
        db.exists() && evaluated(&db) > POPULATION
    }));
    victim.kill();
    let at_kill = evaluated(&db);
    assert!(
        at_kill < POPULATION * GENERATIONS,
        "the run ended before the kill"
    );
    let taken_out = wait_until(Duration::from_secs(60), || {
        std::fs::read_to_string(&log).is_ok_and(|l| l.contains("taken out"))
    });
    assert!(taken_out, "the master never noticed the dead worker");
    // Bring a worker back on the same address: the master's probes find it.
    let _back: Proc = start_worker(&victim_addr, 1);
    let rejoined = wait_until(Duration::from_secs(60), || {
        std::fs::read_to_string(&log).is_ok_and(|l| l.contains("back in the pool"))
    });
    let status = m.child.wait().unwrap();
    let log_text = std::fs::read_to_string(&log).unwrap();
    assert!(status.success(), "master failed:\n{log_text}");
    assert!(
        rejoined,
        "restarted worker did not rejoin before the end:\n{log_text}"
    );
    assert_integrity(&db);
    // Every individual evaluated exactly once: one row each, with a result, none failed by the kill.
    let failed = individuals(&db)
        .iter()
        .filter(|i| matches!(i.failure, Some((Some(lineage::FailureCode::GaveUp), _))))
        .count();
    assert_eq!(failed, 0, "evaluations lost to the kill:\n{log_text}");

    // And the results are those of an undisturbed run.
    let calm = dir.path().join("calm.sqlite");
    run_master(&[
        "run",
        "--config",
        cfg,
        "--db",
        calm.to_str().unwrap(),
        "--worker",
        &steady.url(),
    ]);
    assert_eq!(contents(&db), contents(&calm));
}

/// Runs `master run` on `cfg` and `db` with one worker, expecting it to refuse; returns what it said.
fn refused(cfg: &Path, db: &Path, worker: &str) -> String {
    let out = master(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
        "--worker",
        worker,
    ]);
    assert!(!out.status.success(), "master accepted {}", cfg.display());
    String::from_utf8_lossy(&out.stderr).into_owned()
}

#[test]
fn bad_configs_stop_the_master_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let w = start_worker("127.0.0.1:0", 1);
    let cases: [(&str, &str, &str); 4] = [
        ("unknown-key", "colour = \"red\"", "colour"),
        ("wrong-type", "runs = \"two\"", "runs"),
        ("tournament", "tournament_size = 50", "tournament_size"),
        ("population", "", "population_size"),
    ];
    for (name, extra, key) in cases {
        let path = config(dir.path(), name, extra);
        if name == "population" {
            let text = std::fs::read_to_string(&path).unwrap();
            std::fs::write(
                &path,
                text.replace(
                    &format!("population_size = {POPULATION}"),
                    "population_size = 0",
                ),
            )
            .unwrap();
        }
        let db = dir.path().join(format!("{name}.sqlite"));
        let err = refused(&path, &db, &w.url());
        assert!(
            err.contains(key),
            "{name}: the error does not name {key}:\n{err}"
        );
        assert!(!db.exists(), "{name}: a database was written");
    }

    // An unreachable worker.
    let path = config(dir.path(), "unreachable", "");
    let db = dir.path().join("unreachable.sqlite");
    let err = refused(&path, &db, "http://127.0.0.1:9");
    assert!(
        err.contains("127.0.0.1:9") && err.contains("unreachable"),
        "{err}"
    );
    assert!(!db.exists());

    // A database that holds another experiment is left untouched.
    let db = dir.path().join("theirs.sqlite");
    let theirs = config(dir.path(), "theirs", "");
    let text = std::fs::read_to_string(&theirs)
        .unwrap()
        .replace("seed = 11", "seed = 12")
        .replace("generations = 5", "generations = 1");
    std::fs::write(&theirs, text).unwrap();
    run_on(theirs.to_str().unwrap(), &db, &[&w]);
    let before = contents(&db);
    let ours = config(dir.path(), "ours", "");
    let err = refused(&ours, &db, &w.url());
    assert!(err.contains("another experiment"), "{err}");
    assert_eq!(contents(&db), before);
}

/// Processes whose parent is `pid`, from /proc.
fn children_of(pid: u32) -> Vec<u32> {
    let mut out = Vec::new();
    for entry in std::fs::read_dir("/proc").unwrap().flatten() {
        let Ok(child) = entry.file_name().to_string_lossy().parse::<u32>() else {
            continue;
        };
        let Ok(stat) = std::fs::read_to_string(format!("/proc/{child}/stat")) else {
            continue;
        };
        // "pid (comm) state ppid ...": comm may hold spaces, so split after the last ')'.
        let ppid = stat
            .rsplit_once(')')
            .and_then(|(_, rest)| rest.split_whitespace().nth(1))
            .and_then(|p| p.parse::<u32>().ok());
        if ppid == Some(pid) {
            out.push(child);
        }
    }
    out
}

fn alive(pid: u32) -> bool {
    std::fs::read_to_string(format!("/proc/{pid}/stat")).is_ok_and(|s| {
        !s.rsplit_once(')')
            .is_some_and(|(_, r)| r.trim_start().starts_with('Z'))
    })
}

#[test]
fn local_workers_run_an_experiment_and_die_with_a_killed_master() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), "local", "");
    let db = dir.path().join("local.sqlite");
    let log = dir.path().join("local.log");
    // No --worker: the master starts its own worker processes on loopback.
    let mut m = spawn_master(
        &[
            "run",
            "--config",
            cfg.to_str().unwrap(),
            "--db",
            db.to_str().unwrap(),
            "--local-workers",
            "2",
        ],
        &log,
    );
    assert!(wait_until(Duration::from_secs(120), || {
        db.exists() && evaluated(&db) > 0
    }));
    let workers = children_of(m.pid());
    assert_eq!(workers.len(), 2, "expected two local worker processes");
    m.kill();
    let gone = wait_until(Duration::from_secs(30), || {
        !workers.iter().any(|w| alive(*w))
    });
    assert!(gone, "local workers outlived their master");
    // The stopped run resumes on fresh local workers and ends complete, although the master's environment
    // holds a remote worker's settings: a metrics port already taken (two local workers inheriting it
    // could not both bind it), TLS files and a token file that do not exist.
    let taken = std::net::TcpListener::bind("127.0.0.1:0").unwrap();
    let out = std::process::Command::new(support::binary("master"))
        .args([
            "resume",
            "--db",
            db.to_str().unwrap(),
            "--local-workers",
            "2",
        ])
        .env("WORKER_METRICS", taken.local_addr().unwrap().to_string())
        .env("WORKER_TLS_CERT", dir.path().join("missing.pem"))
        .env("WORKER_TLS_KEY", dir.path().join("missing.key"))
        .env("WORKER_TOKEN_FILE", dir.path().join("missing.token"))
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "resume on local workers failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_integrity(&db);
}

#[test]
fn several_runs_share_one_database_each_with_its_own_seed() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), "runs", "");
    let w = start_worker("127.0.0.1:0", 1);
    let db = dir.path().join("runs.sqlite");
    run_master(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--db",
        db.to_str().unwrap(),
        "--runs",
        "2",
        "--worker",
        &w.url(),
    ]);
    let c = read(&db).unwrap();
    let seeds: Vec<(u32, u64, bool)> = c
        .experiments
        .iter()
        .map(|e| (e.run, e.seed, e.finished))
        .collect();
    assert_eq!(seeds.len(), 2);
    assert_eq!(seeds[0].1, 11, "run 0 keeps the config's seed");
    assert_ne!(seeds[0].1, seeds[1].1, "each run has its own seed");
    assert!(seeds.iter().all(|s| s.2), "both runs finished");
    let in_run = |e: &ExperimentRow| {
        c.individuals
            .iter()
            .filter(|i| i.experiment_id == e.id)
            .collect::<Vec<_>>()
    };
    assert_eq!(
        in_run(&c.experiments[0]).len() as i64,
        POPULATION * GENERATIONS
    );
    assert_eq!(c.individuals.len() as i64, 2 * POPULATION * GENERATIONS);
    // The two runs evolved different robots.
    let first = |e: &ExperimentRow| -> Vec<Vec<u8>> {
        in_run(e)
            .into_iter()
            .filter(|i| i.generation == 0)
            .map(|i| i.genotype.clone())
            .collect()
    };
    let (a, b) = (first(&c.experiments[0]), first(&c.experiments[1]));
    let shared = a.iter().filter(|g| b.contains(g)).count() as i64;
    assert!(
        shared < POPULATION,
        "runs share {shared} of their first generation"
    );
}

#[test]
fn a_database_written_before_the_lineage_crate_is_continued_by_its_config() {
    // The schema-1 fixture (analysis/tests/data/schema1) was written by the master at commit 026d36a.
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("../analysis/tests/data/schema1");
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("tree.sqlite");
    std::fs::copy(fixture.join("tree.sqlite"), &db).unwrap();
    let before = contents(&db);
    let w = start_worker("127.0.0.1:0", 1);
    let cfg = fixture.join("tree.toml");
    // Its config still matches what it stored, so the master takes the database as its own: every run is
    // complete, nothing is evaluated again, and the individuals are exactly what the old build wrote.
    run_on(cfg.to_str().unwrap(), &db, &[&w]);
    assert_eq!(contents(&db), before);
    let c = read(&db).unwrap();
    assert_eq!(c.experiments.len(), 2);
    assert!(
        c.experiments
            .iter()
            .all(|e| e.finished && e.fitness == "speed")
    );
}

/// The `wall_seconds` of each generation of `db`, in order.
fn generation_walls(db: &Path) -> Vec<f64> {
    read(db)
        .unwrap()
        .generations
        .iter()
        .map(|g| g.wall_seconds.unwrap_or(f64::NAN))
        .collect()
}

/// How many times `what` occurs in `text`.
fn count(text: &str, what: &str) -> usize {
    text.matches(what).count()
}

#[test]
fn a_stopped_worker_costs_seconds_not_the_deadline_and_rejoins_when_continued() {
    use heredity_tests::WorkerProcess;
    use std::time::Instant;
    const POP: i64 = 12;
    const GENS: i64 = 6;
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // The shipped deadline, spelled out: five minutes for any one attempt.
    let cfg = d.join("hung.toml");
    std::fs::write(
        &cfg,
        format!(
            "name = \"e2e-hung\"\nencoding = \"tree\"\nseed = 13\npopulation_size = {POP}\n\
             generations = {GENS}\ndatabase = \"{}\"\n[sim]\nduration = 10.0\n[dispatch]\ndeadline = 300.0\n",
            d.join("default.sqlite").display()
        ),
    )
    .unwrap();
    let cfg = cfg.to_str().unwrap();
    let a = WorkerProcess::start(&["--concurrency", "1"]);
    let b = WorkerProcess::start(&["--concurrency", "1"]);
    let args = |db: &Path| -> Vec<String> {
        [
            "run",
            "--config",
            cfg,
            "--db",
            db.to_str().unwrap(),
            "--worker",
            &a.url(),
            "--worker",
            &b.url(),
        ]
        .map(String::from)
        .into()
    };

    // Undisturbed, on the same two workers: the reference database and time. On this loaded machine no
    // worker may be taken for a hung one.
    let calm = d.join("calm.sqlite");
    let calm_log = d.join("calm.log");
    let t = Instant::now();
    let calm_args = args(&calm);
    let mut m = spawn_master(
        &calm_args.iter().map(String::as_str).collect::<Vec<_>>(),
        &calm_log,
    );
    assert!(m.child.wait().unwrap().success());
    let calm_s = t.elapsed().as_secs_f64();
    let calm_text = std::fs::read_to_string(&calm_log).unwrap();
    assert!(
        !calm_text.contains("set aside"),
        "a healthy worker was set aside:\n{calm_text}"
    );
    assert_integrity_of(&calm, POP, GENS);

    // The same run, with B stopped (SIGSTOP: its connection stays open) in the middle of an evaluation
    // of generation 1, and continued once the run has gone a generation further without it.
    let hung = d.join("hung.sqlite");
    let log = d.join("hung.log");
    let t = Instant::now();
    let hung_args = args(&hung);
    let mut m = spawn_master(
        &hung_args.iter().map(String::as_str).collect::<Vec<_>>(),
        &log,
    );
    assert!(wait_until(Duration::from_secs(120), || {
        hung.exists() && evaluated(&hung) > POP
    }));
    let simulating = count(&b.log(), "simulating");
    assert!(
        wait_until(Duration::from_secs(60), || count(&b.log(), "simulating")
            > simulating),
        "B got no work in generation 1"
    );
    b.pause().unwrap();
    let stopped = Instant::now();
    let at_stop = evaluated(&hung);
    let master_log = || std::fs::read_to_string(&log).unwrap_or_default();
    assert!(
        wait_until(Duration::from_secs(60), || master_log()
            .contains("set aside")),
        "the master never noticed the stopped worker:\n{}",
        master_log()
    );
    let noticed = stopped.elapsed().as_secs_f64();
    // The generation B's evaluation belongs to ends, and the next one goes on, without B: with the
    // deadline as the only bound they would wait five minutes for it.
    assert!(
        wait_until(Duration::from_secs(120), || evaluated(&hung)
            >= at_stop + POP),
        "no progress without the stopped worker:\n{}",
        master_log()
    );
    assert!(
        evaluated(&hung) < POP * GENS,
        "the run ended before B was continued"
    );
    let b_log_at_resume = b.log().len();
    b.resume().unwrap();
    let stopped_s = stopped.elapsed().as_secs_f64();
    let status = m.child.wait().unwrap();
    let hung_s = t.elapsed().as_secs_f64();
    let text = master_log();
    assert!(status.success(), "master failed:\n{text}");
    assert!(
        text.contains("answers again: back in the pool"),
        "B never rejoined:\n{text}"
    );
    assert!(
        b.log()[b_log_at_resume..].contains("evaluated"),
        "B did no work after SIGCONT:\n{text}"
    );
    assert_integrity_of(&hung, POP, GENS);
    assert_eq!(
        contents(&hung),
        contents(&calm),
        "a stopped worker changed the results"
    );
    for line in text
        .lines()
        .filter(|l| l.contains("set aside") || l.contains("answers again"))
    {
        println!("{line}");
    }
    let (calm_walls, hung_walls) = (generation_walls(&calm), generation_walls(&hung));
    println!(
        "undisturbed {calm_s:.1} s; B stopped for {stopped_s:.1} s: {hung_s:.1} s; set aside {noticed:.1} s \
         after SIGSTOP\ngeneration wall times undisturbed {calm_walls:.2?}\n                          with B stopped {hung_walls:.2?}"
    );
    // While B is stopped A works alone, so the run may take up to the stop's length longer, and a few
    // seconds for noticing and redoing what B held; generous for a loaded machine.
    assert!(
        hung_s < calm_s + stopped_s + 60.0,
        "{hung_s:.1} s against {calm_s:.1} s undisturbed and {stopped_s:.1} s stopped"
    );
    assert!(noticed < 30.0, "set aside {noticed:.1} s after SIGSTOP");
}
