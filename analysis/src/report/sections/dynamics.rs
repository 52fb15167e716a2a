//! How the population changes over the generations: each trait's series, the diversity of the whole trait
//! space, and the breeder's equation.

use super::super::assemble::{Contents, stem};
use super::super::{Item, Section};
use crate::plots::{AnyFigure, BandFigure, Line, Panel};
use crate::study::breeder;
use crate::study::overall::{Space, overall_diversity, overall_table};
use crate::study::series::{EncodingSeries, Metric, series_tables, trait_series};
use crate::traits::Trait;

/// Each trait's series, the overall diversity and the breeder's equation.
pub(in crate::report) fn sections(c: &mut Contents) -> Vec<Section> {
    vec![
        trait_series_section(c),
        overall_diversity_section(c),
        breeders_equation(c),
    ]
}

fn trait_series_section(c: &mut Contents) -> Section {
    let (mut items, mut others) = (Vec::new(), Vec::new());
    let (paper, rest): (Vec<Trait>, Vec<Trait>) =
        c.traits.iter().partition(|t| Trait::PAPER.contains(t));
    for t in paper.into_iter().chain(rest) {
        let shown = if Trait::PAPER.contains(&t) {
            &mut items
        } else {
            &mut others
        };
        let series = trait_series(c.dataset, t);
        let figure = series_figure(c, t, &series);
        shown.push(c.figure(
            AnyFigure::Bands(figure),
            &stem(&["series", t.name()]),
            &format!("{t} over generations"),
            &format!(
                "Population median of {t}, its change from the previous generation, h² from each generation \
                 to the next, and diversity (per individual the mean absolute difference to the others, median \
                 over the population); lines: median over runs; bands: inter-quartile range over runs; gaps: \
                 undefined values."
            ),
        ));
        let (compact, full) = series_tables(t, &series);
        shown.push(c.table(
            compact,
            Some(full),
            "The same series as numbers: median over runs with the inter-quartile range in brackets (the CSV \
             has the quartiles as columns).",
            true,
        ));
    }
    if !others.is_empty() {
        items.push(Item::Folded {
            summary: format!("The {} other traits over generations", others.len() / 2),
            items: others,
        });
    }
    Section {
        id: "dynamics",
        title: "Evolution of each trait".into(),
        intro: "Per-generation dynamics of every trait, encodings overlaid.".into(),
        grid: false,
        items,
    }
}

fn overall_diversity_section(c: &mut Contents) -> Section {
    let axes = c
        .options
        .space
        .iter()
        .map(|t| t.name())
        .collect::<Vec<_>>()
        .join(", ");
    let mut items = Vec::new();
    match Space::fit(c.dataset, &c.options.space) {
        Some(space) => {
            let series = overall_diversity(c.dataset, &space);
            let figure = BandFigure {
                title: None,
                panels: vec![Panel {
                    title: format!("overall diversity in the space of {axes}"),
                    x_label: "generation".into(),
                    y_label: "mean distance (normalised traits)".into(),
                    lines: series
                        .iter()
                        .map(|(e, bands)| Line {
                            label: runs_label(e, c.dataset.runs_of(e).count()),
                            colour: c.colour(e),
                            bands: bands.clone(),
                        })
                        .collect(),
                    zero_line: false,
                }],
                columns: 1,
                panel_size: (900, 520),
            };
            let explanation = format!(
                "Traits ({axes}) min-max normalised over the whole data set; per individual the mean Euclidean \
                 distance to the others of its generation, median over the population; median and \
                 inter-quartile range over runs."
            );
            items.push(c.figure(
                AnyFigure::Bands(figure),
                "overall_diversity",
                "Overall diversity",
                &explanation,
            ));
            let table = overall_table(&series, &space);
            items.push(c.table(table, None, &explanation, true));
        }
        None => c.notes.push(format!(
            "Overall diversity is left out: a trait of its space ({axes}) has no value."
        )),
    }
    Section {
        id: "diversity",
        title: "Diversity in the whole trait space".into(),
        intro: "Exploration of the population across all traits at once.".into(),
        grid: false,
        items,
    }
}

fn breeders_equation(c: &mut Contents) -> Section {
    let rows = breeder::all_rows(c.dataset);
    let summary = breeder::summarise_rows(c.dataset, &rows);
    let summary_table = breeder::summary_table(&summary);
    let runs_table = breeder::runs_table(&rows);
    let explanation = "S: mean fitness of the selected parents (each counted once per child) minus the \
                       population mean; predicted R = h² S with h² of fitness from generation g to g+1; \
                       realised R: offspring mean minus parent-generation mean.";
    Section {
        id: "breeders-equation",
        title: "Breeder's equation".into(),
        intro:
            "A check the paper does not make: does h² predict the response to selection (R = h² S)?"
                .into(),
        grid: false,
        items: vec![
            c.figure(
                AnyFigure::Bands(breeder_figure(&summary)),
                "breeders_equation",
                "Breeder's equation for fitness",
                &format!("{explanation} Medians over runs, bands: inter-quartile range over runs."),
            ),
            c.table(
                summary_table,
                None,
                &format!("{explanation} Medians over runs."),
                true,
            ),
            c.table(
                runs_table,
                None,
                &format!("{explanation} One row per run and generation."),
                true,
            ),
        ],
    }
}

/// "tree (10 runs)".
pub(super) fn runs_label(encoding: &str, runs: usize) -> String {
    format!(
        "{encoding} ({runs} run{})",
        if runs == 1 { "" } else { "s" }
    )
}

fn series_figure(c: &Contents, t: Trait, series: &[EncodingSeries]) -> BandFigure {
    let panels = Metric::ALL
        .iter()
        .map(|&m| series_panel(c, t, m, series))
        .collect();
    BandFigure {
        title: Some(format!("{t} over generations")),
        panels,
        columns: 2,
        panel_size: (620, 400),
    }
}

/// One metric of a trait's series, encodings overlaid.
pub(super) fn series_panel(c: &Contents, t: Trait, m: Metric, series: &[EncodingSeries]) -> Panel {
    Panel {
        title: m.title(t),
        x_label: if m == Metric::Heritability {
            "parent generation g".into()
        } else {
            "generation".into()
        },
        y_label: match m {
            Metric::Heritability => "h² (slope)".into(),
            Metric::Diversity => {
                format!("mean |difference| ({})", t.unit().unwrap_or("trait units"))
            }
            Metric::Increment => format!("Δ median ({})", t.unit().unwrap_or("trait units")),
            Metric::Median => t.label(),
        },
        lines: series
            .iter()
            .map(|s| Line {
                label: runs_label(&s.encoding, s.runs),
                colour: c.colour(&s.encoding),
                bands: s.get(m).clone(),
            })
            .collect(),
        zero_line: matches!(m, Metric::Increment | Metric::Heritability),
    }
}

fn breeder_figure(summary: &[breeder::BreederSummary]) -> BandFigure {
    let quantities = [
        (
            "selection differential S",
            plotters::style::RGBColor(90, 90, 90),
        ),
        (
            "predicted R = h² S",
            plotters::style::RGBColor(31, 119, 180),
        ),
        ("realised R", plotters::style::RGBColor(214, 39, 40)),
    ];
    let panels = summary
        .iter()
        .map(|s| Panel {
            title: format!("breeder's equation, {} encoding", s.encoding),
            x_label: "parent generation g".into(),
            y_label: "fitness difference (cm/s)".into(),
            lines: quantities
                .iter()
                .enumerate()
                .map(|(k, (label, colour))| Line {
                    label: label.to_string(),
                    colour: *colour,
                    bands: s.generations.iter().map(|g| g[k]).collect(),
                })
                .collect(),
            zero_line: true,
        })
        .collect();
    BandFigure {
        title: None,
        panels,
        columns: 1,
        panel_size: (900, 420),
    }
}
