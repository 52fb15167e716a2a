//! Tables that render as Markdown, CSV and HTML from one description.

use crate::error::{AnalysisError, Result};
use crate::format;
use std::fmt::Write;
use std::path::{Path, PathBuf};

/// One cell of a table.
#[derive(Debug, Clone, PartialEq)]
pub enum Cell {
    /// Text.
    Text(String),
    /// An integer.
    Int(i64),
    /// A real number.
    Num(f64),
    /// A real number shown with a fixed number of decimals (those its interval supports); written at full
    /// precision.
    Fixed(f64, usize),
    /// No value; shown as a dash and written as an empty CSV field.
    Empty,
}

impl Cell {
    /// A text cell.
    pub fn text(s: impl Into<String>) -> Cell {
        Cell::Text(s.into())
    }

    /// An integer cell.
    pub fn int(v: impl Into<i64>) -> Cell {
        Cell::Int(v.into())
    }

    /// A number cell; a non-finite number becomes an empty cell, never "NaN".
    pub fn num(v: f64) -> Cell {
        if v.is_finite() {
            Cell::Num(v)
        } else {
            Cell::Empty
        }
    }

    /// A number cell shown with `decimals` when given (see [`format::decimals_for`]), else as [`Cell::num`].
    pub fn rounded(v: f64, decimals: Option<usize>) -> Cell {
        match decimals {
            Some(d) if v.is_finite() => Cell::Fixed(v, d),
            _ => Cell::num(v),
        }
    }

    /// [`Cell::rounded`] of a value that may be missing.
    pub fn opt_rounded(v: Option<f64>, decimals: Option<usize>) -> Cell {
        v.map_or(Cell::Empty, |v| Cell::rounded(v, decimals))
    }

    /// A number cell or an empty one.
    pub fn opt(v: Option<f64>) -> Cell {
        v.map_or(Cell::Empty, Cell::num)
    }

    fn human(&self) -> String {
        match self {
            Cell::Text(s) => s.clone(),
            Cell::Int(v) => v.to_string(),
            Cell::Num(v) => format::number(*v),
            Cell::Fixed(v, d) => format::fixed(*v, *d),
            Cell::Empty => "—".to_string(),
        }
    }

    fn machine(&self) -> String {
        match self {
            Cell::Text(s) => csv_field(s),
            Cell::Int(v) => v.to_string(),
            Cell::Num(v) | Cell::Fixed(v, _) => format::exact(*v),
            Cell::Empty => String::new(),
        }
    }
}

/// A titled table with a file name.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// File stem of its `.md` and `.csv` files.
    pub name: String,
    /// Human title.
    pub title: String,
    /// Column headers.
    pub columns: Vec<String>,
    /// Rows, each as long as `columns`.
    pub rows: Vec<Vec<Cell>>,
}

impl Table {
    /// An empty table.
    pub fn new(name: &str, title: &str, columns: &[&str]) -> Table {
        Table {
            name: name.to_string(),
            title: title.to_string(),
            columns: columns.iter().map(|c| c.to_string()).collect(),
            rows: Vec::new(),
        }
    }

    /// Appends a row.
    pub fn push(&mut self, row: Vec<Cell>) {
        debug_assert_eq!(row.len(), self.columns.len(), "row width of {}", self.name);
        self.rows.push(row);
    }

    /// The table as GitHub-flavoured Markdown (no title).
    pub fn to_markdown(&self) -> String {
        let escape = |s: &str| s.replace('|', "\\|").replace('\n', " ");
        let mut out = String::new();
        let header: Vec<String> = self.columns.iter().map(|c| escape(c)).collect();
        let _ = writeln!(out, "| {} |", header.join(" | "));
        let rule: Vec<&str> = self
            .columns
            .iter()
            .enumerate()
            .map(|(k, _)| if self.is_numeric(k) { "---:" } else { "---" })
            .collect();
        let _ = writeln!(out, "|{}|", rule.join("|"));
        for r in &self.rows {
            let cells: Vec<String> = r.iter().map(|c| escape(&c.human())).collect();
            let _ = writeln!(out, "| {} |", cells.join(" | "));
        }
        out
    }

    /// The table as CSV with a header line; numbers at full precision, missing values empty.
    pub fn to_csv(&self) -> String {
        let mut out = String::new();
        let header: Vec<String> = self.columns.iter().map(|c| csv_field(c)).collect();
        let _ = writeln!(out, "{}", header.join(","));
        for r in &self.rows {
            let cells: Vec<String> = r.iter().map(Cell::machine).collect();
            let _ = writeln!(out, "{}", cells.join(","));
        }
        out
    }

    /// The table as an HTML `<table>` (no title).
    pub fn to_html(&self) -> String {
        let mut out = String::from("<table>\n<thead><tr>");
        for (k, c) in self.columns.iter().enumerate() {
            let class = if self.is_numeric(k) {
                " class=\"num\""
            } else {
                ""
            };
            let _ = write!(out, "<th{class}>{}</th>", html_escape(c));
        }
        out.push_str("</tr></thead>\n<tbody>\n");
        for r in &self.rows {
            out.push_str("<tr>");
            for (k, c) in r.iter().enumerate() {
                let class = if self.is_numeric(k) {
                    " class=\"num\""
                } else {
                    ""
                };
                let _ = write!(out, "<td{class}>{}</td>", html_escape(&c.human()));
            }
            out.push_str("</tr>\n");
        }
        out.push_str("</tbody>\n</table>\n");
        out
    }

    /// Writes `<dir>/<name>.md` and `<dir>/<name>.csv`; returns both paths.
    pub fn write(&self, dir: &Path) -> Result<(PathBuf, PathBuf)> {
        let md = dir.join(format!("{}.md", self.name));
        let csv = dir.join(format!("{}.csv", self.name));
        write_file(&md, &format!("# {}\n\n{}", self.title, self.to_markdown()))?;
        write_file(&csv, &self.to_csv())?;
        Ok((md, csv))
    }

    fn is_numeric(&self, k: usize) -> bool {
        let mut any = false;
        for r in &self.rows {
            match r.get(k) {
                Some(Cell::Int(_) | Cell::Num(_) | Cell::Fixed(..)) => any = true,
                Some(Cell::Empty) | None => {}
                Some(Cell::Text(_)) => return false,
            }
        }
        any
    }
}

/// A CSV field, quoted when it holds a comma, quote or line break.
pub fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n', '\r']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Text safe inside HTML elements and attributes.
pub fn html_escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Writes a whole file, creating its directory.
pub fn write_file(path: &Path, contents: &str) -> Result<()> {
    let err = |source| AnalysisError::Write {
        path: path.to_path_buf(),
        source,
    };
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(err)?;
    }
    std::fs::write(path, contents).map_err(err)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample() -> Table {
        let mut t = Table::new("t", "A table", &["name", "h2"]);
        t.push(vec![Cell::text("a|b, \"c\""), Cell::num(0.612345)]);
        t.push(vec![Cell::text("d"), Cell::num(f64::NAN)]);
        t
    }

    #[test]
    fn renders_every_format_without_nan() {
        let t = sample();
        assert_eq!(
            t.to_markdown(),
            "| name | h2 |\n|---|---:|\n| a\\|b, \"c\" | 0.6123 |\n| d | — |\n"
        );
        assert_eq!(t.to_csv(), "name,h2\n\"a|b, \"\"c\"\"\",0.612345\nd,\n");
        let html = t.to_html();
        assert!(
            html.contains("<td>a|b, &quot;c&quot;</td><td class=\"num\">0.6123</td>"),
            "{html}"
        );
        assert!(!html.contains("NaN") && !t.to_csv().contains("NaN"));
    }
}
