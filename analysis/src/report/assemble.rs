//! Computes every analysis over a data set and writes the report directory: [`write_report`] builds the
//! sections (`sections/`) through [`Contents`], which collects the tables, figures and notes they produce,
//! then writes every file.

use super::analyses::Heritabilities;
use super::provenance::ConfigFile;
use super::sections::{
    bookkeeping, dynamics, environments, estimators, first_generation, robots, summary,
};
use super::{Item, Section, html, markdown, relative};
use crate::dataset::Dataset;
use crate::error::{AnalysisError, Result};
use crate::gallery::Gallery;
use crate::plots::{self, AnyFigure, FigureFiles};
use crate::robots::Bodies;
use crate::stats::bootstrap::BootstrapConfig;
use crate::table::{Table, write_file};
use crate::traits::Trait;
use crate::trajectory::Trajectories;
use std::path::{Path, PathBuf};

/// What the report covers and how.
#[derive(Debug, Clone)]
pub struct ReportOptions {
    /// Traits to analyse; `None` for every trait with values (fitness left out when it equals speed).
    pub traits: Option<Vec<Trait>>,
    /// Axes of the overall trait space.
    pub space: Vec<Trait>,
    /// Bootstrap of the heritability intervals.
    pub bootstrap: BootstrapConfig,
    /// Threads that draw figures.
    pub threads: usize,
    /// Robots to draw in the gallery section (none: no gallery).
    pub gallery: Option<Gallery>,
    /// Bodies of the labelled points of the first-generation scatter plots, drawn beside them (none: the
    /// points are labelled without pictures); see [`crate::study::extremes::first_generation_ids`].
    pub bodies: Option<Bodies>,
    /// The best robots' paths, simulated again (none: no trajectory section).
    pub trajectories: Option<Trajectories>,
    /// Whether every gallery robot gets a replay page (`replays/`), simulated on `threads` threads.
    pub replays: bool,
    /// Whether the runs were read from a published dataset rather than their databases.
    pub published: bool,
}

impl Default for ReportOptions {
    fn default() -> Self {
        ReportOptions {
            traits: None,
            space: Trait::PAPER.to_vec(),
            bootstrap: BootstrapConfig::default(),
            threads: std::thread::available_parallelism().map_or(1, |n| n.get()),
            gallery: None,
            bodies: None,
            trajectories: None,
            replays: true,
            published: false,
        }
    }
}

/// What a report wrote.
#[derive(Debug, Clone, PartialEq)]
pub struct ReportSummary {
    /// `index.html`.
    pub index: PathBuf,
    /// `report.md`.
    pub markdown: PathBuf,
    /// Every table file (Markdown and CSV) and every config file.
    pub tables: Vec<PathBuf>,
    /// Every figure.
    pub figures: Vec<FigureFiles>,
    /// Every gallery picture (PNG and SVG).
    pub pictures: Vec<PathBuf>,
    /// Every replay page of the gallery.
    pub replays: Vec<PathBuf>,
    /// Notes about the data (runs still being written, traits left out).
    pub notes: Vec<String>,
}

/// Every trait with values, with fitness left out when it equals speed everywhere (and a note saying so).
pub fn default_traits(dataset: &Dataset) -> (Vec<Trait>, Option<String>) {
    let mut t = dataset.traits_present();
    if dataset.fitness_is_speed() && t.contains(&Trait::SPEED) && t.contains(&Trait::FITNESS) {
        t.retain(|&x| x != Trait::FITNESS);
        let note = "Every run selected on speed, so fitness is shown once, as speed.";
        return (t, Some(note.to_string()));
    }
    (t, None)
}

/// A file stem made of letters, digits, '-' and '_' only.
pub(crate) fn stem(parts: &[&str]) -> String {
    parts
        .iter()
        .map(|p| {
            p.chars()
                .map(|c| {
                    if c.is_ascii_alphanumeric() || c == '-' {
                        c.to_ascii_lowercase()
                    } else {
                        '_'
                    }
                })
                .collect::<String>()
        })
        .collect::<Vec<_>>()
        .join("_")
}

/// Computes every analysis of `dataset` and writes the report into `out`.
pub fn write_report(
    dataset: &Dataset,
    out: &Path,
    options: &ReportOptions,
) -> Result<ReportSummary> {
    check_analysable(dataset)?;
    let mut c = Contents::new(dataset, out, options);
    let h = Heritabilities::compute(&mut c);
    let mut sections = summary::sections(&mut c, &h);
    sections.extend(first_generation::sections(&mut c, &h)?);
    sections.extend(estimators::sections(&mut c, &h));
    sections.extend(environments::sections(&mut c));
    sections.extend(dynamics::sections(&mut c));
    sections.extend(robots::sections(&mut c)?);
    let (appendix, configs) = bookkeeping::sections(&mut c);
    sections.extend(appendix);
    c.write(&sections, &configs)
}

fn check_analysable(dataset: &Dataset) -> Result<()> {
    if dataset.runs.is_empty() {
        return Err(AnalysisError::NoData(
            "the databases hold no experiment runs".into(),
        ));
    }
    if dataset.runs.iter().all(|r| r.complete_generations() == 0) {
        return Err(AnalysisError::NoData(
            "no run has a completely evaluated generation yet".into(),
        ));
    }
    Ok(())
}

/// What the sections produce as they are built: the tables and figures to write, the pictures and replay
/// pages already written, and the notes about the data.
pub(super) struct Contents<'a> {
    pub(super) dataset: &'a Dataset,
    pub(super) options: &'a ReportOptions,
    /// The report directory.
    pub(super) out: &'a Path,
    /// The traits analysed.
    pub(super) traits: Vec<Trait>,
    pub(super) encodings: Vec<String>,
    /// Each table shown, with the wider table whose CSV is written in its place.
    tables: Vec<(Table, Option<Table>)>,
    /// Each figure with its file stem in `figures/`.
    figures: Vec<(AnyFigure, String)>,
    pub(super) pictures: Vec<PathBuf>,
    pub(super) replays: Vec<PathBuf>,
    pub(super) notes: Vec<String>,
}

impl<'a> Contents<'a> {
    fn new(dataset: &'a Dataset, out: &'a Path, options: &'a ReportOptions) -> Self {
        let mut notes = bookkeeping::data_notes(dataset);
        let traits = match &options.traits {
            Some(t) => t.clone(),
            None => {
                let (t, note) = default_traits(dataset);
                notes.extend(note);
                t
            }
        };
        Contents {
            dataset,
            options,
            out,
            traits,
            encodings: dataset.encodings(),
            tables: Vec::new(),
            figures: Vec::new(),
            pictures: Vec::new(),
            replays: Vec::new(),
            notes,
        }
    }

    /// The colour of an encoding in every figure.
    pub(super) fn colour(&self, encoding: &str) -> plotters::style::RGBColor {
        plots::encoding_colour(encoding, &self.encodings)
    }

    /// Shows `shown` (folded in HTML when `folded`), written as Markdown and as CSV, the CSV from `full`
    /// when given.
    pub(super) fn table(
        &mut self,
        shown: Table,
        full: Option<Table>,
        explanation: &str,
        folded: bool,
    ) -> Item {
        let item = Item::Table {
            explanation: explanation.to_string(),
            md: format!("tables/{}.md", shown.name),
            csv: format!("tables/{}.csv", shown.name),
            folded,
            shown: shown.clone(),
        };
        self.tables.push((shown, full));
        item
    }

    /// Shows `figure`, drawn into `figures/` as `stem`.png and `stem`.svg.
    pub(super) fn figure(
        &mut self,
        figure: AnyFigure,
        stem: &str,
        title: &str,
        explanation: &str,
    ) -> Item {
        self.figures.push((figure, stem.to_string()));
        figure_item(
            title,
            explanation,
            &self.out.join("figures"),
            stem,
            self.out,
        )
    }

    /// Writes the tables, the configs, the figures, `index.html` and `report.md`.
    fn write(self, sections: &[Section], configs: &[ConfigFile]) -> Result<ReportSummary> {
        let mut table_files = Vec::new();
        for (shown, full) in &self.tables {
            let (md, csv) = shown.write(&self.out.join("tables"))?;
            if let Some(full) = full {
                write_file(&csv, &full.to_csv())?;
            }
            table_files.extend([md, csv]);
        }
        for c in configs {
            table_files.push(write_config(self.out, c)?);
        }
        let figure_files = plots::save_all(
            &self.figures,
            &self.out.join("figures"),
            self.options.threads,
        )?;
        let title = "Heritability report";
        let lead = self.preface();
        let index = self.out.join("index.html");
        let md = self.out.join("report.md");
        write_file(&index, &html::render(title, &lead, &self.notes, sections))?;
        write_file(&md, &markdown::render(title, &lead, &self.notes, sections))?;
        Ok(ReportSummary {
            index,
            markdown: md,
            tables: table_files,
            figures: figure_files,
            pictures: self.pictures,
            replays: self.replays,
            notes: self.notes,
        })
    }

    /// "20 runs from 2 databases; encodings: …; 13 traits, the paper's 6 first."
    fn preface(&self) -> String {
        let mut sources: Vec<_> = self.dataset.runs.iter().map(|r| &r.source).collect();
        sources.sort();
        sources.dedup();
        let plural = |n: usize, what: &str| format!("{n} {what}{}", if n == 1 { "" } else { "s" });
        let paper = self
            .traits
            .iter()
            .filter(|t| Trait::PAPER.contains(t))
            .count();
        format!(
            "{} from {}; encodings: {}; {}, the paper's {paper} first.",
            plural(self.dataset.runs.len(), "run"),
            plural(sources.len(), "database"),
            self.encodings.join(", "),
            plural(self.traits.len(), "trait"),
        )
    }
}

/// Writes a run's config beside the report; gives its path.
fn write_config(out: &Path, config: &ConfigFile) -> Result<PathBuf> {
    let path = out.join(&config.path);
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir).map_err(|source| AnalysisError::Write {
            path: dir.to_path_buf(),
            source,
        })?;
    }
    write_file(&path, &config.text)?;
    Ok(path)
}

/// A figure whose files are `dir/stem`.png and .svg, shown with its title and explanation.
pub(super) fn figure_item(
    title: &str,
    explanation: &str,
    dir: &Path,
    stem: &str,
    out: &Path,
) -> Item {
    let files = FigureFiles {
        png: dir.join(format!("{stem}.png")),
        svg: dir.join(format!("{stem}.svg")),
    };
    let (png, svg) = relative(&files, out);
    Item::Figure {
        title: title.to_string(),
        explanation: explanation.to_string(),
        png,
        svg,
        pictures: Vec::new(),
        links: Vec::new(),
    }
}
