//! Genotype by environment, for runs that evaluated every robot in several environments: each trait's
//! heritability in each (the first generation, the whole pedigree, each generation to the next), its genetic
//! correlation r_G between them, and each robot's trait across them.

use super::super::assemble::Contents;
use super::super::{Item, Section};
use crate::plots::{self, AnyFigure, BandFigure, Line, NormPanel, Panel, ReactionNorms};
use crate::stats::animal::Inheritance;
use crate::study::bivariate::animal_cross_environment;
use crate::study::environment_heritability::{
    SeriesByEnvironment, animal_by_environment, animal_by_environment_table,
    heritability_series_by_environment, series_by_environment_table,
};
use crate::study::environments::{
    correlation_table, cross_environment, heritability_by_environment, heritability_table, reading,
    varying_traits,
};
use crate::study::genetic_correlations::Generations;
use crate::traits::Trait;

/// The most robots drawn per panel of a reaction-norm figure (generation 0 in position order).
const NORM_LINES: usize = 200;

/// The genotype-by-environment section, when the runs have a list of two environments or more.
pub(in crate::report) fn sections(c: &mut Contents) -> Option<Section> {
    let environments = c.dataset.environment_names();
    if environments.len() < 2 {
        return None;
    }
    let traits = varying_traits(c.dataset);
    let bootstrap = c.options.bootstrap;
    let first = cross_environment(c.dataset, &traits, Generations::First, &bootstrap);
    let all = cross_environment(c.dataset, &traits, Generations::All, &bootstrap);
    let animal = match animal_cross_environment(c.dataset, &traits, Inheritance::Mendelian, |_| {})
    {
        Ok(pairs) => pairs,
        Err(e) => {
            c.notes.push(format!(
                "No bivariate animal model between environments: {e}"
            ));
            Vec::new()
        }
    };
    let mut items: Vec<Item> = vec![Item::Text(reading(&first, &animal).join(" "))];
    items.push(c.table(
        correlation_table(&first, &animal),
        None,
        "r_G of each trait between each pair of environments, runs of an encoding pooled. Falconer's \
         (r_g): generation 1 on 0, 95 % bootstrap interval over families. The bivariate animal model's \
         (animal_r_g): REML over the whole pedigree (every complete generation, generation and run fixed \
         effects of each trait, Mendelian A), 95 % profile-likelihood interval; \
         animal_loglik_ratio_r_g_1 = 2 (ℓ̂ − ℓ(r_G = 1)). \"Clearly below 1\" when the whole interval is.",
        false,
    ));
    let by_environment = heritability_by_environment(c.dataset, &traits, &bootstrap);
    items.push(c.table(
        heritability_table(&by_environment),
        None,
        "The first-generation table of each environment alone: h² of offspring on midparent there.",
        false,
    ));
    match animal_by_environment(c.dataset, &traits) {
        Ok(animal) => items.push(c.table(
            animal_by_environment_table(&animal),
            None,
            "The animal model of each environment's records alone (REML over the whole pedigree, \
             Mendelian A, generation and run fixed effects, runs of an encoding pooled), 95 % \
             profile-likelihood interval: how heritable the trait is on each ground over every generation.",
            false,
        )),
        Err(e) => c
            .notes
            .push(format!("No animal model in each environment: {e}")),
    }
    let mut series_tables = Vec::new();
    for &t in &traits {
        let series = heritability_series_by_environment(c.dataset, t);
        if series
            .iter()
            .any(|s| s.series.iter().any(|(_, b)| b.len() > 1))
        {
            items.push(c.figure(
                AnyFigure::Bands(series_figure(t, &series)),
                &crate::report::stem(&["heritability_by_environment", t.name()]),
                &format!("h² of {} over the generations in each environment", t.name()),
                &format!(
                    "h² of {t} from each generation to the next, offspring on midparent, the runs as \
                     evaluated in each environment alone; lines: median over runs; bands: inter-quartile \
                     range over runs; gaps: undefined values."
                ),
            ));
            series_tables.push(c.table(
                series_by_environment_table(t, &series),
                None,
                "The same series as numbers (median over runs).",
                true,
            ));
        }
    }
    if !series_tables.is_empty() {
        items.push(Item::Folded {
            summary: "h² over the generations in each environment, as numbers".into(),
            items: series_tables,
        });
    }
    for &t in &traits {
        let figure = reaction_norms(c, &environments, t);
        items.push(c.figure(
            AnyFigure::ReactionNorms(figure),
            &crate::report::stem(&["reaction_norms", t.name()]),
            &format!("Reaction norms of {}", t.name()),
            &format!(
                "Each of up to {NORM_LINES} robots of generation 0 per encoding: its {} in each \
                 environment (black: the median). Crossing lines are robots the environments rank \
                 differently.",
                t.label()
            ),
        ));
    }
    let mut all_table = correlation_table(&all, &[]);
    all_table.name = "cross_environment_correlations_all".into();
    items.push(Item::Folded {
        summary: "r_G over every generation".into(),
        items: vec![c.table(
            all_table,
            None,
            "As above, every complete generation on its parents, each run's generation centred on its \
             own means (selection shapes these parents).",
            false,
        )],
    });
    Some(Section {
        id: "environments",
        title: "Genotype by environment".into(),
        intro: format!(
            "Every robot was evaluated in each of {} environments ({}). A trait measured in two \
             environments is read as two traits: r_G = ½ [cov(X_mp, Y_o) + cov(Y_mp, X_o)] / \
             √(cov(X_mp, X_o) cov(Y_mp, Y_o)) (Falconer 1952), X and Y the trait in each environment, \
             midparent (mp) and offspring (o) values, 95 % bootstrap interval over families; and by the \
             bivariate animal model, the trait in the two environments as two traits of the same robots with \
             genetic covariance G₀ ⊗ A and residual covariance R₀ ⊗ I, r_G = G₀₁₂ / √(G₀₁₁ G₀₂₂) by REML \
             with its profile-likelihood interval. r_G near 1: the genes that make a robot good in one \
             environment make it good in the other; below 1: selection in one environment is partly \
             wasted in the other.",
            environments.len(),
            environments.join(", ")
        ),
        grid: false,
        items,
    })
}

/// A panel per encoding, a line per environment.
fn series_figure(t: Trait, series: &[SeriesByEnvironment]) -> BandFigure {
    BandFigure {
        title: None,
        panels: series
            .iter()
            .map(|s| Panel {
                title: super::dynamics::runs_label(&format!("{} encoding", s.encoding), s.runs),
                x_label: "generation".into(),
                y_label: format!("h² of {t} (g → g+1)"),
                lines: s
                    .series
                    .iter()
                    .enumerate()
                    .map(|(k, (name, bands))| Line {
                        label: name.clone(),
                        colour: plots::colour(k),
                        bands: bands.clone(),
                    })
                    .collect(),
                zero_line: true,
            })
            .collect(),
        columns: series.len().min(3),
        panel_size: (520, 360),
    }
}

/// Each encoding's first `NORM_LINES` robots of generation 0 evaluated in every environment.
fn reaction_norms(c: &Contents, environments: &[String], t: Trait) -> ReactionNorms {
    let panels = c
        .encodings
        .iter()
        .map(|encoding| {
            let lines = c
                .dataset
                .runs_of(encoding)
                .flat_map(|run| {
                    run.generations
                        .first()
                        .into_iter()
                        .flatten()
                        .filter_map(|i| {
                            let values = run.environments.values.get(&i.id)?;
                            environments
                                .iter()
                                .map(|name| {
                                    let k =
                                        run.environments.names.iter().position(|n| n == name)?;
                                    values.get(k)?.as_ref()?[t.index()]
                                })
                                .collect::<Option<Vec<f64>>>()
                        })
                })
                .take(NORM_LINES)
                .collect();
            NormPanel {
                title: format!("{encoding} encoding"),
                lines,
                colour: c.colour(encoding),
            }
        })
        .collect();
    ReactionNorms {
        environments: environments.to_vec(),
        y_label: t.label(),
        panels,
    }
}
