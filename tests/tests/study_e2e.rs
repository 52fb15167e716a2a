//! `master study --scale smoke` with two local workers: every encoding of the paper study gets a database and
//! the report has a finite first-generation estimate and interval for every trait of every encoding; a study
//! killed with kill -9 and run again gives the databases of an uninterrupted study; the report `master study`
//! writes is the one `analysis report` writes of the same databases.

mod support;

use std::path::{Path, PathBuf};
use std::time::Duration;
use support::db::{contents, evaluated};
use support::{analysis, binary, spawn_master, wait_until};

const ARMS: [&str; 3] = ["tree", "lsystem", "hybrid"];

fn study_args(out: &Path) -> Vec<String> {
    let study = Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments/paper-study.toml");
    [
        "study",
        "--config",
        study.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--scale",
        "smoke",
        "--local-workers",
        "2",
    ]
    .map(String::from)
    .into()
}

fn run_study(out: &Path) {
    // The master reports through the analysis program; the one this test run built.
    let o = std::process::Command::new(binary("master"))
        .args(study_args(out))
        .env("HEREDITY_ANALYSIS", binary("analysis"))
        .output()
        .unwrap();
    assert!(
        o.status.success(),
        "master study failed:\n{}",
        String::from_utf8_lossy(&o.stderr)
    );
}

/// Every file under `dir`, relative to it, sorted.
fn files(dir: &Path) -> Vec<String> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                out.push(p.strip_prefix(dir).unwrap().display().to_string());
            }
        }
    }
    out.sort();
    out
}

fn db(out: &Path, arm: &str) -> PathBuf {
    out.join(format!("{arm}.sqlite"))
}

#[test]
fn a_smoke_study_reports_every_trait_and_resumes_exactly_after_a_kill() {
    let dir = tempfile::tempdir().unwrap();
    let calm = dir.path().join("calm");
    run_study(&calm);
    let first = std::fs::read_to_string(calm.join("report/tables/first_generation.csv")).unwrap();
    let header: Vec<&str> = first.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    for arm in ARMS {
        for t in &sim::TRAITS {
            let row: Vec<&str> = first
                .lines()
                .find(|l| l.starts_with(&format!("{arm},{},", t.name)))
                .unwrap_or_else(|| panic!("no {arm} {} row:\n{first}", t.name))
                .split(',')
                .collect();
            for c in ["h2", "ci_low", "ci_high"] {
                let v = row[col(c)];
                assert!(
                    v.parse::<f64>().is_ok_and(f64::is_finite),
                    "{arm} {}: {c} = {v:?}",
                    t.name
                );
            }
        }
    }
    assert!(calm.join("report/index.html").is_file());

    // `analysis report` of the same databases writes the same files, the gallery's replays included.
    let direct = dir.path().join("direct");
    let profiles: Vec<String> = ARMS
        .iter()
        .map(|a| format!("default={}", db(&calm, a).display()))
        .collect();
    let mut args = vec!["report", "--out", direct.to_str().unwrap()];
    for p in &profiles {
        args.extend(["--profile", p]);
    }
    let o = analysis(&args);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let listed = files(&calm.join("report"));
    assert!(
        listed.iter().any(|f| f.starts_with("replays/")),
        "{listed:?}"
    );
    assert_eq!(listed, files(&direct));
    assert_eq!(
        std::fs::read_to_string(direct.join("tables/first_generation.csv")).unwrap(),
        first
    );

    // Killed in the middle (the second arm has begun), then run again to the end.
    let cut = dir.path().join("cut");
    let args = study_args(&cut);
    let mut m = spawn_master(
        &args.iter().map(String::as_str).collect::<Vec<_>>(),
        &dir.path().join("cut.log"),
    );
    let reached = wait_until(Duration::from_secs(300), || {
        let lsystem = db(&cut, "lsystem");
        lsystem.exists() && evaluated(&lsystem) >= 16
    });
    assert!(reached, "the study never reached its second arm");
    m.kill();
    assert!(
        !cut.join("report").exists(),
        "killed too late: the study had finished"
    );
    run_study(&cut);
    for arm in ARMS {
        assert_eq!(
            contents(&db(&cut, arm)),
            contents(&db(&calm, arm)),
            "arm {arm}: killed and re-run vs uninterrupted"
        );
    }
    assert_eq!(
        std::fs::read_to_string(cut.join("report/tables/first_generation.csv")).unwrap(),
        first,
        "the same databases give the same report"
    );
}
