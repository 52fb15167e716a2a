//! Selection and variation: everything that decides who the next generation is. Only the master runs it.

mod breed;
mod selection;

pub use breed::Breeder;
pub use selection::Fitness;
