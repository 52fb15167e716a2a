//! The answer first: the summary table of h² by trait, encoding and estimator with the differences between
//! encodings, then the paper's headline panels.

use super::super::analyses::Heritabilities;
use super::super::assemble::Contents;
use super::super::{Item, Section};
use super::dynamics::series_panel;
use crate::plots::{AnyFigure, BandFigure};
use crate::study::series::{Metric, trait_series};
use crate::study::summary::{summary_rows, summary_tables, summary_traits};
use crate::traits::Trait;

/// The summary and, when the data has speed or limbs, the headline panels.
pub(in crate::report) fn sections(c: &mut Contents, h: &Heritabilities) -> Vec<Section> {
    let mut sections = vec![summary(c, h)];
    sections.extend(headline(c));
    sections
}

fn summary(c: &mut Contents, h: &Heritabilities) -> Section {
    let traits = summary_traits(&c.traits);
    let rows = summary_rows(c.dataset, &traits, h.sources());
    let (shown, full) = summary_tables(&rows, &c.encodings);
    let b = &c.options.bootstrap;
    let reading = format!(
        "Midparent slope: the paper's estimator, offspring (generation 1) on \
         midparent (generation 0), runs pooled, {:.0} % bootstrap interval ({} resamples); animal model: \
         REML over the whole pedigree, Mendelian relationships, profile-likelihood interval; realised: \
         cumulative response on cumulative selection differential, for the trait selected on. The \
         difference is of the midparent slopes, with its bootstrap interval (pairs resampled within each \
         encoding and run) and a permutation p-value; \"higher h²\" names the encoding whose h² is higher \
         when the interval excludes 0, else \"neither\". The CSV has every number at full precision and \
         why an estimate is missing.",
        b.level * 100.0,
        b.replicates
    );
    let table = c.table(
        shown,
        Some(full),
        "h² [95 % interval], with the digits the interval supports; the estimators are explained below \
         the table.",
        false,
    );
    Section {
        id: "summary",
        title: "Summary".into(),
        intro: "Is one encoding more heritable than another, trait by trait? The evidence follows below."
            .into(),
        grid: false,
        items: vec![table, Item::Text(reading)],
    }
}

/// The paper's headline figure: median speed and number of limbs over the generations, per encoding.
fn headline(c: &mut Contents) -> Option<Section> {
    let limbs = Trait::PAPER[2];
    let traits: Vec<Trait> = [Trait::SPEED, limbs]
        .into_iter()
        .filter(|t| c.traits.contains(t))
        .collect();
    if traits.is_empty() {
        return None;
    }
    let panels = traits
        .iter()
        .map(|&t| series_panel(c, t, Metric::Median, &trait_series(c.dataset, t)))
        .collect();
    let figure = BandFigure {
        title: None,
        panels,
        columns: 2,
        panel_size: (620, 400),
    };
    let names: Vec<&str> = traits.iter().map(|t| t.name()).collect();
    let item = c.figure(
        AnyFigure::Bands(figure),
        "headline",
        &format!("{} over generations", names.join(" and ")),
        "Population median per generation; lines: median over runs; bands: inter-quartile range over runs.",
    );
    Some(Section {
        id: "headline",
        title: "Over the generations".into(),
        intro:
            "The paper's headline panels: how fast the robots move and how many limbs they have as \
                evolution proceeds."
                .into(),
        grid: false,
        items: vec![item],
    })
}
