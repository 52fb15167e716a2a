//! Replays: the first frame is the start pose the renderer draws, the GIF and the HTML page hold every
//! frame, a robot whose gait is missing is drawn still with the failure stated, bad input is named with
//! nothing written, and the report's gallery links every robot to its replay page.

use analysis::render::{self, Render, Scene};
use analysis::replay::{self, Film, Look, Replay, Verdict};
use robot::brain::{Brain, reference_gait};
use robot::{Body, Phenotype};
use std::path::Path;
use std::process::{Command, Output};

fn body(name: &str) -> Body {
    let path = format!("{}/../bodies/{name}.json", env!("CARGO_MANIFEST_DIR"));
    let tree = robot::body::from_json(&std::fs::read_to_string(path).unwrap()).unwrap();
    Body::build(&tree).unwrap()
}

fn walking(name: &str) -> Phenotype {
    let body = body(name);
    let joints = body.joint_count();
    Phenotype {
        body,
        brain: Brain::Oscillators(reference_gait(joints)),
    }
}

fn short(duration: f64) -> sim::Settings {
    sim::Settings {
        duration,
        ..sim::Settings::default()
    }
}

#[test]
fn the_first_frame_is_the_start_pose_the_renderer_draws_pixel_for_pixel() {
    for name in ["spider", "ant", "gecko", "snake"] {
        let robot = walking(name);
        let r = Replay::simulate(name.into(), &robot, &short(1.0), 15.0, None);
        let first = &r.recording.frames[0];
        assert_eq!(first.t, 0.0);
        let replayed = Scene::posed(&r.recording.layout, &first.parts);
        let start = Scene::of_body(&robot.body);
        assert_eq!(replayed.cuboids.len(), start.cuboids.len(), "{name}");
        for (a, b) in replayed.cuboids.iter().zip(&start.cuboids) {
            assert_eq!((a.part, a.module), (b.part, b.module), "{name}");
            for (p, q) in a.corners.iter().zip(&b.corners) {
                for k in 0..3 {
                    // The engine keeps positions in f32.
                    assert!((p[k] - q[k]).abs() < 1e-6, "{name}: {p:?} vs {q:?}");
                }
            }
        }
        let look = Render::default();
        assert_eq!(
            render::picture(&replayed, &look).to_png(),
            render::picture(&start, &look).to_png(),
            "{name}: the replay's first frame is not the start pose's picture"
        );
        // The film draws that same scene, and the robot moves in later frames.
        let film = Film::new(&r, &Look::default());
        assert_eq!(film.scenes[0], replayed);
        assert_ne!(film.scenes[film.len() - 1], replayed, "{name} never moved");
    }
}

fn decode_gif(bytes: &[u8]) -> Vec<(u16, u16, u16)> {
    let mut options = gif::DecodeOptions::new();
    options.set_color_output(gif::ColorOutput::RGBA);
    let mut decoder = options.read_info(bytes).unwrap();
    let mut frames = Vec::new();
    while let Some(f) = decoder.read_next_frame().unwrap() {
        frames.push((f.width, f.height, f.delay));
    }
    frames
}

#[test]
fn a_gif_and_a_page_hold_every_frame_and_say_what_the_replay_found() {
    let dir = tempfile::tempdir().unwrap();
    let robot = walking("gecko");
    let r = Replay::simulate("the gecko".into(), &robot, &short(2.0), 15.0, None);
    assert_eq!(r.recording.frames.len(), 31);
    assert_eq!(r.verdict(), Verdict::NothingStored);
    let look = Look {
        size: 160,
        ..Look::default()
    };
    let gif = dir.path().join("gecko.gif");
    replay::write(&r, &look, &gif).unwrap();
    let frames = decode_gif(&std::fs::read(&gif).unwrap());
    assert_eq!(frames.len(), 31);
    assert!(frames.iter().all(|&(w, h, _)| (w, h) == (160, 160)));
    // 15 frames a second in whole centiseconds: 7, 7, 6, ..., the last held.
    let shown: u32 = frames[..30].iter().map(|f| u32::from(f.2)).sum();
    assert_eq!(shown, 200);
    assert_eq!(frames[30].2, 150);

    let html = dir.path().join("gecko.html");
    replay::write(&r, &look, &html).unwrap();
    let page = std::fs::read_to_string(&html).unwrap();
    for needle in [
        "id=\"play\"",
        "id=\"pause\"",
        "id=\"scrub\"",
        "data-frames=\"31\"",
        "data-verdict=\"nothing-stored\"",
        "max=\"30\"",
        "Nothing is stored to compare the replay with.",
    ] {
        assert!(page.contains(needle), "the page lacks {needle}");
    }
    assert!(
        !page.contains("http://") && !page.contains("https://"),
        "no network at view time"
    );
    // The embedded poses: one array of 7 numbers per part per frame, rounded.
    let start = page.find("id=\"replay-data\">").unwrap() + "id=\"replay-data\">".len();
    let end = start + page[start..].find("</script>").unwrap();
    let data: serde_json::Value = serde_json::from_str(&page[start..end]).unwrap();
    let poses = data["poses"].as_array().unwrap();
    assert_eq!(poses.len(), 31);
    let parts = 1 + robot.body.joint_count();
    assert!(
        poses
            .iter()
            .all(|p| p.as_array().unwrap().len() == 7 * parts)
    );
    assert_eq!(
        data["boxes"].as_array().unwrap().len(),
        robot.body.size() + robot.body.joint_count()
    );
    assert_eq!(data["cam"].as_array().unwrap().len(), 2 * 31);
    assert!(names(dir.path()).iter().all(|n| !n.contains("partial")));
}

#[test]
fn a_robot_whose_gait_is_missing_is_drawn_still_with_the_failure_stated() {
    let mut robot = walking("spider");
    // A brain for one joint on a body with eight: the run cannot start.
    robot.brain = Brain::Oscillators(reference_gait(1));
    let r = Replay::simulate("broken".into(), &robot, &short(1.0), 15.0, None);
    assert!(matches!(
        r.outcome,
        Err(sim::SimFailure::BrainMismatch { .. })
    ));
    let film = Film::new(&r, &Look::default());
    assert_eq!(film.len(), 1);
    assert_eq!(film.scenes[0], Scene::of_body(&robot.body));
    assert!(
        film.notes[0].starts_with("gait missing: brain drives 1 joints"),
        "{:?}",
        film.notes
    );
    let summary = r.summary().join("\n");
    assert!(
        summary.contains("the evaluation failed: brain drives 1 joints"),
        "{summary}"
    );
    let dir = tempfile::tempdir().unwrap();
    let gif = dir.path().join("still.gif");
    replay::write(&r, &Look::default(), &gif).unwrap();
    assert_eq!(decode_gif(&std::fs::read(&gif).unwrap()).len(), 1);
    let html = dir.path().join("still.html");
    replay::write(&r, &Look::default(), &html).unwrap();
    let page = std::fs::read_to_string(&html).unwrap();
    assert!(page.contains("data-frames=\"1\"") && page.contains("gait missing"));
}

fn analysis(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_analysis"))
        .args(args)
        .output()
        .unwrap()
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn bad_input_is_named_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = |name: &str| dir.path().join(name).to_string_lossy().into_owned();
    let spider = format!("{}/../bodies/spider.json", env!("CARGO_MANIFEST_DIR"));
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec![
                "--body".into(),
                spider.clone(),
                "--out".into(),
                out("x.png"),
            ],
            "must end in .gif or .html",
        ),
        (
            vec![
                "--body".into(),
                spider.clone(),
                "--out".into(),
                out("missing/dir/x.gif"),
            ],
            "cannot write",
        ),
        (
            vec![
                "--body".into(),
                out("nothing.json"),
                "--out".into(),
                out("x.gif"),
            ],
            "nothing.json: cannot read it",
        ),
        (
            vec![
                "--db".into(),
                out("none.sqlite"),
                "--id".into(),
                "1".into(),
                "--out".into(),
                out("x.html"),
            ],
            "none.sqlite",
        ),
        (
            vec![
                "--body".into(),
                spider.clone(),
                "--fps".into(),
                "0".into(),
                "--out".into(),
                out("x.gif"),
            ],
            "--fps",
        ),
    ];
    for (args, expected) in cases {
        let mut full = vec!["replay".to_string()];
        full.extend(args);
        let refs: Vec<&str> = full.iter().map(String::as_str).collect();
        let o = analysis(&refs);
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{full:?} succeeded");
        assert!(err.contains(expected), "{full:?}: {err}");
        assert!(o.status.code() != Some(101), "{full:?} panicked: {err}");
        assert!(
            names(dir.path()).is_empty(),
            "{full:?} left {:?}",
            names(dir.path())
        );
    }
}

fn schema1(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/data/schema1/{name}.sqlite"))
}

#[tokio::test]
async fn every_gallery_robot_links_to_its_replay_page_and_no_replays_leaves_them_out() {
    let dbs = [schema1("tree")];
    let dataset = analysis::db::load_all(&dbs).await.unwrap();
    let gallery = analysis::gallery::load(&dataset).await.unwrap();
    let unique: std::collections::BTreeSet<(usize, i64)> =
        gallery.entries.iter().map(|e| (e.run, e.id)).collect();
    let dir = tempfile::tempdir().unwrap();
    let options = analysis::report::ReportOptions {
        traits: Some(vec![analysis::Trait::SPEED]),
        gallery: Some(gallery.clone()),
        ..analysis::report::ReportOptions::default()
    };
    let summary = analysis::report::write_report(&dataset, dir.path(), &options).unwrap();
    assert_eq!(summary.replays.len(), unique.len());
    let index = std::fs::read_to_string(&summary.index).unwrap();
    for (run, id) in &unique {
        let rel = format!("replays/run{run}_id{id}.html");
        assert!(
            index.contains(&format!("<a href=\"{rel}\">replay</a>")),
            "no link to {rel}"
        );
        let page = std::fs::read_to_string(dir.path().join(&rel)).unwrap();
        // The database's config simulates 2 s: 31 frames at 15 a second.
        assert!(page.contains("data-frames=\"31\""), "{rel}");
        assert!(page.contains("data-verdict=\""), "{rel}");
    }
    let links = index.matches(">replay</a>").count();
    assert_eq!(
        links,
        gallery.entries.len(),
        "every gallery entry links to a replay"
    );

    let bare = tempfile::tempdir().unwrap();
    let options = analysis::report::ReportOptions {
        replays: false,
        ..options
    };
    let summary = analysis::report::write_report(&dataset, bare.path(), &options).unwrap();
    assert!(summary.replays.is_empty());
    assert!(!bare.path().join("replays").exists());
    let index = std::fs::read_to_string(&summary.index).unwrap();
    assert!(!index.contains(">replay</a>"));
}

#[tokio::test]
async fn a_genome_file_with_its_config_replays_as_the_stored_individual_does() {
    let dataset = analysis::db::load_all(&[schema1("tree")]).await.unwrap();
    let gallery = analysis::gallery::load(&dataset).await.unwrap();
    // A robot without a joint on a joint: genome files are decoded by the experiment's rules, as the worker
    // does, and this old database's robots predate the rule.
    let g = gallery
        .entries
        .iter()
        .map(|e| &e.stored)
        .find(|g| g.genotype.decode(&g.settings).is_ok())
        .expect("a robot that keeps the rule");
    let stored = Replay::of_stored(g, &schema1("tree"), 15.0).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let genome = dir.path().join("genome.json");
    std::fs::write(&genome, g.genotype.to_json()).unwrap();
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/schema1/tree.toml");
    let out = dir.path().join("genome.html");
    let o = analysis(&[
        "replay",
        "--genome",
        genome.to_str().unwrap(),
        "--config",
        config.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    // The same robot with the same [sim] settings (2 s): the same traits, to the last digit.
    assert!(
        stdout.contains(&stored.summary()[1]),
        "{stdout} vs {:?}",
        stored.summary()
    );
    assert!(stdout.contains("(31 frames)"), "{stdout}");
    assert!(stdout.contains("Nothing is stored to compare the replay with."));
    assert!(
        std::fs::read_to_string(&out)
            .unwrap()
            .contains("data-frames=\"31\"")
    );
}
