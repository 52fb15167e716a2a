//! The animal model: heritability from the whole pedigree at once, by REML.
//!
//! y = Xb + Za + e with breeding values a ~ N(0, A σ²_A) over the numerator relationship matrix A of the
//! pedigree and residuals e ~ N(0, I σ²_E). Where the offspring-on-midparent slope uses one generation and its
//! parents, this uses every relative of every recorded animal, and it accounts for selection when the
//! pedigree reaches back to the unselected base (Henderson 1975; Lynch & Walsh 1998, ch. 26-27).
//!
//! - [`pedigree`]: checking and ordering the pedigree, inbreeding (Meuwissen & Luo 1992), A⁻¹ (Henderson's
//!   rules), log|A|, for Mendelian inheritance or for children that are mosaics of their parents in
//!   measured shares.
//! - [`fixed`]: the design of the fixed effects (intercept, generation, run).
//! - [`equations`]: the mixed-model equations and their sparse Cholesky factorisation (faer, AMD ordering).
//! - [`reml`]: the profile REML likelihood of h², its maximum, standard error and profile interval.
//! - [`bivariate`]: two traits on the same animals (a trait in two environments): G₀ and R₀ by REML through
//!   the canonical transformation, and the genetic correlation with its profile interval.

pub mod bivariate;
pub mod equations;
pub mod fixed;
pub mod pedigree;
pub mod reml;
mod search;

pub use bivariate::{
    BivariateError, BivariateEstimate, BivariateModel, CorrelationInterval, GeneticCorrelation,
    NoGeneticCorrelation,
};
pub use pedigree::{
    CLONE_VARIANCE, Inheritance, Pedigree, PedigreeError, PedigreeRecord, UnknownParents,
};
pub use reml::{
    AnimalModel, Boundary, Counts, Estimate, Fit, ModelError, NotEstimable, Observation, Outcome,
    ProfileInterval,
};
