//! Variation: random genesis, then crossover and mutation of selected parents, with every random stream
//! derived from (seed, purpose, generation, position) so that offspring never depend on evaluation order.

use super::selection::{Fitness, select_parents};
use crate::config::{Config, Encoding};
use rand::RngExt;
use robot::Genotype;
use robot::rng::{Purpose, stream};
use robot::tree::TreeGenome;

/// A child and the positions of its parents in the previous generation.
#[derive(Debug, Clone)]
pub struct Offspring {
    /// The child's genotype.
    pub genotype: Genotype,
    /// Positions of the first and second parent.
    pub parents: (usize, usize),
}

/// Makes the individuals of a run from its config and seed.
pub struct Breeder {
    seed: u64,
    encoding: Encoding,
    tournament_size: usize,
    tree: robot::TreeParams,
}

impl Breeder {
    /// A breeder for one run.
    pub fn new(config: &Config, seed: u64) -> Breeder {
        Breeder {
            seed,
            encoding: config.encoding,
            tournament_size: config.tournament_size as usize,
            tree: config.tree.clone(),
        }
    }

    /// The random individual at `position` of generation 0.
    pub fn genesis(&self, position: u32) -> Genotype {
        let mut rng = stream(self.seed, Purpose::Genesis, 0, position.into());
        match self.encoding {
            Encoding::Tree => Genotype::Tree(TreeGenome::random(&self.tree, &mut rng)),
        }
    }

    /// The child at `position` of `generation` (> 0), bred from the previous generation.
    pub fn offspring(
        &self,
        generation: u32,
        position: u32,
        parents: &[(Genotype, Fitness)],
    ) -> Offspring {
        let (g, p) = (generation.into(), position.into());
        let fitness: Vec<Fitness> = parents.iter().map(|(_, f)| *f).collect();
        let mut select = stream(self.seed, Purpose::Selection, g, p);
        let (a, b) = select_parents(&mut select, &fitness, self.tournament_size);
        let mut cross = stream(self.seed, Purpose::Crossover, g, p);
        let mut mutate = stream(self.seed, Purpose::Mutation, g, p);
        let genotype = match (&parents[a].0, &parents[b].0) {
            (Genotype::Tree(x), Genotype::Tree(y)) => Genotype::Tree(
                x.crossover(y, &self.tree, &mut cross)
                    .mutate(&self.tree, &mut mutate),
            ),
        };
        Offspring {
            genotype,
            parents: (a, b),
        }
    }

    /// The seed sent with the evaluation of the individual at `position` of `generation`.
    pub fn eval_seed(&self, generation: u32, position: u32) -> u64 {
        stream(
            self.seed,
            Purpose::Simulation,
            generation.into(),
            position.into(),
        )
        .random()
    }

    /// Largest body the encoding may produce (sent to workers as a decode setting).
    pub fn max_modules(&self) -> usize {
        self.tree.max_modules
    }
}
