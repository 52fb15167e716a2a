//! Variation: random genesis, then crossover and mutation of selected parents, with every random stream
//! derived from (seed, purpose, generation, position) so that offspring never depend on evaluation order.

use super::selection::{Fitness, select_parents};
use crate::config::Config;
use anyhow::Context;
use rand::RngExt;
use robot::encoding::breed_at;
use robot::rng::{Purpose, stream};
use robot::{DecodeSettings, Encoding, Genotype, Shares};

/// A child and the positions of its parents in the previous generation.
#[derive(Debug, Clone)]
pub struct Offspring {
    /// The child's genotype.
    pub genotype: Genotype,
    /// Positions of the first and second parent.
    pub parents: (usize, usize),
    /// The first parent's shares of it.
    pub shares: Shares,
}

/// Makes the individuals of a run from its config and seed; what is particular to the encoding is the
/// [`Encoding`]'s.
///
/// An encoding may keep run-wide state (the innovation registry of a CPPN): children of a generation are
/// bred in position order ([`Breeder::breed`]), and the state is saved with every generation
/// ([`Breeder::encoding_state`]) and restored on resume ([`Breeder::restore`]).
pub struct Breeder {
    seed: u64,
    tournament_size: usize,
    encoding: Box<dyn Encoding>,
}

impl Breeder {
    /// A breeder for one run, with fresh run-wide state.
    pub fn new(config: &Config, seed: u64) -> Breeder {
        Breeder {
            seed,
            tournament_size: config.tournament_size as usize,
            encoding: config.encoding.build(&config.encoding_params()),
        }
    }

    /// The random individual at `position` of generation 0.
    pub fn genesis(&self, position: u32) -> Genotype {
        let mut rng = stream(self.seed, Purpose::Genesis, 0, position.into());
        self.encoding.random(&mut rng)
    }

    /// The `size` children of `generation` (> 0), bred from the previous generation in position order.
    pub fn breed(
        &mut self,
        generation: u32,
        size: u32,
        parents: &[(Genotype, Fitness)],
    ) -> anyhow::Result<Vec<Offspring>> {
        self.encoding.begin_generation();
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
        let bred = breed_at(
            self.encoding.as_mut(),
            self.seed,
            (generation, position),
            (&parents[a].0, fitness[a]),
            (&parents[b].0, fitness[b]),
        )
        .with_context(|| format!("parents {a} and {b} of generation {generation}"))?;
        Ok(Offspring {
            genotype: bred.genotype,
            parents: (a, b),
            shares: bred.shares,
        })
    }

    /// What the encoding needs to continue exactly, saved with each generation once it is bred (the
    /// innovation registry as JSON for the encodings with a CPPN, nothing for the tree encoding).
    pub fn encoding_state(&self) -> Option<String> {
        self.encoding.encoding_state()
    }

    /// Restores the state saved with the generation a resumed run continues from.
    pub fn restore(&mut self, state: Option<&str>) -> anyhow::Result<()> {
        self.encoding
            .restore(state)
            .context("the database's last stored generation cannot be continued")
    }

    /// The decode settings sent to workers with every evaluation.
    pub fn decode_settings(&self) -> DecodeSettings {
        self.encoding.decode_settings()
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
            (n % 7 != 3).then_some((n % 101) as f64 + p as f64 * 0.001)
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
        // Changed by the fidelity fixes only (no joint on a joint; crossover children within
        // [min_modules, max_modules]): with joints allowed on joints and the old window
        // [min(min_modules, size of the first parent), max_modules], the hash was 1_957_586_902_465_105_727.
        assert_eq!(bred_hash(&config("tree"), 11), 14_109_854_583_294_363_751);
    }

    #[test]
    fn the_lsystem_encoding_breeds_what_it_always_bred() {
        assert_eq!(
            bred_hash(&config("lsystem"), 11),
            16_360_846_028_947_399_882
        );
    }

    #[test]
    fn the_hybrid_encoding_breeds_what_it_first_bred() {
        // Changed by the fidelity fixes only, as for the tree encoding (before: 11_372_150_993_677_139_406).
        assert_eq!(bred_hash(&config("hybrid"), 11), 15_430_518_314_779_117_494);
    }

    /// A revolve profile (the original code's choices) with the golden test's population.
    fn revolve(name: &str) -> Config {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments");
        let (mut c, _) = Config::load(&dir.join(name)).unwrap();
        c.population_size = 12;
        c
    }

    #[test]
    fn the_revolve_profiles_breed_what_they_first_bred() {
        let hashes = [
            "paper-tree-revolve.toml",
            "paper-lsystem-revolve.toml",
            "paper-hybrid-revolve.toml",
        ]
        .map(|name| bred_hash(&revolve(name), 11));
        assert_eq!(
            hashes,
            [
                1_328_526_717_910_759_947,
                7_824_696_604_962_787_613,
                742_674_840_633_663_425
            ]
        );
    }

    #[test]
    fn a_resumed_hybrid_breeder_breeds_as_the_uninterrupted_one() {
        let c = config("hybrid");
        let mut first = Breeder::new(&c, 5);
        let parents: Vec<(Genotype, Fitness)> = (0..12)
            .map(|p| (first.genesis(p), Some(f64::from(p))))
            .collect();
        let a = first.breed(1, 12, &parents).unwrap();
        let mut resumed = Breeder::new(&c, 5);
        resumed.restore(first.encoding_state().as_deref()).unwrap();
        let next: Vec<(Genotype, Fitness)> =
            a.into_iter().map(|o| (o.genotype, Some(1.0))).collect();
        let x = first.breed(2, 12, &next).unwrap();
        let y = resumed.breed(2, 12, &next).unwrap();
        let json = |v: &[Offspring]| v.iter().map(|o| o.genotype.to_json()).collect::<Vec<_>>();
        assert_eq!(json(&x), json(&y));
        assert!(resumed.restore(None).is_err());
        let tree = (Breeder::new(&config("tree"), 5).genesis(0), Some(0.0));
        let mixed = vec![parents[0].clone(), tree.clone(), tree];
        let e = format!("{:#}", first.breed(3, 3, &mixed).unwrap_err());
        assert!(e.contains("tree") && e.contains("hybrid"), "{e}");
    }
}
