//! Pictures of robots: the reference bodies give pictures whose colours follow their modules, every grid
//! cell shows where the body has a module and nowhere else, and bad input gets a named error with nothing
//! written.

use analysis::render::{self, Camera, Part, Render, Scene};
use robot::{Body, ModuleKind};
use std::collections::HashMap;
use std::path::Path;
use std::process::{Command, Output};

fn body(name: &str) -> Body {
    let path = format!("{}/../bodies/{name}.json", env!("CARGO_MANIFEST_DIR"));
    let tree = robot::body::from_json(&std::fs::read_to_string(path).unwrap()).unwrap();
    Body::build(&tree).unwrap()
}

const BODIES: [&str; 4] = ["spider", "ant", "gecko", "snake"];

/// What a pixel shows: the part whose hue it has (shading only scales a colour), black (a hinge axis or
/// an edge in shadow) or none (background and ground grid, both grey).
fn classify(rgb: [u8; 3]) -> Option<Option<Part>> {
    let sum: u32 = rgb.iter().map(|&c| u32::from(c)).sum();
    if sum < 60 {
        return Some(None);
    }
    let chroma = |c: [u8; 3]| {
        let s: f64 = c.iter().map(|&v| f64::from(v)).sum();
        c.map(|v| f64::from(v) / s)
    };
    let here = chroma(rgb);
    if here.iter().all(|v| (v - 1.0 / 3.0).abs() < 0.03) {
        return None;
    }
    Part::ALL
        .iter()
        .map(|&p| {
            let c = chroma(p.colour());
            (p, (0..3).map(|k| (c[k] - here[k]).powi(2)).sum::<f64>())
        })
        .min_by(|a, b| a.1.total_cmp(&b.1))
        .map(|(p, _)| Some(Some(p)))
        .unwrap()
}

fn counts(picture: &render::Picture) -> HashMap<Part, usize> {
    let mut n = HashMap::new();
    for y in 0..picture.height {
        for x in 0..picture.width {
            if let Some(Some(p)) = classify(picture.at(x, y)) {
                *n.entry(p).or_insert(0) += 1;
            }
        }
    }
    n
}

#[test]
fn the_reference_bodies_pixels_per_kind_follow_their_modules() {
    let top = Render {
        camera: Camera::top_down(),
        size: 400,
    };
    for name in BODIES {
        let b = body(name);
        let scene = Scene::of_body(&b);
        let picture = render::picture(&scene, &top);
        let n = counts(&picture);
        let modules = |k: ModuleKind| b.modules().iter().filter(|m| m.kind == k).count();
        // Seen from above, each box shows its top face: its area in pixels is its area in m^2 times the
        // scale squared, the same for every kind.
        let view = render::view(&scene, &top);
        let ppm = {
            let a = view.pixel([0.0, 0.0, 0.0]);
            let b = view.pixel([1.0, 0.0, 0.0]);
            ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
        };
        for part in Part::ALL {
            let area: f64 = scene
                .cuboids
                .iter()
                .filter(|c| c.part == part)
                .map(|c| {
                    let (xs, ys) = (c.corners.map(|p| p[0]), c.corners.map(|p| p[1]));
                    let span = |v: [f64; 8]| {
                        v.iter().copied().fold(f64::NEG_INFINITY, f64::max)
                            - v.iter().copied().fold(f64::INFINITY, f64::min)
                    };
                    span(xs) * span(ys)
                })
                .sum();
            let expected = area * ppm * ppm;
            let got = *n.get(&part).unwrap_or(&0) as f64;
            let kind = match part {
                Part::Core => ModuleKind::Core,
                Part::Brick => ModuleKind::Brick,
                Part::Joint => ModuleKind::Joint,
            };
            if modules(kind) == 0 {
                assert_eq!(got, 0.0, "{name}: {part:?} pixels without such modules");
                continue;
            }
            // Edges are drawn darker and the hinge axes in black over the joints: allow for them.
            let ratio = got / expected;
            assert!(
                (0.75..=1.1).contains(&ratio),
                "{name}: {part:?} covers {got} pixels, its {} modules' top faces {expected:.0} (ratio {ratio:.2})",
                modules(kind)
            );
        }
    }
}

#[test]
fn every_grid_cell_shows_a_module_exactly_where_the_body_has_one() {
    let top = Render {
        camera: Camera::top_down(),
        size: 400,
    };
    for name in BODIES {
        let b = body(name);
        let scene = Scene::of_body(&b);
        let picture = render::picture(&scene, &top);
        let view = render::view(&scene, &top);
        let (lo, hi) = b.bounds();
        let occupied: HashMap<(i32, i32), ModuleKind> = b
            .modules()
            .iter()
            .map(|m| ((m.cell.x, m.cell.y), m.kind))
            .collect();
        assert!(
            b.modules().iter().all(|m| m.cell.z == 0),
            "{name}: the test expects a flat body"
        );
        for x in lo.x - 1..=hi.x + 1 {
            for y in lo.y - 1..=hi.y + 1 {
                let cell = robot::Cell { x, y, z: 0 };
                let c = sim::geometry::cell_centre(cell);
                // A joint's centre is its hinge axis (black); look a quarter of a cell towards its child.
                let probe = match occupied.get(&(x, y)) {
                    Some(ModuleKind::Joint) => {
                        let m = b.modules().iter().find(|m| m.cell == cell).unwrap();
                        sim::geometry::to_world(
                            m.frame,
                            cell,
                            [sim::geometry::PITCH / 4.0, 0.0, 0.0],
                        )
                    }
                    _ => c,
                };
                let [px, py] = view.pixel([probe[0], probe[1], 0.0]);
                let shown = classify(picture.at(px.round() as u32, py.round() as u32));
                match occupied.get(&(x, y)) {
                    Some(&kind) => assert_eq!(
                        shown,
                        Some(Some(Part::of(kind))),
                        "{name}: cell ({x}, {y}) holds a {kind:?}"
                    ),
                    None => assert_eq!(shown, None, "{name}: cell ({x}, {y}) is empty"),
                }
            }
        }
    }
}

#[test]
fn the_default_view_and_svg_show_the_body() {
    let scene = Scene::of_body(&body("gecko"));
    let picture = render::picture(&scene, &Render::default());
    let n = counts(&picture);
    assert!(
        Part::ALL
            .iter()
            .all(|p| n.get(p).copied().unwrap_or(0) > 200),
        "{n:?}"
    );
    let svg = render::svg(&scene, &Render::default());
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    assert!(
        svg.matches("<polygon").count() >= scene.cuboids.len(),
        "one face per box at least"
    );
}

fn analysis(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_analysis"))
        .args(args)
        .output()
        .unwrap()
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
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
fn the_command_draws_bodies_and_stored_individuals_as_png_and_svg() {
    let dir = tempfile::tempdir().unwrap();
    let spider = format!("{}/../bodies/spider.json", env!("CARGO_MANIFEST_DIR"));
    let png = dir.path().join("spider.png");
    let o = analysis(&["render", "--body", &spider, "--out", png.to_str().unwrap()]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&png).unwrap();
    assert_eq!(&bytes[1..4], b"PNG");
    let svg = dir.path().join("spider.svg");
    let o = analysis(&[
        "render",
        "--body",
        &spider,
        "--projection",
        "perspective",
        "--out",
        svg.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(std::fs::read_to_string(&svg).unwrap().starts_with("<svg"));

    let db = format!(
        "{}/tests/data/schema1/tree.sqlite",
        env!("CARGO_MANIFEST_DIR")
    );
    let stored = dir.path().join("stored.png");
    let o = analysis(&[
        "render",
        "--db",
        &db,
        "--id",
        "30",
        "--out",
        stored.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("modules"), "{}", stderr(&o));
    assert_eq!(
        names(dir.path()),
        ["spider.png", "spider.svg", "stored.png"]
    );
}

#[test]
fn bad_input_is_named_and_nothing_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let db = format!(
        "{}/tests/data/schema1/tree.sqlite",
        env!("CARGO_MANIFEST_DIR")
    );
    let before = std::fs::read(&db).unwrap();
    let out = dir.path().join("x.png");
    let o = analysis(&[
        "render",
        "--db",
        &db,
        "--id",
        "999999",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("no individual with id 999999"),
        "{}",
        stderr(&o)
    );

    let spider = format!("{}/../bodies/spider.json", env!("CARGO_MANIFEST_DIR"));
    let missing_dir = dir.path().join("no/such/dir/x.png");
    let o = analysis(&[
        "render",
        "--body",
        &spider,
        "--out",
        missing_dir.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("cannot write the picture"),
        "{}",
        stderr(&o)
    );

    let o = analysis(&[
        "render",
        "--body",
        &spider,
        "--out",
        dir.path().join("x.jpg").to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains(".png or .svg"), "{}", stderr(&o));

    let junk = dir.path().join("junk.json");
    std::fs::write(&junk, "{\"module\": \"wing\"}").unwrap();
    let o = analysis(&[
        "render",
        "--body",
        junk.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(
        stderr(&o).contains("junk.json") && stderr(&o).contains("not a valid body"),
        "{}",
        stderr(&o)
    );

    assert_eq!(names(dir.path()), ["junk.json"], "nothing half-written");
    assert_eq!(std::fs::read(&db).unwrap(), before);
    assert!(o.status.code() != Some(101));
}

fn schema1(name: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/data/schema1/{name}.sqlite"))
}

#[tokio::test]
async fn the_gallery_holds_the_fittest_of_every_generation_and_the_top_of_the_last() {
    use analysis::gallery::{self, Place, TOP_OF_LAST};
    let dataset = analysis::db::load_all(&[schema1("tree"), schema1("lsystem")])
        .await
        .unwrap();
    let g = gallery::load(&dataset).await.unwrap();
    for (r, run) in dataset.runs.iter().enumerate() {
        let complete = run.complete_generations();
        let fitness = |id: i64| {
            run.individual(id)
                .unwrap()
                .get(analysis::Trait::FITNESS)
                .unwrap()
        };
        let mine: Vec<_> = g.entries.iter().filter(|e| e.run == r).collect();
        let best: Vec<_> = mine.iter().filter(|e| e.place == Place::BestOf).collect();
        assert_eq!(best.len(), complete, "{}", run.label());
        for e in &best {
            let top = run.generations[e.generation as usize]
                .iter()
                .filter_map(|i| i.get(analysis::Trait::FITNESS))
                .fold(f64::NEG_INFINITY, f64::max);
            assert_eq!(fitness(e.id), top, "generation {}", e.generation);
        }
        let last: Vec<_> = mine
            .iter()
            .filter(|e| matches!(e.place, Place::TopOfLast(_)))
            .collect();
        let ok = run.generations[complete - 1]
            .iter()
            .filter(|i| i.get(analysis::Trait::FITNESS).is_some())
            .count();
        assert_eq!(last.len(), ok.min(TOP_OF_LAST));
        assert!(
            last.windows(2)
                .all(|w| fitness(w[0].id) >= fitness(w[1].id))
        );
        assert!(mine.iter().all(|e| e.body.size() >= 1));
    }
}

#[tokio::test]
async fn the_report_shows_every_gallery_picture() {
    let dbs = [schema1("tree")];
    let dataset = analysis::db::load_all(&dbs).await.unwrap();
    let gallery = analysis::gallery::load(&dataset).await.unwrap();
    let n = gallery.entries.len();
    let dir = tempfile::tempdir().unwrap();
    let options = analysis::report::ReportOptions {
        traits: Some(vec![analysis::Trait::SPEED]),
        gallery: Some(gallery),
        // The replay pages are tried in tests/replay.rs.
        replays: false,
        ..analysis::report::ReportOptions::default()
    };
    let summary = analysis::report::write_report(&dataset, dir.path(), &options).unwrap();
    assert_eq!(summary.pictures.len(), 2 * n);
    let index = std::fs::read_to_string(&summary.index).unwrap();
    for p in &summary.pictures {
        let rel = p
            .strip_prefix(dir.path())
            .unwrap()
            .to_string_lossy()
            .into_owned();
        assert!(index.contains(&rel), "index.html does not show {rel}");
        let bytes = std::fs::read(p).unwrap();
        assert!(
            bytes.starts_with(b"\x89PNG") || bytes.starts_with(b"<svg"),
            "{rel}"
        );
    }
    assert!(
        index.contains("<h2>Gallery</h2>") || index.contains("Gallery"),
        "a gallery section"
    );
}
