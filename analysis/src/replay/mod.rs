//! Replays: a robot's evaluation simulated again with every rigid part's pose recorded ([`sim::record`]),
//! drawn frame by frame with the core's path on the ground and the time and speed in a corner, as an
//! animated GIF ([`animation`]) or one self-contained HTML page ([`page`]); the recomputed speed and
//! balance are checked against the stored ones bit for bit.

pub mod animation;
pub mod film;
pub mod page;

pub use film::Film;

use crate::db::{StoredGenotype, StoredOutcome};
use crate::error::{AnalysisError, Result};
use crate::render::draw::write_atomically;
use robot::Phenotype;
use std::path::{Path, PathBuf};

/// Frames per second of a replay unless asked otherwise.
pub const DEFAULT_FPS: f64 = 15.0;

/// A re-simulated evaluation with its recorded frames.
#[derive(Debug, Clone)]
pub struct Replay {
    /// What is replayed, for people ("individual 240 of runs/quick-tree.sqlite").
    pub title: String,
    /// The frames and the boxes they move.
    pub recording: sim::Recording,
    /// What the simulation gave this time.
    pub outcome: std::result::Result<sim::Evaluation, sim::SimFailure>,
    /// What the database holds for it (none for a body or genome file).
    pub stored: Option<StoredOutcome>,
    /// The frame rate asked for.
    pub fps: f64,
    /// The evaluation time (s).
    pub duration: f64,
    /// Where it was evaluated: the ground drawn under it.
    pub environment: sim::Environment,
}

/// Whether a replayed trait equals the stored one.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Comparison {
    /// The trait's name.
    pub name: &'static str,
    /// The stored value.
    pub stored: Option<f64>,
    /// The value of the replay.
    pub replayed: Option<f64>,
}

impl Comparison {
    /// Both values are there and equal bit for bit.
    pub fn same(&self) -> bool {
        matches!((self.stored, self.replayed), (Some(a), Some(b)) if a.to_bits() == b.to_bits())
    }
}

/// What a replay says about the stored evaluation.
#[derive(Debug, Clone, PartialEq)]
pub enum Verdict {
    /// Speed and balance equal the stored ones bit for bit.
    Reproduced,
    /// They differ, or one of the two evaluations failed and the other did not.
    Differs,
    /// Nothing is stored to compare with (a body or genome file).
    NothingStored,
    /// The stored evaluation failed, for this reason: the gait is missing.
    StoredFailure(String),
}

impl Verdict {
    /// A short name for scripts (the HTML page's `data-verdict`).
    pub fn code(&self) -> &'static str {
        match self {
            Verdict::Reproduced => "reproduced",
            Verdict::Differs => "differs",
            Verdict::NothingStored => "nothing-stored",
            Verdict::StoredFailure(_) => "stored-failure",
        }
    }
}

/// The traits a replay checks.
const CHECKED: [&str; 2] = ["speed", "balance"];

impl Replay {
    /// Simulates `phenotype` with `settings` again, recording `fps` frames a second.
    pub fn simulate(
        title: String,
        phenotype: &Phenotype,
        settings: &sim::Settings,
        fps: f64,
        stored: Option<StoredOutcome>,
    ) -> Replay {
        // Frames come from physics steps, so there are at most as many as steps.
        let fps = fps.min(1.0 / settings.timestep);
        let recorded = sim::record(phenotype, settings, fps);
        Replay {
            title,
            recording: recorded.recording,
            outcome: recorded.outcome,
            stored,
            fps,
            duration: settings.duration,
            environment: settings.environment,
        }
    }

    /// Replays stored individual `g` with its experiment's settings (in a list of environments, in the one
    /// it was chosen in, against its stored evaluation there). A pending individual has nothing to
    /// replay against and is refused; one whose evaluation failed is replayed as far as it goes (its start
    /// pose, at least) with the failure stated.
    pub fn of_stored(g: &StoredGenotype, source: &Path, fps: f64) -> Result<Replay> {
        if g.outcome == StoredOutcome::Pending {
            return Err(AnalysisError::Replay {
                id: g.id,
                reason:
                    "it is not evaluated yet (pending), so there is no stored evaluation to replay"
                        .into(),
            });
        }
        let phenotype = g.phenotype()?;
        let title = format!(
            "individual {} (generation {}) of {}{}",
            g.id,
            g.generation,
            source.display(),
            g.environment_label()
        );
        Ok(Replay::simulate(
            title,
            &phenotype,
            &g.sim,
            fps,
            Some(g.outcome.clone()),
        ))
    }

    /// Speed and balance, stored and replayed.
    pub fn comparisons(&self) -> Vec<Comparison> {
        CHECKED
            .iter()
            .map(|&name| Comparison {
                name,
                stored: self.stored.as_ref().and_then(|s| s.value(name)),
                replayed: self.outcome.as_ref().ok().map(|e| match name {
                    "speed" => e.traits.speed,
                    _ => e.traits.balance,
                }),
            })
            .collect()
    }

    /// What the replay says about the stored evaluation.
    pub fn verdict(&self) -> Verdict {
        match &self.stored {
            None | Some(StoredOutcome::Pending) => Verdict::NothingStored,
            Some(StoredOutcome::Failed(reason)) => Verdict::StoredFailure(reason.clone()),
            Some(StoredOutcome::Evaluated(_)) => {
                if self.comparisons().iter().all(Comparison::same) {
                    Verdict::Reproduced
                } else {
                    Verdict::Differs
                }
            }
        }
    }

    /// What the replay found, line by line (printed by the command and shown on the page).
    pub fn summary(&self) -> Vec<String> {
        let mut lines = vec![format!("Replay of {}.", self.title)];
        match &self.outcome {
            Ok(e) => lines.push(format!(
                "Simulated again for {} s: speed {} cm/s, balance {}.",
                self.duration, e.traits.speed, e.traits.balance
            )),
            Err(f) => lines.push(format!("Simulated again: the evaluation failed: {f}.")),
        }
        let verdict = self.verdict();
        if matches!(verdict, Verdict::Reproduced | Verdict::Differs) {
            for c in self.comparisons() {
                let show = |v: Option<f64>| v.map_or("none".to_string(), |x| x.to_string());
                lines.push(format!(
                    "{}: stored {}, replayed {}: {}.",
                    c.name,
                    show(c.stored),
                    show(c.replayed),
                    if c.same() {
                        "equal bit for bit"
                    } else {
                        "DIFFERENT"
                    }
                ));
            }
        }
        lines.push(match verdict {
            Verdict::Reproduced => {
                "The replay reproduces the stored speed and balance bit for bit.".to_string()
            }
            Verdict::Differs => "The replay does NOT reproduce the stored traits: another binary or CPU \
                                 architecture evaluated this robot, or the simulator changed."
                .to_string(),
            Verdict::NothingStored => "Nothing is stored to compare the replay with.".to_string(),
            Verdict::StoredFailure(reason) => match &self.outcome {
                Err(_) => format!(
                    "The stored evaluation failed ({reason}): the gait is missing; the replay shows the \
                     body{}.",
                    if self.recording.frames.len() > 1 {
                        " as far as its simulation went"
                    } else {
                        " in its start pose"
                    }
                ),
                Ok(_) => format!(
                    "The stored evaluation failed ({reason}), but this simulation ran to the end: the \
                     replay shows a gait the stored evaluation does not have."
                ),
            },
        });
        lines
    }
}

/// A replay file format.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Format {
    /// An animated GIF.
    Gif,
    /// One self-contained HTML page with a canvas viewer.
    Html,
}

impl Format {
    /// The format a file name asks for, by its extension.
    pub fn of_path(path: &Path) -> Option<Format> {
        match path.extension()?.to_str()?.to_ascii_lowercase().as_str() {
            "gif" => Some(Format::Gif),
            "html" | "htm" => Some(Format::Html),
            _ => None,
        }
    }
}

/// How replay files are drawn.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Look {
    /// Where the robot is seen from (the HTML viewer starts there and can orbit).
    pub camera: crate::render::Camera,
    /// Width and height in pixels.
    pub size: u32,
    /// Threads that draw GIF frames.
    pub threads: usize,
}

impl Default for Look {
    fn default() -> Self {
        Look {
            camera: crate::render::Camera::default(),
            size: 400,
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
        }
    }
}

/// Writes `replay` to `path` as a GIF or an HTML page (by its extension), whole or not at all.
pub fn write(replay: &Replay, look: &Look, path: &Path) -> Result<()> {
    let bytes = match Format::of_path(path) {
        Some(Format::Gif) => animation::gif(&Film::new(replay, look), look.threads),
        Some(Format::Html) => page::html(replay, look).into_bytes(),
        None => {
            return Err(AnalysisError::BadInput {
                path: path.to_path_buf(),
                reason: "cannot tell the replay format: the name must end in .gif or .html".into(),
            });
        }
    };
    write_atomically(path, &bytes).map_err(|source| AnalysisError::Write {
        path: PathBuf::from(path),
        source,
    })
}
