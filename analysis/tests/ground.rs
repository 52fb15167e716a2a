//! Pictures and replays draw the ground the robot was evaluated on: steps change only the ground's pixels
//! and their edges are where the terraces are, rough ground is drawn at the physics' heights, a slope turns
//! the whole scene, the replay page carries the same ground, and the commands take it from the config.

use analysis::render::draw::EDGE_COLOUR;
use analysis::render::floor::{self, Relief};
use analysis::render::{self, Render, Scene, View};
use analysis::replay::{self, Film, Look, Replay};
use robot::brain::{Brain, reference_gait};
use robot::{Body, Phenotype};
use sim::{Environment, Ground, Terrain};
use std::path::Path;
use std::process::Command;

fn body(name: &str) -> Body {
    let path = format!("{}/../bodies/{name}.json", env!("CARGO_MANIFEST_DIR"));
    let tree = robot::body::from_json(&std::fs::read_to_string(path).unwrap()).unwrap();
    Body::build(&tree).unwrap()
}

fn on(ground: Ground) -> Environment {
    Environment {
        ground,
        ..Environment::default()
    }
}

fn rough() -> Environment {
    on(Ground::Rough {
        amplitude: 0.04,
        wavelength: 0.4,
        seed: 3,
    })
}

/// Whether a pixel is of the robot: a saturated colour or black (the ground is white and greys).
fn robot_pixel(rgb: [u8; 3]) -> bool {
    let (hi, lo) = (rgb.iter().max().unwrap(), rgb.iter().min().unwrap());
    hi - lo > 12 || u32::from(*hi) < 60
}

/// Whether pixel (x, y) and its neighbours are all of the robot: the robot's outline is smoothed into
/// whatever is under it, so only its inside is the same over every ground.
fn inside_robot(picture: &render::Picture, x: u32, y: u32) -> bool {
    (x.saturating_sub(1)..=(x + 1).min(picture.width - 1)).all(|u| {
        (y.saturating_sub(1)..=(y + 1).min(picture.height - 1))
            .all(|v| robot_pixel(picture.at(u, v)))
    })
}

/// The colours within a pixel of `p` in `picture` (lines are smoothed over their neighbours).
fn around(picture: &render::Picture, p: [f64; 2]) -> Vec<[u8; 3]> {
    let (x, y) = (p[0].round() as i64, p[1].round() as i64);
    let mut out = Vec::new();
    for v in y - 1..=y + 1 {
        for u in x - 1..=x + 1 {
            if u >= 0 && v >= 0 && (u as u32) < picture.width && (v as u32) < picture.height {
                out.push(picture.at(u as u32, v as u32));
            }
        }
    }
    out
}

/// The darkest grey level within a pixel of `p`.
fn darkest(picture: &render::Picture, p: [f64; 2]) -> u8 {
    around(picture, p)
        .iter()
        .map(|c| c[0].min(c[1]).min(c[2]))
        .min()
        .unwrap_or(255)
}

/// Whether nothing of the robot is within two pixels of `p`.
fn clear_of_robot(picture: &render::Picture, p: [f64; 2]) -> bool {
    [-1.0, 0.0, 1.0].iter().all(|&d| {
        around(picture, [p[0] + d, p[1] + d])
            .iter()
            .all(|&c| !robot_pixel(c))
    })
}

/// Whether the grey `level` is within a pixel of `p` (a line of that grey passes there).
fn near(picture: &render::Picture, p: [f64; 2], level: u8) -> bool {
    around(picture, p)
        .iter()
        .any(|c| c.iter().all(|&v| v.abs_diff(level) <= 12))
}

/// The grid cells a picture of `scene` draws: a cell beyond the body on every side.
fn grid_of(scene: &Scene) -> [i64; 4] {
    let (lo, hi) = scene.bounds();
    let cell = |v: f64| v / sim::geometry::PITCH;
    [
        cell(lo[0]).floor() as i64 - 1,
        cell(hi[0]).ceil() as i64 + 1,
        cell(lo[1]).floor() as i64 - 1,
        cell(hi[1]).ceil() as i64 + 1,
    ]
}

#[test]
fn steps_change_only_the_grounds_pixels_and_their_edges_are_where_the_terraces_are() {
    let look = Render::default();
    let mut hidden_anywhere = 0;
    for name in ["spider", "gecko"] {
        let b = body(name);
        let flat = Scene::of_body(&b);
        // The plateau ends 2.8 cm beyond the body, inside the grid drawn around it (a pitch at least) but
        // beyond the footprint the start pose clears, so that the robot starts where it does on flat ground.
        let (lo, hi) = flat.bounds();
        let reach = [lo[0], lo[1], hi[0], hi[1]]
            .iter()
            .fold(0.0f64, |r, v| r.max(v.abs()));
        let depth = 2.0 * (reach + 0.028);
        let steps = on(Ground::Steps {
            height: 0.03,
            depth,
        });
        let scene = Scene::of_body_in(&b, &steps);
        assert_eq!(scene.cuboids, flat.cuboids, "{name} starts on the plateau");
        let (a, s) = (
            render::picture(&flat, &look),
            render::picture(&scene, &look),
        );
        let mut changed = 0;
        for y in 0..a.height {
            for x in 0..a.width {
                if a.at(x, y) != s.at(x, y) {
                    changed += 1;
                    assert!(
                        !inside_robot(&a, x, y),
                        "{name}: robot pixel ({x}, {y}) changed"
                    );
                }
            }
        }
        assert!(
            changed > 100,
            "{name}: the steps do not show ({changed} pixels)"
        );
        // The first terrace's inner edge, at its height, is drawn wherever it is not behind the robot; on
        // the sides whose riser faces away from the eye, the same line at the plateau's level is hidden
        // behind the terrace (which stands 3 cm higher), and nothing dark is drawn there.
        let view = render::view(&scene, &look);
        let t = Terrain::new(&steps).terraces()[0];
        assert!((t.inner - depth / 2.0).abs() < 1e-12);
        let g = grid_of(&scene).map(|c| c as f64 * sim::geometry::PITCH);
        let (mut drawn, mut tried, mut low, mut hidden) = (0, 0, 0, 0);
        for k in 0..=40 {
            let along = -t.inner + 2.0 * t.inner * f64::from(k) / 40.0;
            let r = t.inner;
            for (p, inward) in [
                ([r, along], [-1.0, 0.0, 0.0]),
                ([along, r], [0.0, -1.0, 0.0]),
                ([-r, along], [1.0, 0.0, 0.0]),
                ([along, -r], [0.0, 1.0, 0.0]),
            ] {
                let at = view.pixel([p[0], p[1], t.top]);
                let on_ground = (g[0]..=g[1]).contains(&p[0]) && (g[2]..=g[3]).contains(&p[1]);
                if !on_ground || !clear_of_robot(&a, at) || !clear_of_robot(&s, at) {
                    continue;
                }
                tried += 1;
                drawn += usize::from(darkest(&s, at) <= EDGE_COLOUR[0] + 60);
                let base = view.pixel([p[0], p[1], 0.0]);
                if !view.faces_eye([p[0], p[1], t.top / 2.0], inward) && clear_of_robot(&s, base) {
                    hidden += 1;
                    low += usize::from(darkest(&s, base) <= EDGE_COLOUR[0] + 60);
                }
            }
        }
        assert!(tried > 20, "{name}: {tried}");
        hidden_anywhere += hidden;
        assert!(
            drawn * 10 >= tried * 9,
            "{name}: {drawn} of {tried} edge points drawn"
        );
        assert_eq!(
            low, 0,
            "{name}: {low} of {hidden} hidden edge points at z = 0 drawn"
        );
        assert!(
            !a.rgb.chunks(3).any(|c| c == EDGE_COLOUR),
            "{name}: flat has no edges"
        );
    }
    assert!(hidden_anywhere > 10, "{hidden_anywhere}");
}

#[test]
fn rough_ground_is_drawn_at_the_physics_heights_and_the_robot_starts_on_it() {
    let b = body("spider");
    let e = rough();
    let terrain = Terrain::new(&e);
    let scene = Scene::of_body_in(&b, &e);
    // The start pose is the simulator's: the first recorded frame is it.
    let robot = Phenotype {
        brain: Brain::Oscillators(reference_gait(b.joint_count())),
        body: b.clone(),
    };
    let settings = sim::Settings {
        duration: 0.2,
        environment: e,
        ..sim::Settings::default()
    };
    let r = Replay::simulate("rough".into(), &robot, &settings, 15.0, None);
    let first = Scene::posed(&r.recording.layout, &r.recording.frames[0].parts).on(e);
    for (p, q) in first.cuboids.iter().zip(&scene.cuboids) {
        for (u, w) in p.corners.iter().zip(&q.corners) {
            assert!((0..3).all(|k| (u[k] - w[k]).abs() < 1e-6), "{u:?} vs {w:?}");
        }
    }
    let lift = scene.bounds().0[2] - Scene::of_body(&b).bounds().0[2];
    assert!(lift > 0.001, "lifted by {lift}");

    // Every grid crossing of the relief is drawn at the physics' height: its pixel has the grid's grey
    // (unless the robot or a nearer crest covers it); at z = 0 far fewer are.
    let look = Render::default();
    let picture = render::picture(&scene, &look);
    let view = render::view(&scene, &look);
    let relief = Relief::of(&terrain, grid_of(&scene)).unwrap();
    let (mut drawn, mut tried, mut flat) = (0, 0, 0);
    for j in 0..relief.count[1] {
        for i in 0..relief.count[0] {
            if !(relief.on_grid(i, false) && relief.on_grid(j, true)) {
                continue;
            }
            let p = relief.point(i, j);
            assert_eq!(p[2], terrain.height_at(p[0], p[1]));
            let (at, base) = (view.pixel(p), view.pixel([p[0], p[1], 0.0]));
            if !clear_of_robot(&picture, at) || !clear_of_robot(&picture, base) {
                continue;
            }
            tried += 1;
            drawn += usize::from(near(&picture, at, 200));
            flat += usize::from(near(&picture, base, 200));
        }
    }
    assert!(tried > 50, "{tried}");
    assert!(
        drawn * 10 >= tried * 8,
        "{drawn} of {tried} crossings drawn"
    );
    assert!(
        flat * 10 < tried * 6,
        "{flat} of {tried} crossings at z = 0"
    );
}

#[test]
fn a_slope_turns_the_whole_scene_so_that_the_ground_rises_uphill() {
    let b = body("gecko");
    let e = on(Ground::Slope {
        angle: 20.0,
        direction: 30.0,
    });
    let scene = Scene::of_body_in(&b, &e);
    assert_eq!(scene.cuboids, Scene::of_body(&b).cuboids);
    let look = Render::default();
    let view = render::view(&scene, &look);
    let tilt = floor::tilt(&e).unwrap();
    let turn = |p: [f64; 3]| -> [f64; 3] {
        std::array::from_fn(|i| (0..3).map(|j| tilt[i][j] * p[j]).sum())
    };
    // The tilted view of the scene is the plain camera's view of the scene turned by the tilt.
    let points: Vec<[f64; 3]> = scene
        .cuboids
        .iter()
        .flat_map(|c| c.corners)
        .chain([[0.3, 0.0, 0.0], [0.0, 0.3, 0.0], [-0.2, -0.1, 0.05]])
        .collect();
    let turned: Vec<[f64; 3]> = points.iter().map(|&p| turn(p)).collect();
    let reference = View::fit(&look.camera, &turned, [400, 400]);
    let tilted = View::fit_in(&look.camera, Some(&tilt), &points, [400, 400]);
    for &p in &points {
        let (u, w) = (tilted.pixel(p), reference.pixel(turn(p)));
        assert!(
            (u[0] - w[0]).abs() < 1e-9 && (u[1] - w[1]).abs() < 1e-9,
            "{u:?} {w:?}"
        );
        assert!((tilted.depth(p) - reference.depth(turn(p))).abs() < 1e-12);
    }
    // Uphill is up the picture: a point up the slope is drawn higher than the one down it.
    let d = 30f64.to_radians();
    let (up, down) = (
        view.pixel([0.2 * d.cos(), 0.2 * d.sin(), 0.0]),
        view.pixel([-0.2 * d.cos(), -0.2 * d.sin(), 0.0]),
    );
    let flat = render::view(&Scene::of_body(&b), &look);
    let rise = |v: &View| {
        let (a, b) = (
            v.pixel([0.2 * d.cos(), 0.2 * d.sin(), 0.0]),
            v.pixel([-0.2 * d.cos(), -0.2 * d.sin(), 0.0]),
        );
        b[1] - a[1]
    };
    assert!(rise(&view) > rise(&flat) + 5.0, "{up:?} {down:?}");
    assert_ne!(
        render::picture(&scene, &look),
        render::picture(&Scene::of_body(&b), &look)
    );
}

fn data(page: &str) -> serde_json::Value {
    let start = page.find("id=\"replay-data\">").unwrap() + "id=\"replay-data\">".len();
    let end = start + page[start..].find("</script>").unwrap();
    serde_json::from_str(&page[start..end]).unwrap()
}

/// The page's viewer script (its last).
fn script(page: &str) -> &str {
    let s = page.rsplit("<script>").next().unwrap();
    &s[..s.find("</script>").unwrap()]
}

fn replayed(environment: Environment) -> Replay {
    let b = body("gecko");
    let robot = Phenotype {
        brain: Brain::Oscillators(reference_gait(b.joint_count())),
        body: b,
    };
    let settings = sim::Settings {
        duration: 1.0,
        environment,
        ..sim::Settings::default()
    };
    Replay::simulate("gecko".into(), &robot, &settings, 15.0, None)
}

#[test]
fn a_replay_page_holds_the_ground_the_physics_has() {
    let look = Look {
        size: 160,
        threads: 1,
        ..Look::default()
    };
    let e = rough();
    let terrain = Terrain::new(&e);
    let r = replayed(e);
    assert!(r.outcome.is_ok());
    let page = replay::page::html(&r, &look);
    let d = data(&page);
    let g = &d["ground"];
    assert_eq!(g["kind"], "rough");
    let step = g["step"].as_f64().unwrap();
    let origin: Vec<i64> = g["origin"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_i64().unwrap())
        .collect();
    let count: Vec<usize> = g["count"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_u64().unwrap() as usize)
        .collect();
    let h = g["h"].as_array().unwrap();
    assert_eq!(h.len(), count[0] * count[1]);
    let unit = d["unit"].as_f64().unwrap();
    for j in 0..count[1] {
        for i in 0..count[0] {
            let (x, y) = (
                (origin[0] + i as i64) as f64 * step,
                (origin[1] + j as i64) as f64 * step,
            );
            let stored = h[j * count[0] + i].as_i64().unwrap() as f64 * unit;
            assert!(
                (stored - terrain.height_at(x, y)).abs() <= unit / 2.0 + 1e-12,
                "({x}, {y}): {stored}"
            );
        }
    }
    // The samples cover the ground under every frame's camera.
    let film = Film::new(&r, &look);
    for k in 0..film.len() {
        let [x0, x1, y0, y1] = film.ground(k).grid;
        let per = g["per_pitch"].as_i64().unwrap();
        assert!(x0 * per >= origin[0] && y0 * per >= origin[1]);
        assert!(x1 * per < origin[0] + count[0] as i64);
        assert!(y1 * per < origin[1] + count[1] as i64);
    }

    // Steps carry their terraces, a slope its tilt; flat ground carries nothing, as before.
    let steps = on(Ground::Steps {
        height: 0.02,
        depth: 0.3,
    });
    let d = data(&replay::page::html(&replayed(steps), &look));
    let terraces = d["ground"]["terraces"].as_array().unwrap();
    assert!(!terraces.is_empty());
    for (t, want) in terraces.iter().zip(Terrain::new(&steps).terraces()) {
        let t: Vec<f64> = t
            .as_array()
            .unwrap()
            .iter()
            .map(|v| v.as_f64().unwrap())
            .collect();
        let want = [want.inner, want.outer, want.top];
        assert!(
            t.iter().zip(want).all(|(a, b)| (a - b).abs() < 1e-9),
            "{t:?}"
        );
    }
    let slope = on(Ground::Slope {
        angle: 15.0,
        direction: 0.0,
    });
    let d = data(&replay::page::html(&replayed(slope), &look));
    let tilt: Vec<f64> = d["ground"]["tilt"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    let want: Vec<f64> = floor::tilt(&slope)
        .unwrap()
        .iter()
        .flatten()
        .copied()
        .collect();
    assert!(
        tilt.iter().zip(&want).all(|(a, b)| (a - b).abs() < 1e-9),
        "{tilt:?}"
    );
    let flat = replay::page::html(&replayed(Environment::default()), &look);
    assert!(data(&flat).get("ground").is_none());
    // One viewer draws every ground: the flat page's script is the rough one's.
    assert_eq!(script(&flat), script(&page));
}

#[test]
fn every_ground_makes_a_gif_whose_first_frame_shows_it() {
    let look = Look {
        size: 120,
        threads: 2,
        ..Look::default()
    };
    let flat = Film::new(&replayed(Environment::default()), &look).picture(0);
    for e in [
        rough(),
        on(Ground::Steps {
            height: 0.03,
            depth: 0.2,
        }),
        on(Ground::Slope {
            angle: 25.0,
            direction: 90.0,
        }),
    ] {
        let r = replayed(e);
        let film = Film::new(&r, &look);
        assert_ne!(film.picture(0), flat, "{e:?}");
        let gif = replay::animation::gif(&film, look.threads);
        assert!(gif.starts_with(b"GIF89a"), "{e:?}");
    }
}

fn analysis(args: &[&str]) -> std::process::Output {
    Command::new(env!("CARGO_BIN_EXE_analysis"))
        .args(args)
        .output()
        .unwrap()
}

#[tokio::test]
async fn render_and_replay_of_a_genome_draw_its_configs_ground() {
    let db = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/data/schema1/tree.sqlite");
    let dataset = analysis::db::load_all(&[db]).await.unwrap();
    let gallery = analysis::gallery::load(&dataset).await.unwrap();
    let g = gallery
        .entries
        .iter()
        .map(|e| &e.stored)
        .find(|g| g.genotype.decode(&g.settings).is_ok())
        .expect("a robot that decodes");
    let dir = tempfile::tempdir().unwrap();
    let genome = dir.path().join("genome.json");
    std::fs::write(&genome, g.genotype.to_json()).unwrap();
    let config = |name: &str, environment: &str| {
        let path = dir.path().join(format!("{name}.toml"));
        std::fs::write(
            &path,
            format!("encoding = \"tree\"\nseed = 1\n[sim]\nduration = 1.0\n{environment}"),
        )
        .unwrap();
        path
    };
    let flat = config("flat", "");
    let steps = config(
        "steps",
        "[sim.environment]\nkind = \"steps\"\nheight = 0.03\ndepth = 0.15\n",
    );
    let rough = config(
        "rough",
        "[sim.environment]\nkind = \"rough\"\namplitude = 0.03\nwavelength = 0.3\nseed = 5\n",
    );
    let run = |args: &[&str]| {
        let o = analysis(args);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    let picture = |config: &Path, name: &str| {
        let out = dir.path().join(name);
        run(&[
            "render",
            "--genome",
            genome.to_str().unwrap(),
            "--config",
            config.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ]);
        std::fs::read(out).unwrap()
    };
    // The picture is the library's of the body in the config's environment, and not the flat one.
    let e = sim::EvaluationConfig::parse(&std::fs::read_to_string(&steps).unwrap()).unwrap();
    let b = g.genotype.decode(&e.decode_settings()).unwrap().body;
    let want = render::picture(
        &Scene::of_body_in(&b, &e.sim.environment),
        &Render::default(),
    );
    assert_eq!(picture(&steps, "steps.png"), want.to_png());
    assert_ne!(picture(&flat, "flat.png"), want.to_png());

    let out = dir.path().join("rough.html");
    run(&[
        "replay",
        "--genome",
        genome.to_str().unwrap(),
        "--config",
        rough.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
    ]);
    let d = data(&std::fs::read_to_string(&out).unwrap());
    assert_eq!(d["ground"]["kind"], "rough");
}
