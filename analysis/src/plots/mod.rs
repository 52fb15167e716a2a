//! Figures as PNG and SVG with plotters and an embedded font (no system font packages).
//!
//! Every figure is drawn by the same code into both backends. Undefined values are gaps, never NaN points.

mod axis;
mod bands;
mod histogram;
mod labels;
mod legend;
mod reaction_norms;
mod scatter;
mod trajectory;

pub use bands::{BandFigure, Line, Panel};
pub use histogram::{Histogram, HistogramPanel};
pub use reaction_norms::{NormPanel, ReactionNorms};
pub use scatter::{Label, Scatter};
pub use trajectory::{TEN, TrajectoryFigure, TrajectoryLine};

use crate::error::{AnalysisError, Result};
use plotters::coord::Shift;
use plotters::prelude::*;
use robot::EncodingKind;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

/// The font family every figure uses; registered from the embedded DejaVu Sans.
pub const FONT: &str = "sans-serif";

/// A figure that can draw itself on any plotters backend.
pub trait Figure {
    /// Width and height in pixels.
    fn size(&self) -> (u32, u32);

    /// Draws the figure on `root`, which is already filled white.
    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String>;
}

/// The files of one figure.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct FigureFiles {
    /// The PNG.
    pub png: PathBuf,
    /// The SVG.
    pub svg: PathBuf,
}

/// Registers the embedded font once; plotters panics when it draws text without one.
pub(crate) fn ensure_font() -> Result<(), String> {
    static REGISTERED: OnceLock<Result<(), String>> = OnceLock::new();
    REGISTERED
        .get_or_init(|| {
            plotters::style::register_font(FONT, FontStyle::Normal, dejavu::sans::regular())
                .map_err(|_| "the embedded DejaVu Sans font is invalid".to_string())?;
            plotters::style::register_font(FONT, FontStyle::Bold, dejavu::sans::bold())
                .map_err(|_| "the embedded DejaVu Sans Bold font is invalid".to_string())
        })
        .clone()
}

/// Draws `figure` to `<dir>/<stem>.png` and `<dir>/<stem>.svg`.
pub fn save(figure: &impl Figure, dir: &Path, stem: &str) -> Result<FigureFiles> {
    std::fs::create_dir_all(dir).map_err(|source| AnalysisError::Write {
        path: dir.to_path_buf(),
        source,
    })?;
    let png = dir.join(format!("{stem}.png"));
    let svg = dir.join(format!("{stem}.svg"));
    let fail = |path: &Path| {
        let path = path.to_path_buf();
        move |reason: String| AnalysisError::Plot { path, reason }
    };
    ensure_font().map_err(fail(&png))?;
    {
        let root = BitMapBackend::new(&png, figure.size()).into_drawing_area();
        root.fill(&WHITE).map_err(err).map_err(fail(&png))?;
        figure.draw(&root).map_err(fail(&png))?;
        root.present().map_err(err).map_err(fail(&png))?;
    }
    {
        let root = SVGBackend::new(&svg, figure.size()).into_drawing_area();
        root.fill(&WHITE).map_err(err).map_err(fail(&svg))?;
        figure.draw(&root).map_err(fail(&svg))?;
        root.present().map_err(err).map_err(fail(&svg))?;
    }
    Ok(FigureFiles { png, svg })
}

/// A plotters error as text.
pub(crate) fn err(e: impl std::fmt::Display) -> String {
    e.to_string()
}

/// The colour of an encoding: fixed for heredity's encodings (by their place in [`EncodingKind::ALL`]), so
/// that a report over one of them and a report over several agree; others follow in order of their position
/// among those present.
pub fn encoding_colour(encoding: &str, present: &[String]) -> RGBColor {
    let known = |name: &str| EncodingKind::ALL.iter().position(|k| k.name() == name);
    match known(encoding) {
        Some(i) => colour(i),
        None => {
            let others = present.iter().filter(|e| known(e).is_none());
            colour(EncodingKind::ALL.len() + others.take_while(|e| e.as_str() != encoding).count())
        }
    }
}

/// The `index`-th colour of the palette.
pub fn colour(index: usize) -> RGBColor {
    const PALETTE: [RGBColor; 6] = [
        RGBColor(31, 119, 180),
        RGBColor(230, 110, 20),
        RGBColor(44, 160, 44),
        RGBColor(200, 40, 50),
        RGBColor(148, 103, 189),
        RGBColor(120, 80, 60),
    ];
    PALETTE[index % PALETTE.len()]
}

/// Any of the figures, so that a list of them can be drawn on several threads.
#[derive(Debug, Clone)]
pub enum AnyFigure {
    /// A parent-offspring scatter plot.
    Scatter(Scatter),
    /// Lines with bands over generations.
    Bands(BandFigure),
    /// Histograms.
    Histogram(Histogram),
    /// Paths on the ground.
    Trajectory(TrajectoryFigure),
    /// Each robot's trait across environments.
    ReactionNorms(ReactionNorms),
}

impl Figure for AnyFigure {
    fn size(&self) -> (u32, u32) {
        match self {
            AnyFigure::Scatter(f) => f.size(),
            AnyFigure::Bands(f) => f.size(),
            AnyFigure::Histogram(f) => f.size(),
            AnyFigure::Trajectory(f) => f.size(),
            AnyFigure::ReactionNorms(f) => f.size(),
        }
    }

    fn draw<DB: DrawingBackend>(&self, root: &DrawingArea<DB, Shift>) -> Result<(), String> {
        match self {
            AnyFigure::Scatter(f) => f.draw(root),
            AnyFigure::Bands(f) => f.draw(root),
            AnyFigure::Histogram(f) => f.draw(root),
            AnyFigure::Trajectory(f) => f.draw(root),
            AnyFigure::ReactionNorms(f) => f.draw(root),
        }
    }
}

/// Draws every `(figure, stem)` into `dir`, on up to `threads` threads; returns the files in input order.
pub fn save_all(
    jobs: &[(AnyFigure, String)],
    dir: &Path,
    threads: usize,
) -> Result<Vec<FigureFiles>> {
    let threads = threads.clamp(1, jobs.len().max(1));
    let chunk = jobs.len().div_ceil(threads).max(1);
    let results: Vec<Result<Vec<FigureFiles>>> = std::thread::scope(|s| {
        let handles: Vec<_> = jobs
            .chunks(chunk)
            .map(|part| s.spawn(move || part.iter().map(|(f, stem)| save(f, dir, stem)).collect()))
            .collect();
        handles
            .into_iter()
            .map(|h| {
                h.join().unwrap_or_else(|_| {
                    Err(AnalysisError::Plot {
                        path: dir.to_path_buf(),
                        reason: "a drawing thread panicked".into(),
                    })
                })
            })
            .collect()
    });
    let mut files = Vec::with_capacity(jobs.len());
    for r in results {
        files.extend(r?);
    }
    Ok(files)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_paper_encodings_keep_their_colours() {
        let one = vec!["tree".to_string()];
        let all = vec![
            "cppn".to_string(),
            "lsystem".to_string(),
            "tree".to_string(),
            "x".to_string(),
        ];
        assert_eq!(encoding_colour("tree", &one), encoding_colour("tree", &all));
        assert_ne!(
            encoding_colour("tree", &all),
            encoding_colour("lsystem", &all)
        );
        assert_eq!(encoding_colour("hybrid", &all), colour(2));
        assert_eq!(encoding_colour("cppn", &all), colour(3));
        assert_eq!(encoding_colour("x", &all), colour(4));
    }
}
