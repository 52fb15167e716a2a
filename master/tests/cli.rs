//! The master command line: help, and errors that stop it before it touches a worker or a database.
//! (Being an integration test, this also makes `cargo test` build `target/<profile>/master`, which the
//! end-to-end tests in `tests/` run.)

use std::process::{Command, Output};

fn master(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_master"))
        .args(args)
        .output()
        .expect("run master")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

#[test]
fn help_lists_the_commands_but_not_the_internal_one() {
    let out = master(&["--help"]);
    assert!(out.status.success());
    let help = String::from_utf8_lossy(&out.stdout);
    assert!(help.contains("run") && help.contains("resume"), "{help}");
    assert!(!help.contains("local-worker"), "{help}");
    let run = String::from_utf8_lossy(&master(&["run", "--help"]).stdout).into_owned();
    for flag in ["--config", "--db", "--worker", "--local-workers", "--runs"] {
        assert!(run.contains(flag), "run --help lacks {flag}:\n{run}");
    }
}

#[test]
fn a_missing_config_or_database_is_named() {
    let dir = tempfile::tempdir().unwrap();
    let missing = dir.path().join("nope.toml");
    let out = master(&["run", "--config", missing.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("nope.toml"), "{}", stderr(&out));
    let db = dir.path().join("none.sqlite");
    let out = master(&["resume", "--db", db.to_str().unwrap()]);
    assert!(!out.status.success());
    assert!(stderr(&out).contains("none.sqlite"), "{}", stderr(&out));
    assert!(!db.exists(), "resume created a database");
}

#[test]
fn shipped_configs_parse() {
    use master::study::Scale;
    let dir = concat!(env!("CARGO_MANIFEST_DIR"), "/../experiments");
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        let text = std::fs::read_to_string(&path).unwrap();
        // Study files list experiment configs as arms; every arm must load at every scale.
        let parsed = if text.contains("[[arm]]") {
            master::study::StudyConfig::load(&path).and_then(|study| {
                for scale in [Scale::Smoke, Scale::Small, Scale::Paper] {
                    study.arms(&path, scale, &[], std::path::Path::new("out"))?;
                }
                Ok(())
            })
        } else {
            master::config::Config::parse(&text).map(|_| ())
        };
        if let Err(e) = parsed {
            panic!("{}: {e:#}", path.display());
        }
    }
}
