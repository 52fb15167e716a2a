//! The analyses of the paper (and a few it does not make) over a [`Dataset`](crate::dataset::Dataset).
//!
//! Only complete generations are used: in a run still being written, the generation being evaluated (and
//! everything after it) is left out, so an open run gives the same numbers as the finished run's prefix.

pub mod animal;
pub mod bivariate;
pub mod breeder;
pub mod encoding_comparison;
pub mod environment_heritability;
pub mod environments;
pub mod estimate;
pub mod extremes;
pub mod first_generation;
pub mod genetic_correlations;
pub mod overall;
pub mod pairs;
pub mod realised;
pub mod sensitivity;
pub mod series;
pub mod summary;
