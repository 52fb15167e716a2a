//! `analysis export-model`: the reference bodies and an evolved robot of each encoding, written as MJCF and
//! URDF, load in MuJoCo and in a URDF parser as the robot heredity simulates (mass, hinges and limits, every
//! box at the start pose, the ground: its gravity, friction and height, on a slope, rough ground and steps
//! too); bad input is one clear error and leaves no file.

mod support;

use analysis::render::source::{RobotSource, body_of};
use sim::export::{box_name, joint_name, part_name};
use sim::{Environment, Ground, Layout, Surface, Terrain, geometry};
use std::path::{Path, PathBuf};
use std::process::Command;
use support::{analysis, file_names};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// What heredity simulates, from its own layout on the ground of `environment`: the file the MuJoCo check
/// reads.
fn expected(layout: &Layout, environment: &Environment) -> serde_json::Value {
    let terrain = Terrain::new(environment);
    let lift = terrain.start_lift(layout);
    let up = |p: [f64; 3]| [p[0], p[1], p[2] + lift];
    let range = geometry::JOINT_RANGE;
    let hinges: Vec<_> = layout
        .hinges
        .iter()
        .enumerate()
        .map(|(k, h)| {
            serde_json::json!({
                "name": joint_name(k),
                "parent": part_name(layout, h.parent),
                "child": part_name(layout, h.child),
                "axis": h.axis,
                "anchor": up(layout.parts[h.child]),
                "lower": -range,
                "upper": range,
            })
        })
        .collect();
    let boxes: Vec<_> = layout
        .boxes
        .iter()
        .map(|b| {
            let origin = up(layout.parts[b.part]);
            let centre: Vec<f64> = (0..3).map(|k| origin[k] + b.offset[k]).collect();
            serde_json::json!({"name": box_name(b), "centre": centre, "half": b.half})
        })
        .collect();
    serde_json::json!({
        "mass": layout.boxes.iter().map(|b| b.mass).sum::<f64>(),
        "core": up(layout.parts[0]),
        "links": (0..layout.parts.len()).map(|p| part_name(layout, p)).collect::<Vec<_>>(),
        "hinges": hinges,
        "boxes": boxes,
        "ground": ground(&terrain),
    })
}

/// The ground's gravity, friction and height at points 1.2-2.4 m out, clear of the robot: for rough ground
/// the heightfield's own vertices (between them each engine may split a cell along another diagonal), for
/// steps the middle of each tread.
fn ground(terrain: &Terrain) -> serde_json::Value {
    let out = |r: &f64| (1.2..=2.4).contains(r);
    let radii: Vec<f64> = match terrain.surface() {
        Surface::Heightfield { side, samples, .. } => {
            let cell = side / (samples - 1) as f64;
            // Vertex (i, i) is at (x, -x): rows count from +y down, columns from -x.
            (0..samples)
                .map(|j| -side / 2.0 + j as f64 * cell)
                .filter(out)
                .step_by(4)
                .collect()
        }
        Surface::Plane { boxes } if !boxes.is_empty() => terrain
            .terraces()
            .iter()
            .map(|t| (t.inner + t.outer) / 2.0)
            .filter(out)
            .collect(),
        Surface::Plane { .. } => vec![1.5, 2.0],
    };
    let samples: Vec<[f64; 3]> = radii
        .iter()
        .map(|&r| [r, -r, terrain.height_at(r, -r)])
        .collect();
    assert!(samples.len() >= 2, "{samples:?}");
    serde_json::json!({
        "gravity": terrain.gravity_components(),
        "friction": terrain.friction(),
        "samples": samples,
    })
}

/// Exports `source` (simulated on `environment`) as `name` into `dir` with the CLI and writes beside it what
/// the check expects.
fn export(dir: &Path, name: &str, source: RobotSource, environment: &Environment, args: &[&str]) {
    let mut all = vec![
        "export-model",
        "--out",
        dir.to_str().unwrap(),
        "--name",
        name,
    ];
    all.extend_from_slice(args);
    let o = analysis(&all);
    assert!(
        o.status.success(),
        "{name}: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let body = support::db::block_on(body_of(&source)).unwrap();
    let layout = Layout::of(&body);
    std::fs::write(
        dir.join(format!("{name}.expected.json")),
        serde_json::to_string_pretty(&expected(&layout, environment)).unwrap(),
    )
    .unwrap();
    let gait = std::fs::read_to_string(dir.join(format!("{name}.gait.csv"))).unwrap();
    let header = gait.lines().find(|l| !l.starts_with('#')).unwrap();
    assert_eq!(
        header.split(',').count(),
        1 + layout.hinges.len(),
        "{name}: {header}"
    );
    // 30 s at 8 Hz.
    assert_eq!(
        gait.lines().filter(|l| !l.starts_with('#')).count(),
        1 + 240,
        "{name}"
    );
}

/// Exports genome file `genome` decoded and simulated under `config` (whose ground is `environment`).
fn export_genome(dir: &Path, name: &str, genome: &Path, config: &Path, environment: &Environment) {
    let source = RobotSource::Genome {
        genome: genome.to_path_buf(),
        config: Some(config.to_path_buf()),
        environment: None,
    };
    let args = [
        "--genome",
        genome.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
    ];
    export(dir, name, source, environment, &args);
}

/// The first genome of an evolved fixture of the sim benches that decodes under `config` into a body of 20
/// modules or more, as a genome file.
fn evolved_genome(dir: &Path, fixture: &str, config: &Path) -> PathBuf {
    let path = root().join("sim/benches/fixtures").join(fixture);
    let text = std::fs::read_to_string(&path).unwrap();
    let out = dir.join(fixture.replace(".jsonl", ".genome.json"));
    for line in text.lines() {
        let row: serde_json::Value = serde_json::from_str(line).unwrap();
        std::fs::write(&out, row["genotype"].to_string()).unwrap();
        let source = RobotSource::Genome {
            genome: out.clone(),
            config: Some(config.to_path_buf()),
            environment: None,
        };
        if support::db::block_on(body_of(&source)).is_ok_and(|b| b.size() >= 20) {
            return out;
        }
    }
    panic!(
        "no genome of {fixture} decodes under {} into 20 modules or more",
        config.display()
    );
}

#[test]
fn exported_robots_load_in_mujoco_and_a_urdf_parser_as_the_robots_heredity_simulates() {
    let dir = tempfile::tempdir().unwrap();
    let models = dir.path().join("models");
    std::fs::create_dir(&models).unwrap();
    for name in ["spider", "ant", "gecko", "snake"] {
        let body = root().join(format!("bodies/{name}.json"));
        let b = body.to_str().unwrap();
        export(
            &models,
            name,
            RobotSource::Body(body.clone()),
            &Environment::default(),
            &["--body", b],
        );
    }
    for (fixture, config) in [
        ("late-generation-tree.jsonl", "paper-tree.toml"),
        ("late-generation-lsystem.jsonl", "paper-lsystem.toml"),
    ] {
        let config = root().join("experiments").join(config);
        let genome = evolved_genome(dir.path(), fixture, &config);
        let name = fixture.trim_end_matches(".jsonl");
        export_genome(&models, name, &genome, &config, &Environment::default());
    }
    // The same evolved tree robot on every other ground, from a config that names it.
    let grounds = [
        (
            "slope",
            "kind = \"slope\"\nangle = 10.0\ndirection = 30.0\nfriction = 0.5",
            Ground::Slope {
                angle: 10.0,
                direction: 30.0,
            },
            0.5,
        ),
        (
            "rough",
            "kind = \"rough\"\namplitude = 0.03\nwavelength = 0.5\nseed = 1",
            Ground::Rough {
                amplitude: 0.03,
                wavelength: 0.5,
                seed: 1,
            },
            1.0,
        ),
        (
            "steps",
            "kind = \"steps\"\nheight = 0.02\ndepth = 0.3\nfriction = 0.8",
            Ground::Steps {
                height: 0.02,
                depth: 0.3,
            },
            0.8,
        ),
    ];
    let paper_tree = root().join("experiments/paper-tree.toml");
    let genome = evolved_genome(dir.path(), "late-generation-tree.jsonl", &paper_tree);
    for (name, table, ground, friction) in grounds {
        let text = std::fs::read_to_string(&paper_tree).unwrap()
            + &format!("\n[sim.environment]\n{table}\n");
        let config = dir.path().join(format!("{name}.toml"));
        std::fs::write(&config, text).unwrap();
        let environment = Environment { ground, friction };
        export_genome(
            &models,
            &format!("tree-on-{name}"),
            &genome,
            &config,
            &environment,
        );
    }
    // The hybrid encoding, bred for two generations: a child of variation, from a database.
    let db = support::run_two_workers(
        dir.path(),
        "hybrid",
        "encoding = \"hybrid\"\nseed = 3\npopulation_size = 6\ngenerations = 2\n[sim]\nduration = 1.0\n",
    );
    let child = support::db::individuals(&db)
        .into_iter()
        .filter(|r| r.generation == 1)
        .max_by_key(|r| r.id)
        .unwrap()
        .id;
    let source = RobotSource::Stored {
        db: db.clone(),
        id: child,
        environment: None,
    };
    let o = analysis(&[
        "export-model",
        "--db",
        db.to_str().unwrap(),
        "--id",
        &child.to_string(),
        "--out",
        models.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let stored_name = format!("individual-{child}");
    let layout = Layout::of(&support::db::block_on(body_of(&source)).unwrap());
    std::fs::write(
        models.join(format!("{stored_name}.expected.json")),
        expected(&layout, &Environment::default()).to_string(),
    )
    .unwrap();
    // A stored individual's gait follows its experiment's settings: 1 s at 8 Hz.
    let gait = std::fs::read_to_string(models.join(format!("{stored_name}.gait.csv"))).unwrap();
    assert_eq!(gait.lines().filter(|l| !l.starts_with('#')).count(), 1 + 8);
    let mjcf = std::fs::read_to_string(models.join(format!("{stored_name}.xml"))).unwrap();
    assert!(
        mjcf.contains(&format!("individual {child} (generation 1) of")),
        "provenance"
    );
    assert!(mjcf.contains("commit "), "provenance names the commit");

    let venv = Command::new(root().join("tests/mujoco/venv.sh"))
        .output()
        .expect("run venv.sh");
    assert!(
        venv.status.success(),
        "{}",
        String::from_utf8_lossy(&venv.stderr)
    );
    let python = String::from_utf8_lossy(&venv.stdout).trim().to_string();
    let check = Command::new(python)
        .arg(root().join("tests/mujoco/check_models.py"))
        .arg(&models)
        .output()
        .expect("run the MuJoCo check");
    let report = String::from_utf8_lossy(&check.stdout);
    eprintln!("{report}{}", String::from_utf8_lossy(&check.stderr));
    assert!(check.status.success(), "{report}");
    assert_eq!(
        report.lines().filter(|l| l.contains(": ok (")).count(),
        10,
        "{report}"
    );
}

#[test]
fn bad_input_is_one_clear_error_and_leaves_no_file() {
    let dir = tempfile::tempdir().unwrap();
    let db = support::run_two_workers(
        dir.path(),
        "bad",
        "encoding = \"tree\"\nseed = 5\npopulation_size = 4\ngenerations = 1\n[sim]\nduration = 0.5\n",
    );
    let ids: Vec<i64> = support::db::individuals(&db).iter().map(|r| r.id).collect();
    let (pending, failed) = (ids[0], ids[1]);
    support::db::block_on(lineage::testing::execute(
        &db,
        &format!(
            "UPDATE individuals SET status = 'pending', fitness = NULL WHERE id = {pending};
             UPDATE individuals SET status = 'failed', fitness = NULL, failure_code = 'simulation',
                 failure = 'simulation failed: runaway velocity 12.0 m/s at t = 0.200 s' WHERE id = {failed};"
        ),
    ))
    .unwrap();
    // A tree genome with a joint on a joint, which the paper's decoding refuses.
    let genome = dir.path().join("joint-on-joint.json");
    let osc = r#""oscillator":{"amplitude":1.0,"period":1.0,"phase":0.0}"#;
    std::fs::write(
        &genome,
        format!(
            r#"{{"module":"core","children":{{"front":{{"module":"joint","rotation":0,{osc},
            "children":{{"front":{{"module":"joint","rotation":0,{osc}}}}}}}}}}}"#
        ),
    )
    .unwrap();
    let out = dir.path().join("out");
    std::fs::create_dir(&out).unwrap();
    let (d, o) = (db.to_str().unwrap(), out.to_str().unwrap());
    let missing = out.join("no/such/folder");
    let cases: [(Vec<String>, &str); 5] = [
        (
            vec![
                "--db".into(),
                d.into(),
                "--id".into(),
                "99999".into(),
                "--out".into(),
                o.into(),
            ],
            "holds no individual with id 99999",
        ),
        (
            vec![
                "--db".into(),
                d.into(),
                "--id".into(),
                pending.to_string(),
                "--out".into(),
                o.into(),
            ],
            "has not been evaluated yet",
        ),
        (
            vec![
                "--db".into(),
                d.into(),
                "--id".into(),
                failed.to_string(),
                "--out".into(),
                o.into(),
            ],
            "its evaluation failed (simulation failed: runaway",
        ),
        (
            vec![
                "--db".into(),
                d.into(),
                "--id".into(),
                ids[2].to_string(),
                "--out".into(),
                missing.to_str().unwrap().into(),
            ],
            "is not a folder",
        ),
        (
            vec![
                "--genome".into(),
                genome.to_str().unwrap().into(),
                "--out".into(),
                o.into(),
            ],
            "does not decode into a robot",
        ),
    ];
    for (args, expected) in cases {
        let mut all = vec!["export-model"];
        all.extend(args.iter().map(String::as_str));
        let r = analysis(&all);
        let err = String::from_utf8_lossy(&r.stderr);
        assert!(!r.status.success(), "{expected}: it succeeded");
        assert!(err.contains(expected), "{expected}: {err}");
        assert_eq!(err.lines().count(), 1, "one line: {err}");
        assert!(r.status.code() != Some(101), "panicked: {err}");
        assert!(
            file_names(&out).is_empty(),
            "{expected}: left {:?}",
            file_names(&out)
        );
    }
    // A folder that cannot be written: nothing of the three is left, not even a temporary file.
    let locked = dir.path().join("locked");
    std::fs::create_dir(&locked).unwrap();
    let mut files = support::db::block_on(analysis::model::model_files(
        &RobotSource::Stored {
            db: db.clone(),
            id: ids[2],
            environment: None,
        },
        Some("x"),
    ))
    .unwrap();
    // The third file's name is a folder there, so the first two are written and must be taken back.
    std::fs::create_dir(locked.join("x.gait.csv")).unwrap();
    files.name = "x".into();
    let err = files.write(&locked).unwrap_err().to_string();
    assert!(err.contains("cannot write"), "{err}");
    assert_eq!(
        file_names(&locked),
        ["x.gait.csv"],
        "only the folder that was there"
    );
    assert!(locked.join("x.gait.csv").is_dir());
}
