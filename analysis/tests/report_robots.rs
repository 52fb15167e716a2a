//! The report's robots: the first-generation scatter plots name their true extremes and show their pictures,
//! and the trajectory plot draws the best robots' paths, simulated again, from where they start to where
//! their speed takes them; `--no-gallery` and `--no-trajectories` leave them out.

mod common;

use analysis::dataset::Status;
use analysis::study::extremes::{End, extremes};
use analysis::{Dataset, Trait};
use std::path::{Path, PathBuf};
use std::process::Command;

fn schema1(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/data/schema1/{name}.sqlite"))
}

async fn both() -> Dataset {
    analysis::db::load_all(&[schema1("tree"), schema1("lsystem")])
        .await
        .unwrap()
}

/// (run, id, midparent, offspring) of every complete generation-1 pair of `encoding`, computed here from
/// the individuals and their parents.
fn pairs(dataset: &Dataset, encoding: &str, t: Trait) -> Vec<(usize, i64, f64, f64)> {
    let mut out = Vec::new();
    for (r, run) in dataset.runs.iter().enumerate() {
        if run.encoding != encoding || run.complete_generations() < 2 {
            continue;
        }
        for child in &run.generations[1] {
            let Some(v) = child.get(t) else { continue };
            let parents: Option<Vec<f64>> = child
                .parents
                .iter()
                .map(|&p| run.individual(p).and_then(|p| p.get(t)))
                .collect();
            if let Some(p) = parents.filter(|p| !p.is_empty()) {
                out.push((r, child.id, p.iter().sum::<f64>() / p.len() as f64, v));
            }
        }
    }
    out
}

#[tokio::test]
async fn the_scatter_labels_name_the_true_extremes() {
    let dataset = both().await;
    let mut checked = 0;
    for encoding in dataset.encodings() {
        for t in dataset.traits_present() {
            let all = pairs(&dataset, &encoding, t);
            let labelled = extremes(&dataset, &encoding, t, 1);
            assert!(!all.is_empty());
            for end in End::ALL {
                let value = |p: &(usize, i64, f64, f64)| match end {
                    End::HighestOffspring | End::LowestOffspring => p.3,
                    _ => p.2,
                };
                let best = match end {
                    End::HighestOffspring | End::HighestMidparent => {
                        all.iter().map(value).fold(f64::NEG_INFINITY, f64::max)
                    }
                    _ => all.iter().map(value).fold(f64::INFINITY, f64::min),
                };
                // Ties go to the earlier run, then the lower id.
                let first = all
                    .iter()
                    .filter(|p| value(p) == best)
                    .min_by_key(|p| (p.0, p.1))
                    .unwrap();
                let chosen: Vec<_> = labelled.iter().filter(|e| e.ends.contains(&end)).collect();
                assert_eq!(chosen.len(), 1, "{encoding} {t} {end:?}");
                let e = chosen[0];
                assert_eq!((e.run, e.id), (first.0, first.1), "{encoding} {t} {end:?}");
                assert_eq!(
                    match end {
                        End::HighestOffspring | End::LowestOffspring => e.offspring,
                        _ => e.midparent,
                    },
                    best
                );
                checked += 1;
            }
            // Each labelled offspring once.
            let mut ids: Vec<_> = labelled.iter().map(|e| (e.run, e.id)).collect();
            ids.dedup();
            assert_eq!(ids.len(), labelled.len());
        }
    }
    assert!(checked > 40);

    // The report names them on the plots and shows their pictures with their values.
    let traits = vec![Trait::SPEED, Trait::SIZE];
    let ids = analysis::study::extremes::first_generation_ids(&dataset, &traits);
    let bodies = analysis::robots::Bodies::load(&dataset, &ids)
        .await
        .unwrap();
    let dir = tempfile::tempdir().unwrap();
    let options = analysis::report::ReportOptions {
        traits: Some(traits.clone()),
        bodies: Some(bodies),
        ..analysis::report::ReportOptions::default()
    };
    let summary = analysis::report::write_report(&dataset, dir.path(), &options).unwrap();
    let index = std::fs::read_to_string(&summary.index).unwrap();
    for encoding in dataset.encodings() {
        for &t in &traits {
            let svg = std::fs::read_to_string(
                dir.path()
                    .join(format!("figures/scatter_{encoding}_{}.svg", t.name())),
            )
            .unwrap();
            let labelled = extremes(&dataset, &encoding, t, 1);
            let named = svg.matches("fill=\"#141414\">\n#").count();
            assert_eq!(named, labelled.len(), "{encoding} {t}: labels on the plot");
            for e in labelled {
                assert!(
                    svg.contains(&format!(">\n#{}\n</text>", e.id)),
                    "{encoding} {t}: #{} not on the plot",
                    e.id
                );
                let picture = format!("extremes/run{}_id{}.png", e.run, e.id);
                assert!(index.contains(&picture), "{picture} not shown");
                assert!(dir.path().join(&picture).is_file());
                assert!(
                    index.contains(&format!("#{} ({})", e.id, dataset.runs[e.run].label())),
                    "the caption of #{}",
                    e.id
                );
            }
        }
    }
    assert!(!summary.pictures.is_empty());
    assert!(summary.pictures.iter().all(|p| p.is_file()));
}

#[tokio::test]
async fn the_trajectories_start_at_the_robots_start_and_end_where_their_speed_takes_them() {
    let dataset = both().await;
    let t = analysis::trajectory::load(&dataset, 2).await.unwrap();
    assert!(t.notes.is_empty(), "{:?}", t.notes);
    // The fittest of each run's last complete generation, fittest first.
    assert_eq!(t.paths.len(), dataset.runs.len());
    for p in &t.paths {
        let run = &dataset.runs[p.choice.run];
        let last = run.complete_generations() - 1;
        assert_eq!(p.choice.generation as usize, last);
        let top = run.generations[last]
            .iter()
            .filter_map(|i| i.get(Trait::FITNESS))
            .fold(f64::NEG_INFINITY, f64::max);
        assert_eq!(
            run.individual(p.choice.id).unwrap().get(Trait::FITNESS),
            Some(top)
        );
        assert!(run.individual(p.choice.id).unwrap().status == Status::Ok);
    }
    assert!(
        t.paths
            .windows(2)
            .all(|w| w[0].choice.fitness >= w[1].choice.fitness)
    );

    let ids: Vec<i64> = t.paths.iter().map(|p| p.choice.id).collect();
    for p in &t.paths {
        let run = &dataset.runs[p.choice.run];
        let db = analysis::db::Database::open(&run.source).await.unwrap();
        let g = analysis::db::stored_genotype(&db, p.choice.id)
            .await
            .unwrap();
        db.close().await;
        // The core starts in its cell at the origin of the grid, which is where the path starts.
        let first = p.points[0];
        assert!(
            first[0].abs() < 1e-9 && first[1].abs() < 1e-9,
            "#{} starts at {first:?}",
            p.choice.id
        );
        // The same start as a simulation of its own, and the path ends where the speed says.
        let own = g.simulate(true).unwrap().unwrap();
        let start = own.trajectory[0].position;
        assert_eq!([start[0], start[1]], first);
        assert_eq!(own.traits.speed, p.speed, "#{}", p.choice.id);
        let last = p.points.last().unwrap();
        let distance = ((last[0] - first[0]).powi(2) + (last[1] - first[1]).powi(2)).sqrt();
        let duration = g.sim.duration;
        assert!(
            (100.0 * distance / duration - p.speed).abs() <= 1e-9 * p.speed.max(1.0),
            "#{}: {} cm over {duration} s against {} cm/s",
            p.choice.id,
            100.0 * distance,
            p.speed
        );
        // Sampled at PATH_RATE, both ends included.
        let expected = (duration * analysis::trajectory::PATH_RATE).round() as usize + 1;
        assert_eq!(p.points.len(), expected);
        assert_eq!(
            own.trajectory.last().unwrap().position[0],
            g.simulate(true)
                .unwrap()
                .unwrap()
                .trajectory
                .last()
                .unwrap()
                .position[0],
            "determinism"
        );
    }
    assert_eq!(ids.len(), 4);

    // The report draws them: one line per path, listed in the legend.
    let dir = tempfile::tempdir().unwrap();
    let options = analysis::report::ReportOptions {
        traits: Some(vec![Trait::SPEED]),
        trajectories: Some(t.clone()),
        ..analysis::report::ReportOptions::default()
    };
    let summary = analysis::report::write_report(&dataset, dir.path(), &options).unwrap();
    let index = std::fs::read_to_string(&summary.index).unwrap();
    assert!(index.contains("figures/trajectories.png"));
    let svg = std::fs::read_to_string(dir.path().join("figures/trajectories.svg")).unwrap();
    for p in &t.paths {
        assert!(
            svg.contains(&format!("#{}: ", p.choice.id)),
            "#{} not in the legend",
            p.choice.id
        );
    }
    assert!(dir.path().join("figures/trajectories.png").is_file());
}

#[tokio::test]
async fn a_robot_that_cannot_be_simulated_again_is_left_out_with_a_note() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("synthetic.sqlite");
    let spec = common::synthetic::Spec {
        generations: 2,
        population: 6,
        ..common::synthetic::Spec::tree(2)
    };
    common::synthetic::write_database(&db, &[spec]).await;
    let dataset = analysis::db::load_all(std::slice::from_ref(&db))
        .await
        .unwrap();
    let t = analysis::trajectory::load(&dataset, 2).await.unwrap();
    assert!(t.paths.is_empty());
    assert_eq!(t.notes.len(), 2, "{:?}", t.notes);
    assert!(
        t.notes
            .iter()
            .all(|n| n.contains("leave out") && n.contains("cannot be decoded")),
        "{:?}",
        t.notes
    );
    let options = analysis::report::ReportOptions {
        traits: Some(vec![Trait::SPEED]),
        trajectories: Some(t),
        ..analysis::report::ReportOptions::default()
    };
    let out = dir.path().join("report");
    let summary = analysis::report::write_report(&dataset, &out, &options).unwrap();
    let index = std::fs::read_to_string(&summary.index).unwrap();
    assert!(index.contains("leave out"), "the note is in the report");
}

#[test]
fn no_gallery_and_no_trajectories_leave_the_robots_out() {
    let db = schema1("tree");
    let dir = tempfile::tempdir().unwrap();
    let report = |out: &Path, flags: &[&str]| {
        let mut args = vec![
            "report",
            "--db",
            db.to_str().unwrap(),
            "--trait",
            "speed",
            "--bootstrap",
            "50",
            "--out",
            out.to_str().unwrap(),
        ];
        args.extend_from_slice(flags);
        let o = Command::new(env!("CARGO_BIN_EXE_analysis"))
            .args(&args)
            .output()
            .unwrap();
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        std::fs::read_to_string(out.join("index.html")).unwrap()
    };
    let all = report(&dir.path().join("all"), &[]);
    assert!(all.contains("figures/trajectories.png") && all.contains("extremes/"));
    assert!(dir.path().join("all/figures/trajectories.png").is_file());
    let no_paths = report(&dir.path().join("no-paths"), &["--no-trajectories"]);
    assert!(!no_paths.contains("trajectories.png") && no_paths.contains("extremes/"));
    assert!(
        !dir.path()
            .join("no-paths/figures/trajectories.png")
            .exists()
    );
    let none = report(&dir.path().join("none"), &["--no-gallery"]);
    assert!(
        !none.contains("trajectories.png")
            && !none.contains("extremes/")
            && !none.contains("gallery/")
    );
    assert!(!dir.path().join("none/extremes").exists());
}
