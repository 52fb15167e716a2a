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

/// The first random genome of `make` whose robot has at least two joints, so that the CPG is exercised.
fn with_joints(
    make: impl Fn(&mut robot::rng::StreamRng) -> robot::Genotype,
    settings: &robot::DecodeSettings,
) -> (robot::Genotype, robot::Phenotype) {
    use robot::rng::{Purpose, stream};
    (0..100)
        .map(|seed| {
            let g = make(&mut stream(seed, Purpose::Genesis, 0, 0));
            let p = g.decode(settings).unwrap();
            (g, p)
        })
        .find(|(_, p)| p.body.joint_count() > 1)
        .expect("some random genome has joints")
}

fn eval_traits(args: &[&str]) -> sim::Traits {
    let out = worker(args);
    assert!(out.status.success(), "{}", text(&out.stderr));
    let v: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    serde_json::from_value(v["traits"].clone()).unwrap()
}

#[test]
fn eval_with_a_config_decodes_with_the_experiments_settings() {
    let dir = tempfile::tempdir().unwrap();
    let config = scratch(
        &dir,
        "x.toml",
        "name = \"x\"\nencoding = \"hybrid\"\nseed = 1\ndatabase = \"x.sqlite\"\n\
         [hybrid]\nneighbour_distance = 4\nweight_scale = 1.5\n[hybrid.body]\nmax_modules = 30\n",
    );
    let settings = robot::DecodeSettings {
        max_modules: 30,
        neighbour_distance: 4,
        weight_scale: 1.5,
        ..Default::default()
    };
    let params = robot::HybridParams::default();
    let (genotype, phenotype) = with_joints(
        |rng| robot::Genotype::Hybrid(robot::HybridGenome::random(&params, rng)),
        &settings,
    );
    let path = scratch(&dir, "hybrid.json", &genotype.to_json());
    let (genome, config) = (path.to_str().unwrap(), config.to_str().unwrap());
    let sim = sim::Settings {
        duration: 2.0,
        ..sim::Settings::default()
    };
    let expected = sim::evaluate(&phenotype, &sim).unwrap().traits;
    let args = ["eval", "--genome", genome, "--json", "--duration", "2"];
    let with_config = [&args[..], &["--config", config]].concat();
    assert_eq!(eval_traits(&with_config), expected);
    // Without the config, the defaults weight the CPG differently.
    assert_ne!(eval_traits(&args), expected);

    // A genome of another encoding than the experiment's is refused.
    let tree = scratch(
        &dir,
        "tree.json",
        &TreeGenome::from_body(
            &robot::body::from_json(r#"{"module":"core"}"#).unwrap(),
            &[],
        )
        .unwrap()
        .to_json(),
    );
    let out = worker(&[
        "eval",
        "--genome",
        tree.to_str().unwrap(),
        "--config",
        config,
    ]);
    assert_eq!(out.status.code(), Some(1));
    let err = text(&out.stderr);
    assert!(
        err.contains("is a tree genome") && err.contains("hybrid experiment"),
        "{err}"
    );
    // A bad value in the config is named.
    let bad = scratch(
        &dir,
        "bad.toml",
        "encoding = \"hybrid\"\n[hybrid]\nweight_scale = -1.0\n",
    );
    let out = worker(&[
        "eval",
        "--genome",
        genome,
        "--config",
        bad.to_str().unwrap(),
    ]);
    assert_eq!(out.status.code(), Some(1));
    assert!(
        text(&out.stderr).contains("hybrid.weight_scale"),
        "{}",
        text(&out.stderr)
    );
    let help = text(&worker(&["eval", "--help"]).stdout);
    assert!(
        help.contains("--config") && help.contains("weight_scale"),
        "{help}"
    );
}

/// `worker eval --json` of `args`: its settings and traits.
fn eval_json(args: &[&str]) -> serde_json::Value {
    let out = worker(args);
    assert!(out.status.success(), "{}", text(&out.stderr));
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn eval_with_a_config_simulates_with_its_sim_section() {
    let spider = [
        "eval",
        "--body",
        "bodies/spider.json",
        "--json",
        "--duration",
        "3",
    ];
    let revolve = [
        &spider[..],
        &["--config", "experiments/paper-tree-revolve.toml"],
    ]
    .concat();
    let (default, theirs) = (eval_json(&spider), eval_json(&revolve));
    // The file's servo limit (1 rad/s, Revolve's) is in effect, and a flag still overrides its duration.
    assert_eq!(theirs["settings"]["servo_speed_limit"], 1.0);
    assert_eq!(theirs["settings"]["duration"], 3.0);
    let settings: sim::Settings = serde_json::from_value(theirs["settings"].clone()).unwrap();
    let tree = robot::body::from_json(include_str!("../../bodies/spider.json")).unwrap();
    let joints = Body::build(&tree).unwrap().joint_count();
    let genome = TreeGenome::from_body(&tree, &reference_gait(joints)).unwrap();
    let expected = sim::evaluate(&genome.decode(50).unwrap(), &settings)
        .unwrap()
        .traits;
    let traits: sim::Traits = serde_json::from_value(theirs["traits"].clone()).unwrap();
    assert_eq!(traits, expected);
    assert_ne!(
        default["traits"], theirs["traits"],
        "the servo limit changes the gait"
    );
}

#[test]
fn a_body_file_with_a_joint_on_a_joint_evaluates_without_a_config() {
    let dir = tempfile::tempdir().unwrap();
    // Revolve2's standard bodies put joints on joints; the encodings' operators forbid it, a body file may.
    let body = scratch(
        &dir,
        "joints.json",
        r#"{"module":"core","children":{"front":{"module":"joint","rotation":0,"children":{"front":{"module":"joint","rotation":90,"children":{"front":{"module":"brick","rotation":0}}}}}}}"#,
    );
    let v = eval_json(&[
        "eval",
        "--body",
        body.to_str().unwrap(),
        "--json",
        "--duration",
        "1",
    ]);
    assert_eq!(v["status"], "ok", "{v}");
}
