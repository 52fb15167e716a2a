//! The estimators beyond the paper's slope: the animal model over the whole pedigree, the realised
//! heritability, and the genetic correlations between traits.

use super::super::Section;
use super::super::analyses::Heritabilities;
use super::super::assemble::Contents;
use crate::study::animal::{self, AnimalRow};
use crate::study::genetic_correlations::{
    Generations, correlation_matrices, pairs_table as correlation_pairs_table,
};
use crate::study::realised;
use crate::traits::Trait;

/// The animal model (when it can be fitted), the realised heritability and the genetic correlations (with
/// two traits or more).
pub(in crate::report) fn sections(c: &mut Contents, h: &Heritabilities) -> Vec<Section> {
    let mut sections: Vec<Section> = animal_model(c, h).into_iter().collect();
    sections.push(realised_heritability(c, h));
    sections.extend(genetic_correlations(c));
    sections
}

/// The animal model of fitness and the paper's traits under both relationship matrices.
fn animal_model(c: &mut Contents, h: &Heritabilities) -> Option<Section> {
    if h.animal.is_empty() {
        return None;
    }
    let all: Vec<AnimalRow> = h.animal.iter().flat_map(|(_, rows)| rows.clone()).collect();
    let table = animal::animal_table(&all);
    // A row per run as well as per pool: hundreds at the paper's scale, whose pooled rows the summary shows.
    let folded = table.rows.len() > 30;
    Some(Section {
        id: "animal-model",
        title: "Animal model".into(),
        intro: "Heritability by REML over each run's whole pedigree (generation a fixed effect) and over \
                the runs of an encoding pooled (run and generation fixed), with two relationship matrices: \
                Mendelian, each parent giving half of the child, and mosaic, each parent giving the share \
                of the child's genes crossover gave it (stored with each child, or recovered by breeding \
                it again). Both fits have the same records and parameters, so the higher log-likelihood \
                is the matrix the data support (docs/animal-model.md)."
            .into(),
        grid: false,
        items: vec![c.table(
            table,
            None,
            "One row per trait, relationship matrix and run or pool; h² with its SE and 95 % \
             profile-likelihood interval, σ²_A, σ²_E and the log-likelihood, or why h² is not estimable.",
            folded,
        )],
    })
}

fn realised_heritability(c: &mut Contents, h: &Heritabilities) -> Section {
    let table = realised::realised_table(&h.realised);
    Section {
        id: "realised-heritability",
        title: "Realised heritability".into(),
        intro: "The heritability of fitness the runs realised: the slope through the origin of the cumulative \
                response on the cumulative selection differential over the generations (Falconer & Mackay, \
                ch. 11), with its 95 % interval under drift and the sampling error of generation means, beside \
                the paper's estimator (generation 1 on 0) and the animal model (REML, whole pedigree)."
            .into(),
        grid: false,
        items: vec![c.table(
            table,
            None,
            "One row per run and, with two runs or more, per encoding pooled; cumulative S and R are those at \
             the last generation (the mean over runs when pooled); the per-generation slope is Σ S R / Σ S².",
            false,
        )],
    }
}

/// Genetic correlations between the paper's traits (those analysed), per encoding.
fn genetic_correlations(c: &mut Contents) -> Option<Section> {
    let shown: Vec<Trait> = c
        .options
        .space
        .iter()
        .copied()
        .filter(|t| c.traits.contains(t) || *t == Trait::SPEED)
        .collect();
    if shown.len() < 2 {
        return None;
    }
    let mut items = Vec::new();
    let mut all = Vec::new();
    for generations in [Generations::First, Generations::All] {
        let matrices = correlation_matrices(c.dataset, &shown, generations, &c.options.bootstrap);
        for m in &matrices {
            let explanation = format!(
                "r_A with its 95 % bootstrap interval over families, {}; \"not estimable\" where a \
                 trait's midparent-offspring covariance is ≤ 0 (the long table says which).",
                generations.label()
            );
            items.push(c.table(
                m.table(),
                None,
                &explanation,
                generations == Generations::All,
            ));
        }
        all.extend(matrices);
    }
    items.push(c.table(
        correlation_pairs_table(&all),
        None,
        "Every pair with its covariances, interval and notes.",
        true,
    ));
    Some(Section {
        id: "genetic-correlations",
        title: "Genetic correlations".into(),
        intro: "Falconer's estimator from midparent-offspring cross-covariances, symmetrised: \
                r_A = ½ [cov(X_mp, Y_o) + cov(Y_mp, X_o)] / √(cov(X_mp, X_o) cov(Y_mp, Y_o)), each run's \
                offspring generation centred on its own means, runs of an encoding pooled. Selection on \
                fitness changes the parents' covariances, so traits correlated with fitness are read with \
                care (see the README)."
            .into(),
        grid: false,
        items,
    })
}
