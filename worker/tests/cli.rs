//! The worker binary from the shell: help, `worker eval` on body and genome files, and errors that name
//! the problem. (Being an integration test, this also makes `cargo test` build `target/<profile>/worker`,
//! which the end-to-end tests in `tests/` start.)

use robot::brain::reference_gait;
use robot::{Body, TreeGenome};
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn worker(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_worker"))
        .args(args)
        .current_dir(workspace())
        .output()
        .expect("run worker")
}

fn workspace() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

fn text(b: &[u8]) -> String {
    String::from_utf8_lossy(b).into_owned()
}

/// A file in `dir`, removed with it.
fn scratch(dir: &tempfile::TempDir, name: &str, contents: &str) -> PathBuf {
    let path = dir.path().join(name);
    std::fs::write(&path, contents).unwrap();
    path
}

#[test]
fn help_lists_the_subcommands_and_the_default() {
    let out = worker(&["--help"]);
    assert!(out.status.success());
    let help = text(&out.stdout);
    for word in ["serve", "eval", "--listen", "--concurrency", "RUST_LOG"] {
        assert!(help.contains(word), "{word} missing from:\n{help}");
    }
}

fn in_process(genome: &TreeGenome, duration: f64) -> sim::Traits {
    let settings = sim::Settings {
        duration,
        ..sim::Settings::default()
    };
    sim::evaluate(&genome.decode(50).unwrap(), &settings)
        .unwrap()
        .traits
}

#[test]
fn eval_of_a_body_matches_the_library_bit_for_bit() {
    let out = worker(&[
        "eval",
        "--body",
        "bodies/spider.json",
        "--seed",
        "7",
        "--json",
        "--duration",
        "2",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(v["status"], "ok");
    assert_eq!(v["seed"], 7);
    let traits: sim::Traits = serde_json::from_value(v["traits"].clone()).unwrap();

    let body = robot::body::from_json(
        &std::fs::read_to_string(workspace().join("bodies/spider.json")).unwrap(),
    )
    .unwrap();
    let joints = Body::build(&body).unwrap().joint_count();
    let genome = TreeGenome::from_body(&body, &reference_gait(joints)).unwrap();
    let expected = in_process(&genome, 2.0);
    // serde_json prints the shortest representation that reads back to the same bits.
    assert_eq!(traits.speed.to_bits(), expected.speed.to_bits());
    assert_eq!(traits.balance.to_bits(), expected.balance.to_bits());
    assert_eq!(traits, expected);
}

#[test]
fn eval_of_a_genome_file_and_the_table_output() {
    let body = robot::body::from_json(
        &std::fs::read_to_string(workspace().join("bodies/gecko.json")).unwrap(),
    )
    .unwrap();
    let genome = TreeGenome::from_body(&body, &reference_gait(6)).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let path = scratch(&dir, "gecko-genome.json", &genome.to_json());
    let out = worker(&[
        "eval",
        "--genome",
        path.to_str().unwrap(),
        "--duration",
        "1",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let table = text(&out.stdout);
    assert!(table.contains("size        13"), "{table}");
    assert!(table.contains("joints      6"), "{table}");
    assert!(table.contains("speed"), "{table}");
}

#[test]
fn eval_of_an_lsystem_genome_file_matches_the_library() {
    use robot::rng::{Purpose, stream};
    // The first seed whose random grammar grows a robot with joints, so the CPG brain is exercised.
    let (genotype, phenotype) = (0..100)
        .map(|seed| {
            let mut rng = stream(seed, Purpose::Genesis, 0, 0);
            let g = robot::Genotype::LSystem(robot::LSystemGenome::random(
                &robot::LSystemParams::default(),
                &mut rng,
            ));
            let p = g.decode(&robot::DecodeSettings::default()).unwrap();
            (g, p)
        })
        .find(|(_, p)| p.body.joint_count() > 1)
        .expect("some random grammar has joints");
    let dir = tempfile::tempdir().unwrap();
    let path = scratch(&dir, "lsystem.json", &genotype.to_json());
    let out = worker(&[
        "eval",
        "--genome",
        path.to_str().unwrap(),
        "--json",
        "--duration",
        "2",
    ]);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let traits: sim::Traits = serde_json::from_value(v["traits"].clone()).unwrap();
    let settings = sim::Settings {
        duration: 2.0,
        ..sim::Settings::default()
    };
    assert_eq!(traits, sim::evaluate(&phenotype, &settings).unwrap().traits);
}

#[test]
fn eval_errors_name_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let collision = scratch(
        &dir,
        "collision.json",
        r#"{"module":"core","children":{
            "front":{"module":"brick","rotation":0,"children":{"left":{"module":"brick","rotation":0,
                "children":{"left":{"module":"brick","rotation":0}}}}},
            "left":{"module":"brick","rotation":0}}}"#,
    );
    let cases: [(&[&str], &str); 5] = [
        (
            &["eval", "--body", collision.to_str().unwrap()],
            "(0, 1, 0)",
        ),
        (
            &["eval", "--body", "bodies/spider.json", "--timestep", "0"],
            "timestep = 0",
        ),
        (
            &["eval", "--body", "bodies/spider.json", "--duration", "601"],
            "duration = 601",
        ),
        (
            &["eval", "--body", "no/such/file.json"],
            "cannot read no/such/file.json",
        ),
        (
            &["eval", "--body", "bodies/spider.json", "--max-modules", "5"],
            "more than the limit of 5",
        ),
    ];
    for (args, needle) in cases {
        let out = worker(args);
        assert_eq!(out.status.code(), Some(1), "{args:?}");
        let err = text(&out.stderr);
        assert!(err.contains(needle), "{args:?}: {needle:?} not in {err}");
    }
    let out = worker(&["--listen", "not an address"]);
    assert_eq!(out.status.code(), Some(1));
    assert!(text(&out.stderr).contains("\"not an address\""));
}
