//! The robots themselves: the gallery of the fittest with their replays, and the best robots' paths.

use super::super::assemble::{Contents, figure_item};
use super::super::{Item, Section};
use crate::dataset::Dataset;
use crate::error::{AnalysisError, Result};
use crate::format::{measured, number};
use crate::gallery::{Entry, Gallery, Place};
use crate::plots::{self, AnyFigure};
use crate::render::{self, Render, Scene};
use crate::traits::Trait;
use crate::trajectory::Trajectories;
use std::path::Path;

/// The replay page of each gallery robot by (run, id), relative to the report directory.
type ReplayPages = std::collections::BTreeMap<(usize, i64), String>;

/// The gallery and the trajectories, each when the options ask for it.
pub(in crate::report) fn sections(c: &mut Contents) -> Result<Vec<Section>> {
    let options = c.options;
    let mut sections = Vec::new();
    if let Some(gallery) = &options.gallery {
        sections.push(gallery_section(c, gallery)?);
    }
    if let Some(t) = &options.trajectories {
        sections.push(trajectories_section(c, t));
    }
    Ok(sections)
}

fn gallery_section(c: &mut Contents, gallery: &Gallery) -> Result<Section> {
    c.notes.extend(gallery.notes.iter().cloned());
    let pages = if c.options.replays {
        let (pages, notes) = write_replays(c.dataset, gallery, c.out, c.options.threads)?;
        c.notes.extend(notes);
        pages
    } else {
        ReplayPages::new()
    };
    c.replays.extend(pages.values().map(|rel| c.out.join(rel)));
    let dir = c.out.join("gallery");
    std::fs::create_dir_all(&dir).map_err(|source| AnalysisError::Write {
        path: dir.clone(),
        source,
    })?;
    let mut items = Vec::new();
    for e in &gallery.entries {
        let mut item = gallery_item(c, e, &dir)?;
        if let (Some(page), Item::Figure { links, .. }) = (pages.get(&(e.run, e.id)), &mut item) {
            links.push(("replay".to_string(), page.clone()));
        }
        items.push(item);
    }
    Ok(Section {
        id: "gallery",
        title: "Gallery".into(),
        intro: format!(
            "The fittest robot of every generation of every run, then the {} fittest of each run's last \
             complete generation, in their start pose (core yellow, bricks blue, joints red with their \
             hinge axes in black) on the ground the run evaluated it on, the first of a list of environments \
             (the grid is one cell wide); \"replay\" opens the robot's \
             evaluation simulated again, frame by frame.",
            crate::gallery::TOP_OF_LAST
        ),
        grid: true,
        items,
    })
}

/// One gallery robot's picture (PNG and SVG in `dir`) with its values.
fn gallery_item(c: &mut Contents, e: &Entry, dir: &Path) -> Result<Item> {
    const BALANCE: Trait = Trait::PAPER[5];
    let picture = Render {
        size: 240,
        ..Render::default()
    };
    let run = &c.dataset.runs[e.run];
    let stem = format!("run{}_g{}_id{}", e.run, e.generation, e.id);
    let ground = run.pictured_ground();
    // Flat ground keeps the rest pose its pictures always had (the start lift would move them a hair).
    let scene = if ground.is_default() {
        Scene::of_body(&e.body)
    } else {
        Scene::of_body_in(&e.body, &ground)
    };
    for ext in ["png", "svg"] {
        let path = dir.join(format!("{stem}.{ext}"));
        render::write_picture(&scene, &picture, &path)?;
        c.pictures.push(path);
    }
    let which = match e.place {
        Place::BestOf => "best".to_string(),
        Place::TopOfLast(k) => format!("no. {} of the last generation", k + 1),
    };
    let value = |t: Trait| {
        run.individual(e.id)
            .and_then(|i| i.get(t))
            .map_or("-".to_string(), measured)
    };
    Ok(figure_item(
        &format!("{}, generation {}, {which}", run.label(), e.generation),
        &format!(
            "id {}, {} modules; fitness {}, speed {} cm/s, balance {}",
            e.id,
            e.body.size(),
            value(Trait::FITNESS),
            value(Trait::SPEED),
            value(BALANCE)
        ),
        dir,
        &stem,
        c.out,
    ))
}

fn trajectories_section(c: &mut Contents, t: &Trajectories) -> Section {
    c.notes.extend(t.notes.iter().cloned());
    let lines = t
        .paths
        .iter()
        .enumerate()
        .map(|(k, p)| {
            let run = &c.dataset.runs[p.choice.run];
            let stored = p.stored_speed.map_or_else(|| "none".to_string(), number);
            plots::TrajectoryLine {
                label: format!(
                    "{}, generation {}, #{}: {} cm/s (stored {stored})",
                    run.label(),
                    p.choice.generation,
                    p.choice.id,
                    number(p.speed)
                ),
                colour: plots::TEN[k % plots::TEN.len()],
                points: p.points.iter().map(|q| (q[0], q[1])).collect(),
            }
        })
        .collect();
    let figure = AnyFigure::Trajectory(plots::TrajectoryFigure {
        title: "The core's path of the best robots".into(),
        lines,
    });
    let explanation = trajectories_caption(t);
    Section {
        id: "trajectories",
        title: "Trajectories".into(),
        intro: "Where the best robots go: paths on the ground, seen from above.".into(),
        grid: false,
        items: vec![c.figure(
            figure,
            "trajectories",
            "Trajectories of the best robots",
            &explanation,
        )],
    }
}

fn trajectories_caption(t: &Trajectories) -> String {
    let mut explanation = format!(
        "The core's x-y position at every pose sample of a new simulation of the fittest robot of each \
         run's last complete generation (the fittest {} of them when there are more runs), from its \
         stored genotype with its experiment's settings (on the first of a list of environments) and this \
         build's physics; the legend gives the speed of this simulation and the one stored for it there, \
         which differ only if the physics changed since.",
        crate::trajectory::MAX_ROBOTS
    );
    let differ = t
        .paths
        .iter()
        .filter(|p| p.stored_speed != Some(p.speed))
        .count();
    if !t.paths.is_empty() {
        explanation.push_str(&if differ == 0 {
            format!(" All {} speeds equal the stored ones.", t.paths.len())
        } else {
            format!(
                " {differ} of {} speeds differ from the stored ones: the physics changed since those \
                 runs.",
                t.paths.len()
            )
        });
    }
    for n in &t.notes {
        explanation.push(' ');
        explanation.push_str(n);
    }
    explanation
}

/// Simulates every robot of the gallery again (once each, on `threads` threads) and writes its replay page
/// into `out/replays/`; gives each page's path relative to `out` by (run, id), and a note for each robot
/// that cannot be replayed.
fn write_replays(
    dataset: &Dataset,
    gallery: &Gallery,
    out: &Path,
    threads: usize,
) -> Result<(ReplayPages, Vec<String>)> {
    let dir = out.join("replays");
    std::fs::create_dir_all(&dir).map_err(|source| AnalysisError::Write {
        path: dir.clone(),
        source,
    })?;
    let mut unique: Vec<&Entry> = Vec::new();
    for e in &gallery.entries {
        if !unique.iter().any(|u| (u.run, u.id) == (e.run, e.id)) {
            unique.push(e);
        }
    }
    let results = replay_in_parallel(dataset, &unique, &dir, threads);
    let mut pages = ReplayPages::new();
    let mut notes = Vec::new();
    for (run, id, written) in results {
        match written {
            Ok(page) => {
                pages.insert((run, id), page);
            }
            // A page that cannot be written is the report's failure, like any other file.
            Err(e @ AnalysisError::Write { .. }) => return Err(e),
            Err(e) => notes.push(format!("The gallery has no replay of individual {id}: {e}")),
        }
    }
    Ok((pages, notes))
}

/// Writes the replay page of each robot into `dir` on `threads` threads; gives (run, id, page or error).
fn replay_in_parallel(
    dataset: &Dataset,
    robots: &[&Entry],
    dir: &Path,
    threads: usize,
) -> Vec<(usize, i64, Result<String>)> {
    use crate::replay::{self, Look, Replay};
    let look = Look {
        threads: 1,
        ..Look::default()
    };
    let next = std::sync::atomic::AtomicUsize::new(0);
    std::thread::scope(|scope| {
        let workers: Vec<_> = (0..threads.clamp(1, robots.len().max(1)))
            .map(|_| {
                scope.spawn(|| {
                    let mut done = Vec::new();
                    loop {
                        let k = next.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
                        let Some(e) = robots.get(k) else { break done };
                        let name = format!("run{}_id{}.html", e.run, e.id);
                        let written = Replay::of_stored(
                            &e.stored,
                            &dataset.runs[e.run].source,
                            replay::DEFAULT_FPS,
                        )
                        .and_then(|r| replay::write(&r, &look, &dir.join(&name)))
                        .map(|()| format!("replays/{name}"));
                        done.push((e.run, e.id, written));
                    }
                })
            })
            .collect();
        workers
            .into_iter()
            .flat_map(|w| w.join().unwrap_or_default())
            .collect()
    })
}
