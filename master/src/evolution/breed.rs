//! Variation: random genesis, then crossover and mutation of selected parents, with every random stream
//! derived from (seed, purpose, generation, position) so that offspring never depend on evaluation order.

use super::selection::{Fitness, select_parents};
use crate::config::{Config, Encoding};
use anyhow::{Context, bail};
use rand::RngExt;
use robot::rng::{Purpose, stream};
use robot::tree::TreeGenome;
use robot::{DecodeSettings, Genotype, InnovationRegistry, LSystemGenome, LSystemParams};

/// A child and the positions of its parents in the previous generation.
#[derive(Debug, Clone)]
pub struct Offspring {
    /// The child's genotype.
    pub genotype: Genotype,
    /// Positions of the first and second parent.
    pub parents: (usize, usize),
}

/// Makes the individuals of a run from its config and seed.
///
/// The L-system encoding keeps one innovation registry per run: children of a generation are bred in
/// position order ([`Breeder::breed`]), and the registry's state is saved with every generation
/// ([`Breeder::encoding_state`]) and restored on resume ([`Breeder::restore`]).
pub struct Breeder {
    seed: u64,
    encoding: Encoding,
    tournament_size: usize,
    tree: robot::TreeParams,
    lsystem: LSystemParams,
    registry: InnovationRegistry,
}

impl Breeder {
    /// A breeder for one run, with a fresh innovation registry.
    pub fn new(config: &Config, seed: u64) -> Breeder {
        Breeder {
            seed,
            encoding: config.encoding,
            tournament_size: config.tournament_size as usize,
            tree: config.tree.clone(),
            lsystem: config.lsystem.clone(),
            registry: InnovationRegistry::new(),
        }
    }

    /// The random individual at `position` of generation 0.
    pub fn genesis(&self, position: u32) -> Genotype {
        let mut rng = stream(self.seed, Purpose::Genesis, 0, position.into());
        match self.encoding {
            Encoding::Tree => Genotype::Tree(TreeGenome::random(&self.tree, &mut rng)),
            Encoding::LSystem => Genotype::LSystem(LSystemGenome::random(&self.lsystem, &mut rng)),
        }
    }

    /// The `size` children of `generation` (> 0), bred from the previous generation in position order.
    pub fn breed(
        &mut self,
        generation: u32,
        size: u32,
        parents: &[(Genotype, Fitness)],
    ) -> anyhow::Result<Vec<Offspring>> {
        // The same structural CPPN change gets the same numbers within this generation only.
        self.registry.begin_generation();
        (0..size)
            .map(|p| self.offspring(generation, p, parents))
            .collect()
    }

    /// The child at `position` of `generation` (> 0), bred from the previous generation.
    fn offspring(
        &mut self,
        generation: u32,
        position: u32,
        parents: &[(Genotype, Fitness)],
    ) -> anyhow::Result<Offspring> {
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
            (Genotype::LSystem(x), Genotype::LSystem(y)) => {
                Genotype::LSystem(x.crossover(fitness[a], y, fitness[b], &mut cross).mutate(
                    &self.lsystem,
                    &mut self.registry,
                    &mut mutate,
                ))
            }
            (x, y) => bail!(
                "parents {a} and {b} of generation {generation} have encodings {} and {}: a run has one encoding",
                x.encoding(),
                y.encoding()
            ),
        };
        Ok(Offspring {
            genotype,
            parents: (a, b),
        })
    }

    /// What the encoding needs to continue exactly, saved with each generation once it is bred: the
    /// innovation registry (JSON) for the L-system encoding, nothing for the tree encoding.
    pub fn encoding_state(&self) -> Option<String> {
        match self.encoding {
            Encoding::Tree => None,
            Encoding::LSystem => Some(self.registry.to_json()),
        }
    }

    /// Restores the state saved with the generation a resumed run continues from.
    pub fn restore(&mut self, state: Option<&str>) -> anyhow::Result<()> {
        match (self.encoding, state) {
            (Encoding::Tree, _) => Ok(()),
            (Encoding::LSystem, Some(s)) => {
                self.registry = InnovationRegistry::from_json(s)
                    .context("the stored innovation registry cannot be restored")?;
                Ok(())
            }
            (Encoding::LSystem, None) => {
                bail!(
                    "the last stored generation has no innovation registry: the database is damaged"
                )
            }
        }
    }

    /// The decode settings sent to workers with every evaluation.
    pub fn decode_settings(&self) -> DecodeSettings {
        match self.encoding {
            Encoding::Tree => DecodeSettings::default().with_max_modules(self.tree.max_modules),
            Encoding::LSystem => self.lsystem.decode_settings(),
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
        self.decode_settings().max_modules
    }
}

#[cfg(test)]
mod golden {
    //! Pins what a run breeds, so that a refactor of the encodings is proven not to change any genotype,
    //! parent or saved state.

    use super::*;

    /// FNV-1a: a fixed, dependency-free hash of the bred text.
    fn fnv(hash: &mut u64, bytes: &[u8]) {
        for b in bytes {
            *hash ^= u64::from(*b);
            *hash = hash.wrapping_mul(0x0100_0000_01b3);
        }
    }

    /// Hash of genesis and three bred generations of a 12-robot run, with a made-up fitness per robot
    /// (some failed) so that selection and the L-system's fitness-aware crossover are exercised.
    pub(crate) fn bred_hash(config: &Config, seed: u64) -> u64 {
        let mut h = 0xcbf2_9ce4_8422_2325;
        let size = 12;
        let mut breeder = Breeder::new(config, seed);
        let fit = |g: &Genotype, p: usize| -> Fitness {
            let n = g.to_json().len();
            (n % 7 != 3).then(|| (n % 101) as f64 + p as f64 * 0.001)
        };
        let mut parents: Vec<(Genotype, Fitness)> = (0..size)
            .map(|p| {
                let g = breeder.genesis(p as u32);
                let f = fit(&g, p);
                (g, f)
            })
            .collect();
        for (g, _) in &parents {
            fnv(&mut h, g.to_json().as_bytes());
        }
        fnv(&mut h, format!("{:?}", breeder.encoding_state()).as_bytes());
        for generation in 1..=3 {
            let born = breeder.breed(generation, size as u32, &parents).unwrap();
            for o in &born {
                fnv(&mut h, o.genotype.to_json().as_bytes());
                fnv(&mut h, format!("{:?}", o.parents).as_bytes());
            }
            fnv(&mut h, format!("{:?}", breeder.encoding_state()).as_bytes());
            parents = born
                .into_iter()
                .enumerate()
                .map(|(p, o)| {
                    let f = fit(&o.genotype, p);
                    (o.genotype, f)
                })
                .collect();
        }
        h
    }

    fn config(encoding: &str) -> Config {
        Config::parse(&format!(
            "name = \"g\"\nencoding = \"{encoding}\"\nseed = 11\npopulation_size = 12\ndatabase = \"g.sqlite\"\n"
        ))
        .unwrap()
    }

    #[test]
    fn the_tree_encoding_breeds_what_it_always_bred() {
        assert_eq!(bred_hash(&config("tree"), 11), 1_957_586_902_465_105_727);
    }

    #[test]
    fn the_lsystem_encoding_breeds_what_it_always_bred() {
        assert_eq!(bred_hash(&config("lsystem"), 11), 16_360_846_028_947_399_882);
    }
}
