//! The heritability estimates several sections show, computed once: the summary on top and the sections of
//! evidence below read the same numbers.

use super::assemble::Contents;
use crate::stats::animal::Inheritance;
use crate::study::animal::{self, AnimalRow};
use crate::study::encoding_comparison::{ComparisonRow, comparison_rows};
use crate::study::first_generation::{HeritabilityRow, heritability_rows};
use crate::study::realised::{self, RealisedRow};
use crate::study::summary::Sources;
use crate::traits::Trait;

/// Every estimate of h² the report shows in more than one place.
pub(super) struct Heritabilities {
    /// The paper's estimator, generation 1 on 0, of every trait analysed.
    pub(super) first: Vec<HeritabilityRow>,
    /// Its differences between encodings.
    pub(super) comparisons: Vec<ComparisonRow>,
    /// The animal model under each relationship matrix that could be fitted.
    pub(super) animal: Vec<(Inheritance, Vec<AnimalRow>)>,
    /// The realised heritability of fitness.
    pub(super) realised: Vec<RealisedRow>,
}

impl Heritabilities {
    /// Computes them; an animal model that cannot be fitted leaves a note.
    pub(super) fn compute(c: &mut Contents) -> Heritabilities {
        let bootstrap = &c.options.bootstrap;
        let first = heritability_rows(c.dataset, &c.traits, 1, bootstrap);
        let comparisons = comparison_rows(c.dataset, &first, 1, bootstrap);
        let traits = animal_traits(c);
        let mut animal = Vec::new();
        for inheritance in [Inheritance::Mendelian, Inheritance::Mosaic] {
            match animal::animal_rows(c.dataset, &traits, inheritance, |_| {}) {
                Ok(rows) => animal.push((inheritance, rows)),
                Err(e) => c
                    .notes
                    .push(format!("No {} animal model: {e}", inheritance.name())),
            }
        }
        let mut h = Heritabilities {
            first,
            comparisons,
            animal,
            realised: Vec::new(),
        };
        h.realised = realised::realised_rows(c.dataset, bootstrap, h.mendelian());
        h
    }

    /// The animal model under Mendelian relationships, which the summary and the realised h² stand beside.
    pub(super) fn mendelian(&self) -> Option<&[AnimalRow]> {
        self.animal
            .iter()
            .find(|(i, _)| *i == Inheritance::Mendelian)
            .map(|(_, rows)| rows.as_slice())
    }

    /// What the summary is made from.
    pub(super) fn sources(&self) -> Sources<'_> {
        Sources {
            first: &self.first,
            comparisons: &self.comparisons,
            animal: self.mendelian(),
            realised: &self.realised,
        }
    }
}

/// Fitness and the paper's traits (those analysed, and speed always): the animal model's traits.
fn animal_traits(c: &Contents) -> Vec<Trait> {
    let mut traits = vec![Trait::FITNESS];
    traits.extend(
        c.options
            .space
            .iter()
            .copied()
            .filter(|t| *t != Trait::FITNESS && (c.traits.contains(t) || *t == Trait::SPEED)),
    );
    traits
}
