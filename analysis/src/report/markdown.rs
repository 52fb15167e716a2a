//! `report.md`.

use super::{Item, Section};
use std::fmt::Write;

/// The report as Markdown: headings, each table inline and each figure as an image, with its explanation.
pub fn render(title: &str, preface: &[String], sections: &[Section]) -> String {
    let mut out = format!("# {title}\n\n");
    for p in preface {
        let _ = writeln!(out, "{p}\n");
    }
    for s in sections {
        let _ = writeln!(out, "## {}\n\n{}\n", s.title, s.intro);
        for item in &s.items {
            match item {
                Item::Table {
                    shown,
                    explanation,
                    md,
                    csv,
                    ..
                } => {
                    let _ = writeln!(
                        out,
                        "### {}\n\n{explanation} ([Markdown]({md}), [CSV]({csv}))\n\n{}",
                        shown.title,
                        shown.to_markdown()
                    );
                }
                Item::Figure {
                    title,
                    explanation,
                    png,
                    svg,
                    pictures,
                    links,
                } => {
                    let more: String = links
                        .iter()
                        .map(|(label, href)| format!(", [{label}]({href})"))
                        .collect();
                    let _ = writeln!(
                        out,
                        "### {title}\n\n{explanation} ([SVG]({svg}){more})\n\n![{title}]({png})\n"
                    );
                    for p in pictures {
                        match &p.files {
                            Some((png, _)) => {
                                let _ = writeln!(out, "- ![{}]({png}) {}", p.caption, p.caption);
                            }
                            None => {
                                let _ = writeln!(out, "- {}", p.caption);
                            }
                        }
                    }
                    if !pictures.is_empty() {
                        out.push('\n');
                    }
                }
            }
        }
    }
    out
}
