//! Pure statistics: no database, no files, every function tested on known answers.

pub mod animal;
pub mod bootstrap;
pub mod compare;
pub mod diversity;
pub mod genetic_correlation;
pub mod heritability;
pub mod influence;
pub mod ols;
pub mod realised;
pub mod scale;
pub mod seed;
pub mod summary;
