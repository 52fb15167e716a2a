//! `index.html`: a single page with every table and figure, no scripts, no external resources.

use super::{Item, Section, Thumbnail};
use crate::table::html_escape as esc;
use std::fmt::Write;

const STYLE: &str = "
body { font-family: 'DejaVu Sans', Helvetica, Arial, sans-serif; margin: 2em auto; max-width: 1280px;
       padding: 0 1em; color: #222; line-height: 1.4; }
h1 { font-size: 1.8em; } h2 { border-bottom: 1px solid #ccc; padding-bottom: .2em; margin-top: 2em; }
h3 { font-size: 1.05em; margin-bottom: .3em; }
p.explain { margin-top: 0; color: #444; }
table { border-collapse: collapse; margin: .5em 0 1.5em; font-size: .85em; }
th, td { border: 1px solid #ddd; padding: 3px 8px; }
th { background: #f3f3f3; } td.num, th.num { text-align: right; font-variant-numeric: tabular-nums; }
tr:nth-child(even) td { background: #fafafa; }
figure { margin: 0 0 1.5em; } figure img { max-width: 100%; height: auto; border: 1px solid #eee; }
figcaption { font-size: .9em; color: #444; }
.grid { display: grid; grid-template-columns: repeat(auto-fill, minmax(380px, 1fr)); gap: 1em; }
.wide { overflow-x: auto; }
.lead { color: #444; margin-top: -.4em; }
nav ul { padding: 0; } nav li { display: inline; margin-right: 1.2em; }
.preface { background: #f6f8fa; border: 1px solid #e1e4e8; padding: .6em 1em; }
details { margin-bottom: 1.5em; }
.thumbs { display: flex; flex-wrap: wrap; gap: .4em; margin-top: .4em; }
.thumbs figure { width: 120px; margin: 0; } .thumbs figcaption { font-size: .75em; }
details summary { cursor: pointer; color: #0550ae; }
";

/// The report as one HTML page: the title, the `lead` line, the first section (the summary), the `notes`, a
/// table of contents, then every other section.
pub fn render(title: &str, lead: &str, notes: &[String], sections: &[Section]) -> String {
    let mut out = format!(
        "<!DOCTYPE html>\n<html lang=\"en\">\n<head>\n<meta charset=\"utf-8\">\n<title>{}</title>\n<style>{STYLE}</style>\n</head>\n<body>\n<h1>{}</h1>\n<p class=\"lead\">{}</p>\n",
        esc(title),
        esc(title),
        esc(lead)
    );
    let (first, rest) = sections
        .split_first()
        .map_or((None, sections), |(f, r)| (Some(f), r));
    if let Some(s) = first {
        section(&mut out, s);
    }
    if !notes.is_empty() {
        out.push_str("<div class=\"preface\">\n");
        for p in notes {
            let _ = writeln!(out, "<p>{}</p>", esc(p));
        }
        out.push_str("</div>\n");
    }
    out.push_str("<nav><ul>\n");
    for s in rest {
        let _ = writeln!(out, "<li><a href=\"#{}\">{}</a></li>", s.id, esc(&s.title));
    }
    out.push_str("</ul></nav>\n");
    for s in rest {
        section(&mut out, s);
    }
    out.push_str("</body>\n</html>\n");
    out
}

fn section(out: &mut String, s: &Section) {
    let _ = writeln!(
        out,
        "<section id=\"{}\">\n<h2>{}</h2>\n<p>{}</p>",
        s.id,
        esc(&s.title),
        esc(&s.intro)
    );
    items(out, &s.items, s.grid);
    out.push_str("</section>\n");
}

/// The items in order; runs of figures side by side when `grid`.
fn items(out: &mut String, list: &[Item], grid: bool) {
    let mut in_grid = false;
    for item in list {
        let is_figure = matches!(item, Item::Figure { .. });
        if grid && is_figure && !in_grid {
            out.push_str("<div class=\"grid\">\n");
            in_grid = true;
        } else if in_grid && !is_figure {
            out.push_str("</div>\n");
            in_grid = false;
        }
        match item {
            Item::Table { .. } => table(out, item),
            Item::Figure { .. } => figure(out, item),
            Item::Text(text) => {
                let _ = writeln!(out, "<p class=\"explain\">{}</p>", esc(text));
            }
            Item::Folded {
                summary,
                items: inner,
            } => {
                let _ = writeln!(out, "<details><summary>{}</summary>", esc(summary));
                items(out, inner, grid);
                out.push_str("</details>\n");
            }
        }
    }
    if in_grid {
        out.push_str("</div>\n");
    }
}

fn table(out: &mut String, item: &Item) {
    let Item::Table {
        shown,
        explanation,
        md,
        csv,
        folded,
    } = item
    else {
        return;
    };
    let links = format!(
        "(<a href=\"{}\">Markdown</a>, <a href=\"{}\">CSV</a>)",
        esc(md),
        esc(csv)
    );
    if *folded {
        let _ = writeln!(
            out,
            "<details><summary>{}: {} rows</summary>\n<p class=\"explain\">{} {links}</p>\n<div class=\"wide\">{}</div></details>",
            esc(&shown.title),
            shown.rows.len(),
            esc(explanation),
            shown.to_html()
        );
    } else {
        let _ = writeln!(
            out,
            "<h3>{}</h3>\n<p class=\"explain\">{} {links}</p>\n<div class=\"wide\">{}</div>",
            esc(&shown.title),
            esc(explanation),
            shown.to_html()
        );
    }
}

fn figure(out: &mut String, item: &Item) {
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
        .map(|(label, href)| format!(", <a href=\"{}\">{}</a>", esc(href), esc(label)))
        .collect();
    let _ = write!(
        out,
        "<figure><img src=\"{}\" alt=\"{}\" loading=\"lazy\"><figcaption><b>{}.</b> {} (<a href=\"{}\">SVG</a>{more})</figcaption>",
        esc(png),
        esc(title),
        esc(title),
        esc(explanation),
        esc(svg)
    );
    if !pictures.is_empty() {
        out.push_str("\n<div class=\"thumbs\">");
        for p in pictures {
            thumbnail(out, p);
        }
        out.push_str("</div>");
    }
    out.push_str("</figure>\n");
}

fn thumbnail(out: &mut String, p: &Thumbnail) {
    match &p.files {
        Some((png, svg)) => {
            let _ = write!(
                out,
                "<figure><a href=\"{}\"><img src=\"{}\" alt=\"{}\" loading=\"lazy\"></a><figcaption>{}</figcaption></figure>",
                esc(svg),
                esc(png),
                esc(&p.caption),
                esc(&p.caption)
            );
        }
        None => {
            let _ = write!(
                out,
                "<figure><figcaption>{}</figcaption></figure>",
                esc(&p.caption)
            );
        }
    }
}
