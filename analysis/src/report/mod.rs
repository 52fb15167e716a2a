//! The report: every table (Markdown and CSV) and figure (PNG and SVG), with `report.md` and `index.html`
//! that show each with one line of explanation.

mod analyses;
mod assemble;
mod databases;
mod html;
mod markdown;
mod provenance;
mod sections;

pub(crate) use assemble::stem;
pub use assemble::{ReportOptions, ReportSummary, default_traits, write_report};
pub use databases::{ReportRequest, Written, report_databases, report_profiles, report_published};

use crate::plots::FigureFiles;
use crate::table::Table;

/// One thing shown in the report.
#[derive(Debug, Clone)]
pub enum Item {
    /// A table, with the table whose CSV is written when it differs (more columns).
    Table {
        /// The table shown.
        shown: Table,
        /// What it says, in one line.
        explanation: String,
        /// Path of its Markdown file, relative to the report directory.
        md: String,
        /// Path of its CSV file, relative to the report directory.
        csv: String,
        /// Whether to show it folded in HTML (long tables).
        folded: bool,
    },
    /// A figure.
    Figure {
        /// Short title.
        title: String,
        /// What it shows, in one line.
        explanation: String,
        /// Path of the PNG, relative to the report directory.
        png: String,
        /// Path of the SVG, relative to the report directory.
        svg: String,
        /// Robot pictures shown with it (the labelled points of a scatter plot).
        pictures: Vec<Thumbnail>,
        /// More links shown after the SVG's (label, path relative to the report directory).
        links: Vec<(String, String)>,
    },
    /// A paragraph: how to read the item before it.
    Text(String),
    /// Items a reader opens on demand (`<details>` in HTML, a heading of its own in Markdown): the traits
    /// beyond the paper's, long tables.
    Folded {
        /// What is inside, in a few words.
        summary: String,
        /// What it holds.
        items: Vec<Item>,
    },
}

/// A small robot picture shown with a figure.
#[derive(Debug, Clone)]
pub struct Thumbnail {
    /// Path of the PNG and of the SVG, relative to the report directory; none when the robot cannot be drawn.
    pub files: Option<(String, String)>,
    /// Which robot it is and its values.
    pub caption: String,
}

/// A section of the report.
#[derive(Debug, Clone)]
pub struct Section {
    /// Its anchor in `index.html`: letters, digits and '-'.
    pub id: &'static str,
    /// Heading.
    pub title: String,
    /// A line introducing it.
    pub intro: String,
    /// Whether its figures are small enough to sit side by side.
    pub grid: bool,
    /// What it shows.
    pub items: Vec<Item>,
}

/// Relative path of a figure file inside the report directory.
fn relative(files: &FigureFiles, out: &std::path::Path) -> (String, String) {
    let rel = |p: &std::path::Path| {
        p.strip_prefix(out)
            .unwrap_or(p)
            .to_string_lossy()
            .replace('\\', "/")
    };
    (rel(&files.png), rel(&files.svg))
}
