//! Progress of a generation (and of a whole study): bars on a terminal (hidden otherwise), and the summary for
//! the log line.

use indicatif::{MultiProgress, ProgressBar, ProgressDrawTarget, ProgressStyle};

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

/// The progress bar of one generation.
pub struct GenerationProgress {
    bar: ProgressBar,
    summary: std::cell::Cell<Summary>,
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

impl GenerationProgress {
    /// A bar for `pending` evaluations of generation `generation` of `generations` in run `run`, below the
    /// study's bar when there is one.
    pub fn new(
        run: u32,
        generation: u32,
        generations: u32,
        pending: usize,
        study: Option<&StudyProgress>,
    ) -> Self {
        // stderr draws only when it is a terminal, so logs and CI stay clean.
        let bar = ProgressBar::with_draw_target(Some(pending as u64), ProgressDrawTarget::stderr());
        let bar = match study {
            Some(s) => s.multi.add(bar),
            None => bar,
        };
        bar.set_style(
            ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} eta {eta} {msg}")
                .unwrap_or_else(|_| ProgressStyle::default_bar())
                .progress_chars("=> "),
        );
        bar.set_prefix(format!("run {run} gen {generation}/{}", generations - 1));
        GenerationProgress {
            bar,
            summary: std::cell::Cell::new(Summary {
                best: None,
                median: None,
                failed: 0,
            }),
        }
    }

    /// One more evaluation finished; `fitness` holds every successful speed of the generation so far.
    pub fn advance(&self, fitness: &[f64], failed: usize, workers_alive: usize) {
        let s = Summary {
            best: fitness.iter().copied().max_by(f64::total_cmp),
            median: median(fitness),
            failed,
        };
        self.summary.set(s);
        self.bar.inc(1);
        let fmt = |v: Option<f64>| v.map_or("-".to_string(), |v| format!("{v:.2}"));
        self.bar.set_message(format!(
            "{:.1} evals/s, best {} median {} cm/s, failed {failed}, workers {workers_alive}",
            self.bar.per_sec(),
            fmt(s.best),
            fmt(s.median)
        ));
    }

    /// Clears the bar and returns the final summary.
    pub fn finish(self) -> Summary {
        self.bar.finish_and_clear();
        self.summary.get()
    }
}

/// The bar of a whole study: generations evaluated out of all the study's generations, with its ETA.
pub struct StudyProgress {
    multi: MultiProgress,
    bar: ProgressBar,
}

impl StudyProgress {
    /// A bar over `total` generations of which `done` are already evaluated.
    pub fn new(total: u64, done: u64) -> StudyProgress {
        let multi = MultiProgress::with_draw_target(ProgressDrawTarget::stderr());
        let bar = multi.add(ProgressBar::new(total));
        bar.set_style(
            ProgressStyle::with_template(
                "study [{bar:30}] {pos}/{len} generations, {elapsed} so far, eta {eta} {msg}",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar.set_position(done);
        // The ETA counts only what this invocation evaluates.
        bar.reset_eta();
        StudyProgress { multi, bar }
    }

    /// One more generation evaluated.
    pub fn generation_done(&self) {
        self.bar.inc(1);
    }

    /// Seconds to the end of the study at the rate so far.
    pub fn eta_seconds(&self) -> f64 {
        self.bar.eta().as_secs_f64()
    }

    /// Clears the bars.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}
