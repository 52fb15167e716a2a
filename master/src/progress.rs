//! Progress of a study (or of an experiment's runs) as a whole and of each run in flight: bars on a
//! terminal (hidden otherwise), one for the whole and one per run showing its generation's evaluations, and
//! the summary for the log line.

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::sync::Mutex;

/// Best and median fitness of a generation so far.
#[derive(Debug, Clone, Copy)]
pub struct Summary {
    /// Highest speed (cm/s), if any evaluation succeeded.
    pub best: Option<f64>,
    /// Median speed (cm/s).
    pub median: Option<f64>,
    /// Evaluations that failed.
    pub failed: usize,
}

/// Median of values (sorted copy); `None` when empty.
pub fn median(values: &[f64]) -> Option<f64> {
    if values.is_empty() {
        return None;
    }
    let mut v = values.to_vec();
    v.sort_by(f64::total_cmp);
    let n = v.len();
    Some(if n % 2 == 1 {
        v[n / 2]
    } else {
        (v[n / 2 - 1] + v[n / 2]) / 2.0
    })
}

/// The bars of a study, or of the runs of one experiment: the whole (generations evaluated out of all its
/// generations, with its ETA) above one bar per run in flight.
pub struct StudyProgress {
    multi: MultiProgress,
    bar: ProgressBar,
}

impl StudyProgress {
    /// A bar called `what` over `total` generations of which `done` are already evaluated.
    pub fn new(what: &str, total: u64, done: u64) -> StudyProgress {
        // stderr draws only when it is a terminal, so logs and CI stay clean.
        let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
        let bar = multi.add(ProgressBar::new(total));
        let template = format!(
            "{what} [{{bar:30}}] {{pos}}/{{len}} generations, {{elapsed}} so far, eta {{eta}} {{msg}}"
        );
        bar.set_style(
            ProgressStyle::with_template(&template)
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_position(done);
        // The ETA counts only what this invocation evaluates.
        bar.reset_eta();
        StudyProgress { multi, bar }
    }

    /// The bar of run `run` of `name` (an arm, or the experiment), which has `generations` generations;
    /// it goes when dropped.
    pub fn run(&self, name: &str, run: u32, generations: u32) -> RunProgress {
        let bar = self.multi.add(ProgressBar::new(0));
        bar.set_style(
            ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} eta {eta} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        let name = if name.is_empty() {
            format!("run {run}")
        } else {
            format!("{name} run {run}")
        };
        bar.set_prefix(name.clone());
        RunProgress {
            bar,
            name,
            generations,
        }
    }

    /// One more generation evaluated.
    pub fn generation_done(&self) {
        self.bar.inc(1);
    }

    /// Runs in flight, shown beside the whole.
    pub fn set_runs_in_flight(&self, runs: usize) {
        self.bar.set_message(format!("{runs} runs in flight"));
    }

    /// Seconds to the end at the rate so far.
    pub fn eta_seconds(&self) -> f64 {
        self.bar.eta().as_secs_f64()
    }

    /// Clears the bars.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// The bar of one run in flight: its current generation's evaluations.
pub struct RunProgress {
    bar: ProgressBar,
    name: String,
    generations: u32,
}

impl RunProgress {
    /// The run's bar set to `pending` evaluations of generation `generation`.
    pub fn generation(&self, generation: u32, pending: usize) -> GenerationProgress {
        self.bar.set_prefix(format!(
            "{} gen {generation}/{}",
            self.name,
            self.generations.saturating_sub(1)
        ));
        self.bar.set_length(pending as u64);
        self.bar.set_position(0);
        self.bar.reset_eta();
        self.bar.set_message("");
        GenerationProgress {
            bar: self.bar.clone(),
            summary: Mutex::new(Summary {
                best: None,
                median: None,
                failed: 0,
            }),
        }
    }
}

impl Drop for RunProgress {
    fn drop(&mut self) {
        self.bar.finish_and_clear();
    }
}

/// The progress of one generation, on its run's bar.
pub struct GenerationProgress {
    bar: ProgressBar,
    summary: Mutex<Summary>,
}

impl GenerationProgress {
    /// One more evaluation finished; `fitness` holds every successful speed of the generation so far.
    pub fn advance(&self, fitness: &[f64], failed: usize, workers_alive: usize) {
        let s = Summary {
            best: fitness.iter().copied().max_by(f64::total_cmp),
            median: median(fitness),
            failed,
        };
        *self.summary.lock().unwrap_or_else(|e| e.into_inner()) = s;
        self.bar.inc(1);
        let fmt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
        self.bar.set_message(format!(
            "{:.1} evals/s, best {} median {} cm/s, failed {failed}, workers {workers_alive}",
            self.bar.per_sec(),
            fmt(s.best),
            fmt(s.median)
        ));
    }

    /// The final summary.
    pub fn finish(self) -> Summary {
        *self.summary.lock().unwrap_or_else(|e| e.into_inner())
    }
}
