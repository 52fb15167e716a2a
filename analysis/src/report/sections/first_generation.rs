//! The paper's main measurement: heritability from generation 0 to 1, on the raw and the log scale, with
//! the pairs that move it most, and the fitness the initial population starts from.

use super::super::analyses::Heritabilities;
use super::super::assemble::{Contents, stem};
use super::super::{Item, Section, Thumbnail};
use crate::dataset::Dataset;
use crate::error::{AnalysisError, Result};
use crate::format::{measured, number, with_interval};
use crate::plots::{self, AnyFigure, Histogram, HistogramPanel, Scatter};
use crate::render::{self, Render, Scene};
use crate::robots::Bodies;
use crate::stats::heritability::{self, Heritability};
use crate::study::encoding_comparison::{ComparisonRow, comparison_table};
use crate::study::extremes::{Extreme, extremes};
use crate::study::first_generation::{
    HeritabilityRow, heritability_rows, heritability_table, influence_table,
};
use crate::traits::Trait;
use std::collections::HashMap;

/// The files of each robot already drawn beside a scatter plot, by (run, id).
type Drawn = HashMap<(usize, i64), (String, String)>;

/// The first generation's heritability, its log-scale and influence checks, and generation 0's fitness.
pub(in crate::report) fn sections(c: &mut Contents, h: &Heritabilities) -> Result<Vec<Section>> {
    let first = trait_major(&h.first);
    Ok(vec![
        heritability(c, &first, &h.comparisons)?,
        log_scale_and_influence(c, &first),
        initial_fitness(c),
    ])
}

/// The rows trait by trait, the paper's traits first, each trait's encodings side by side.
fn trait_major(rows: &[HeritabilityRow]) -> Vec<HeritabilityRow> {
    let rank = |t: Trait| {
        Trait::PAPER
            .iter()
            .position(|&p| p == t)
            .unwrap_or(Trait::PAPER.len() + t.index())
    };
    let mut rows = rows.to_vec();
    rows.sort_by_key(|r| rank(r.trait_));
    rows
}

fn bootstrap_line(c: &Contents) -> String {
    let b = &c.options.bootstrap;
    format!("{} resamples of the pairs, seed {}", b.replicates, b.seed)
}

fn heritability(
    c: &mut Contents,
    first: &[HeritabilityRow],
    comparisons: &[ComparisonRow],
) -> Result<Section> {
    let table = heritability_table(
        "first_generation",
        "Heritability between generation 0 and 1, pooled over runs",
        first,
    );
    let explanation = format!(
        "h² is the least-squares slope of offspring (generation 1) on midparent (generation 0) values, \
         pooled over the runs of each encoding; se is its standard error, ci the {:.0} % percentile \
         bootstrap interval ({}); failed and missing count offspring left out because an evaluation \
         failed or a value is missing.",
        c.options.bootstrap.level * 100.0,
        bootstrap_line(c)
    );
    let mut items = vec![c.table(table, None, &explanation, false)];
    if !comparisons.is_empty() {
        let explanation = format!(
            "h²_A − h²_B for every trait and pair of encodings, with its {:.0} % percentile bootstrap \
             interval (pairs resampled within each encoding and run; {}) and a two-sided permutation \
             p-value (pairs shuffled between the encodings after centring each run on its means); the \
             verdict names the higher side when the interval excludes 0.",
            c.options.bootstrap.level * 100.0,
            bootstrap_line(c)
        );
        let table = comparison_table(comparisons);
        let folded = table.rows.len() > Trait::PAPER.len();
        items.push(c.table(table, None, &explanation, folded));
    }
    let mut drawn = Drawn::new();
    let mut others = Vec::new();
    for row in first {
        let item = scatter_item(c, row, &mut drawn)?;
        if Trait::PAPER.contains(&row.trait_) {
            items.push(item);
        } else {
            others.push(item);
        }
    }
    if !others.is_empty() {
        items.push(Item::Folded {
            summary: format!(
                "Scatter plots of the {} other traits",
                others.len() / c.encodings.len().max(1)
            ),
            items: others,
        });
    }
    Ok(Section {
        id: "first-generation",
        title: "Heritability in the first generation".into(),
        intro: "The paper's main measurement: how much of the parents' trait values the first offspring \
                inherit. In each scatter plot the red line is the regression of offspring (generation 1) on \
                midparent values (generation 0), whose slope is h², and the dashed line is the 45° line, h² = 1."
            .into(),
        grid: true,
        items,
    })
}

/// One trait's scatter plot of offspring on midparent, its extreme points labelled (and drawn beside it when
/// the report has the bodies).
fn scatter_item(c: &mut Contents, row: &HeritabilityRow, drawn: &mut Drawn) -> Result<Item> {
    let s = stem(&["scatter", &row.encoding, row.trait_.name()]);
    let ends = extremes(c.dataset, &row.encoding, row.trait_, 1);
    let mut figure = scatter(row, c.colour(&row.encoding));
    figure.labels = ends
        .iter()
        .map(|e| plots::Label {
            point: (e.midparent, e.offspring),
            text: format!("#{}", e.id),
        })
        .collect();
    let mut caption = scatter_caption(row);
    if !ends.is_empty() {
        caption.push_str(
            " Ringed and named by id: the offspring with the highest and lowest values and those with \
             the highest and lowest midparent values.",
        );
    }
    let options = c.options;
    let mut item = c.figure(
        AnyFigure::Scatter(figure),
        &s,
        &format!("{} — {}", row.trait_, row.encoding),
        &caption,
    );
    if let (
        Some(bodies),
        Item::Figure {
            pictures: shown, ..
        },
    ) = (&options.bodies, &mut item)
    {
        for e in &ends {
            let thumbnail = extreme_thumbnail(c, row.trait_, e, bodies, drawn)?;
            shown.push(thumbnail);
        }
    }
    Ok(item)
}

fn log_scale_and_influence(c: &mut Contents, first: &[HeritabilityRow]) -> Section {
    let (logged, scales) = c.dataset.on_log_scale();
    let log_traits: Vec<Trait> = c
        .traits
        .iter()
        .copied()
        .filter(|t| scales[t.index()].offset.is_ok())
        .collect();
    let first_log = trait_major(&heritability_rows(
        &logged,
        &log_traits,
        1,
        &c.options.bootstrap,
    ));
    let first_log_table = heritability_table(
        "first_generation_log",
        "Heritability between generation 0 and 1 on the log scale, pooled over runs",
        &first_log,
    );
    let influence_raw = influence_table(
        "influence",
        "The first generation's h² without its 1 % most influential pairs",
        first,
    );
    let influence_log = influence_table(
        "influence_log",
        "The first generation's h² on the log scale without its 1 % most influential pairs",
        &first_log,
    );
    let offsets: Vec<String> = log_traits
        .iter()
        .filter_map(|t| {
            let c = scales[t.index()].offset.ok()?;
            Some(format!("{} {}", t.name(), number(c)))
        })
        .collect();
    let boot = bootstrap_line(c);
    Section {
        id: "log-scale",
        title: "Heritability on the log scale, and its most influential pairs".into(),
        intro: format!(
            "Speed is strongly right-skewed: most first-generation robots barely move and a few move fast, so \
             on the raw scale a handful of high-leverage pairs can set the slope. The first table is the \
             paper's estimator on log(x + c), c one hundredth of the trait's median over every robot \
             analysed ({}; analysis/README.md says why); the others give h² without the 1 % of pairs whose \
             removal alone moves the slope most (largest |DFBETA|), on each scale.",
            offsets.join(", ")
        ),
        grid: false,
        items: vec![
            c.table(
                first_log_table,
                None,
                &format!("As the first-generation table, on the log scale ({boot})."),
                false,
            ),
            c.table(
                influence_raw,
                None,
                "left_out pairs (1 %, rounded up) removed; shift = h2_without − h2.",
                false,
            ),
            c.table(influence_log, None, "As above, on the log scale.", true),
        ],
    }
}

fn initial_fitness(c: &mut Contents) -> Section {
    let hist = fitness_histogram(c);
    Section {
        id: "initial-fitness",
        title: "Fitness of the initial population".into(),
        intro: "What selection starts from.".into(),
        grid: false,
        items: vec![c.figure(
            AnyFigure::Histogram(hist),
            "fitness_generation0",
            "Fitness in generation 0",
            "Distribution of fitness in generation 0 (the random initial population), pooled over runs, one \
             panel per encoding on shared bins.",
        )],
    }
}

/// The picture of a labelled scatter point with its values, drawn once per robot into `extremes/`.
fn extreme_thumbnail(
    c: &mut Contents,
    t: Trait,
    e: &Extreme,
    bodies: &Bodies,
    drawn: &mut Drawn,
) -> Result<Thumbnail> {
    let dataset = c.dataset;
    let run = &dataset.runs[e.run];
    let ends: Vec<&str> = e.ends.iter().map(|x| x.describe()).collect();
    let unit = t.unit().map_or_else(String::new, |u| format!(" {u}"));
    let caption = format!(
        "#{} ({}): {}; {t} {}{unit}, midparent {}{unit}",
        e.id,
        run.label(),
        ends.join(", "),
        measured(e.offspring),
        measured(e.midparent)
    );
    let files = match bodies.get(&run.source, e.id) {
        Some(Ok(body)) => match drawn.get(&(e.run, e.id)) {
            Some(files) => Some(files.clone()),
            None => {
                let files = draw_extreme(c, e, body)?;
                drawn.insert((e.run, e.id), files.clone());
                Some(files)
            }
        },
        Some(Err(why)) => {
            return Ok(Thumbnail {
                files: None,
                caption: format!("{caption} (cannot be drawn: {why})"),
            });
        }
        None => None,
    };
    Ok(Thumbnail { files, caption })
}

/// Draws an extreme point's robot into `extremes/`; gives its PNG and SVG relative to the report.
fn draw_extreme(c: &mut Contents, e: &Extreme, body: &robot::Body) -> Result<(String, String)> {
    let dir = c.out.join("extremes");
    std::fs::create_dir_all(&dir).map_err(|source| AnalysisError::Write {
        path: dir.clone(),
        source,
    })?;
    let scene = Scene::of_body(body);
    let small = Render {
        size: 150,
        ..Render::default()
    };
    let stem = format!("run{}_id{}", e.run, e.id);
    let mut rel = Vec::new();
    for ext in ["png", "svg"] {
        let path = dir.join(format!("{stem}.{ext}"));
        render::write_picture(&scene, &small, &path)?;
        c.pictures.push(path);
        rel.push(format!("extremes/{stem}.{ext}"));
    }
    Ok((rel[0].clone(), rel[1].clone()))
}

fn scatter(row: &HeritabilityRow, colour: plotters::style::RGBColor) -> Scatter {
    let points = row
        .pairs
        .pairs
        .iter()
        .map(|p| (p.midparent, p.offspring))
        .collect();
    let (line, fit_label) = match &row.value {
        Heritability::Defined(e) => (
            Some((e.fit.intercept, e.fit.slope)),
            format!("fit: h² = {}", estimate_text(e)),
        ),
        Heritability::Undefined(why) => (None, format!("h² undefined: {why}")),
    };
    Scatter {
        title: format!("{} — {}, generation 0 → 1", row.trait_, row.encoding),
        trait_label: row.trait_.label(),
        points,
        line,
        fit_label,
        colour,
        labels: Vec::new(),
    }
}

/// h² with its interval at the digits the interval supports, or alone.
fn estimate_text(e: &heritability::Estimate) -> String {
    match &e.ci {
        Ok(ci) => with_interval(e.h2(), ci.lower, ci.upper),
        Err(_) => number(e.h2()),
    }
}

fn scatter_caption(row: &HeritabilityRow) -> String {
    let what = format!(
        "Offspring against midparent {} in the {} encoding",
        row.trait_, row.encoding
    );
    match &row.value {
        Heritability::Defined(e) => {
            let why = match &e.ci {
                Ok(_) => " (bootstrap interval)".to_string(),
                Err(why) => format!(" (no interval: {why})"),
            };
            format!(
                "{what}: h² = {}{why}, n = {} pairs.",
                estimate_text(e),
                e.fit.n
            )
        }
        Heritability::Undefined(why) => format!("{what}: h² undefined ({why})."),
    }
}

fn fitness_histogram(c: &Contents) -> Histogram {
    let dataset: &Dataset = c.dataset;
    let unit = dataset.fitness_unit();
    let panels = c
        .encodings
        .iter()
        .map(|e| {
            let mut values = Vec::new();
            let mut failed = 0;
            for r in dataset.runs_of(e).filter(|r| r.complete_generations() > 0) {
                for i in &r.generations[0] {
                    match i.get(Trait::FITNESS) {
                        Some(v) => values.push(v),
                        None => failed += 1,
                    }
                }
            }
            let median =
                crate::stats::summary::median(&values).map_or_else(|| "—".into(), measured);
            HistogramPanel {
                title: format!(
                    "{e}: n = {}, median {median}{}, {failed} without a fitness",
                    values.len(),
                    unit.map_or_else(String::new, |u| format!(" {u}"))
                ),
                values,
                colour: c.colour(e),
            }
        })
        .collect();
    Histogram {
        x_label: match unit {
            Some(u) => format!("fitness ({u})"),
            None => Trait::FITNESS.label(),
        },
        panels,
    }
}
