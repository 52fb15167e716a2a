//! `report.md`: the same sections as `index.html`, in the same order.

use super::{Item, Section};
use std::fmt::Write;

/// The report as Markdown: the title, the `lead` line, the first section (the summary), the `notes`, then
/// every other section; each table inline and each figure as an image, with its explanation.
pub fn render(title: &str, lead: &str, notes: &[String], sections: &[Section]) -> String {
    let mut out = format!("# {title}\n\n{lead}\n\n");
    let (first, rest) = sections
        .split_first()
        .map_or((None, sections), |(f, r)| (Some(f), r));
    if let Some(s) = first {
        section(&mut out, s);
    }
    for p in notes {
        let _ = writeln!(out, "> {p}\n");
    }
    for s in rest {
        section(&mut out, s);
    }
    out
}

fn section(out: &mut String, s: &Section) {
    let _ = writeln!(out, "## {}\n\n{}\n", s.title, s.intro);
    items(out, &s.items, "###");
}

fn items(out: &mut String, list: &[Item], heading: &str) {
    for item in list {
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
                    "{heading} {}\n\n{explanation} ([Markdown]({md}), [CSV]({csv}))\n\n{}",
                    shown.title,
                    shown.to_markdown()
                );
            }
            Item::Figure { .. } => figure(out, item, heading),
            Item::Text(text) => {
                let _ = writeln!(out, "{text}\n");
            }
            Item::Folded {
                summary,
                items: inner,
            } => {
                let _ = writeln!(out, "{heading} {summary}\n");
                items(out, inner, &format!("{heading}#"));
            }
        }
    }
}

fn figure(out: &mut String, item: &Item, heading: &str) {
    let Item::Figure {
        title,
        explanation,
        png,
        svg,
        pictures,
        links,
    } = item
    else {
        return;
    };
    let more: String = links
        .iter()
        .map(|(label, href)| format!(", [{label}]({href})"))
        .collect();
    let _ = writeln!(
        out,
        "{heading} {title}\n\n{explanation} ([SVG]({svg}){more})\n\n![{title}]({png})\n"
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
