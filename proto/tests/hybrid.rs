//! Hybrid genotypes through the wire: evolved genomes round-trip bit for bit, and a bad body or CPPN is a
//! typed error whose message names the problem.

use proptest::prelude::*;
use prost::Message;
use proto::convert::*;
use proto::v1;
use robot::body::MAX_MODULES;
use robot::cppn::{CppnParams, InnovationRegistry};
use robot::rng::{Purpose, stream};
use robot::{Genotype, HybridGenome, HybridParams, TreeParams};

fn wire<M: Message + Default>(m: &M) -> M {
    M::decode(m.encode_to_vec().as_slice()).expect("our own encoding decodes")
}

fn params() -> HybridParams {
    HybridParams {
        body: TreeParams {
            p_add_module: 0.6,
            ..TreeParams::default()
        },
        cppn: CppnParams {
            p_add_node: 0.3,
            p_add_link: 0.3,
            ..CppnParams::default()
        },
        ..HybridParams::default()
    }
}

/// A genome after `steps` crossovers with a fresh random genome and mutations, so that bodies change and
/// hidden nodes and new links occur.
fn evolved(seed: u64, steps: u64) -> HybridGenome {
    let p = params();
    let mut registry = InnovationRegistry::new();
    let mut g = HybridGenome::random(&p, &mut stream(seed, Purpose::Genesis, 0, 0));
    for k in 0..steps {
        registry.begin_generation();
        let other = HybridGenome::random(&p, &mut stream(seed, Purpose::Genesis, 0, k + 1));
        g = g
            .crossover(
                Some(1.0),
                &other,
                Some(0.5),
                &p,
                &mut stream(seed, Purpose::Crossover, k, 0),
            )
            .mutate(
                &p,
                &mut registry,
                &mut stream(seed, Purpose::Mutation, k, 0),
            );
    }
    g
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(300))]

    #[test]
    fn evolved_genomes_round_trip_bit_for_bit(seed: u64, steps in 0u64..20) {
        let g = evolved(seed, steps);
        let back = hybrid_genome_from_proto(&wire(&hybrid_genome_to_proto(&g)), MAX_MODULES).unwrap();
        prop_assert_eq!(&back, &g);
        let bits = |g: &HybridGenome| g.cppn.links().iter().map(|l| l.weight.to_bits()).collect::<Vec<_>>();
        prop_assert_eq!(bits(&back), bits(&g));
        let genotype = Genotype::Hybrid(g);
        prop_assert_eq!(
            genotype_from_proto(&wire(&genotype_to_proto(&genotype)), MAX_MODULES).unwrap(),
            genotype.clone()
        );
        prop_assert_eq!(Genotype::from_json(&genotype.to_json()).unwrap(), genotype);
    }
}

/// The error for an evolved genome changed by `edit`, with its message.
fn bad(edit: impl FnOnce(&mut v1::HybridGenome)) -> String {
    let mut g = hybrid_genome_to_proto(&evolved(3, 15));
    edit(&mut g);
    let genotype = v1::Genotype {
        encoding: Some(v1::genotype::Encoding::Hybrid(g)),
    };
    genotype_from_proto(&wire(&genotype), MAX_MODULES)
        .unwrap_err()
        .to_string()
}

#[test]
fn bad_hybrid_genomes_name_the_problem() {
    assert_eq!(bad(|g| g.body = None), "missing hybrid.body");
    assert_eq!(bad(|g| g.cppn = None), "missing hybrid.cppn");
    let genes = bad(|g| {
        g.body.as_mut().unwrap().modules[0].oscillator = Some(v1::Oscillator {
            period: 1.0,
            phase: 0.0,
            amplitude: 0.5,
        })
    });
    assert!(
        genes.contains("core") && genes.contains("oscillator"),
        "{genes}"
    );
    let weight = bad(|g| g.cppn.as_mut().unwrap().links[0].weight = f64::NAN);
    assert!(
        weight.starts_with("invalid hybrid genome: cppn: "),
        "{weight}"
    );
    let small = hybrid_genome_to_proto(&evolved(3, 15));
    let n = small.body.as_ref().unwrap().modules.len();
    if n > 1 {
        let e = hybrid_genome_from_proto(&small, n - 1)
            .unwrap_err()
            .to_string();
        assert!(e.contains("limit"), "{e}");
    }
}
