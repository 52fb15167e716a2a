//! The report's sections, grouped by the question they answer; each function builds its sections through
//! [`Contents`](super::assemble::Contents), which collects the tables and figures to write.

pub(super) mod bookkeeping;
pub(super) mod dynamics;
pub(super) mod environments;
pub(super) mod estimators;
pub(super) mod first_generation;
pub(super) mod robots;
pub(super) mod summary;
