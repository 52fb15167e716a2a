//! Properties of the hybrid encoding over many seeds: random, crossed and mutated genomes are valid
//! bodies within the limit with a CPG on every joint; the body varies exactly as the tree encoding's body
//! does; decoding is deterministic; genome files round-trip.

use proptest::prelude::*;
use robot::brain::Brain;
use robot::cppn::{CppnGenome, InnovationRegistry};
use robot::rng::{Purpose, stream};
use robot::{Body, DecodeSettings, Genotype, HybridGenome, HybridParams, TreeGenome};

const CASES: u32 = 1000;

fn fail(e: impl std::fmt::Display) -> TestCaseError {
    TestCaseError::fail(e.to_string())
}

/// Decodes `g` and checks the robot: a body within the limit, one CPG oscillator per joint, finite weights.
fn assert_valid(g: &HybridGenome, settings: &DecodeSettings) -> Result<(), TestCaseError> {
    let p = g.decode(settings).map_err(fail)?;
    prop_assert!(p.body.size() <= settings.max_modules);
    let Brain::Cpg(net) = &p.brain else {
        return Err(fail("a hybrid's brain is a CPG"));
    };
    prop_assert_eq!(net.oscillator_weights.len(), p.body.joint_count());
    prop_assert!(net.oscillator_weights.iter().all(|w| w.is_finite()));
    prop_assert!(
        net.connections
            .iter()
            .all(|c| c.weight.is_finite() && c.from < c.to)
    );
    let rebuilt =
        CppnGenome::new(g.cppn.hidden().to_vec(), g.cppn.links().to_vec()).map_err(fail)?;
    prop_assert_eq!(&rebuilt, &g.cppn);
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    #[test]
    fn random_crossed_and_mutated_genomes_are_valid_robots(seed: u64, generations in 1u64..12) {
        let p = HybridParams::default();
        let settings = p.decode_settings();
        let mut registry = InnovationRegistry::new();
        let mut pop: Vec<HybridGenome> = (0..4)
            .map(|i| HybridGenome::random(&p, &mut stream(seed, Purpose::Genesis, 0, i)))
            .collect();
        for g in &pop {
            assert_valid(g, &settings)?;
        }
        for generation in 1..=generations {
            registry.begin_generation();
            pop = (0..4u64)
                .map(|i| {
                    let (a, b) = (&pop[i as usize], &pop[((i + 1) % 4) as usize]);
                    a.crossover(Some(1.0), b, None, &p, &mut stream(seed, Purpose::Crossover, generation, i))
                        .mutate(&p, &mut registry, &mut stream(seed, Purpose::Mutation, generation, i))
                })
                .collect();
            for g in &pop {
                assert_valid(g, &settings)?;
                // The paper's rule holds for the hybrid's body, as for the tree encoding's.
                prop_assert_eq!(g.body.joint_on_joint(), None);
            }
        }
    }

    #[test]
    fn the_body_grows_and_varies_as_the_tree_encodings_body(seed: u64) {
        let p = HybridParams::default();
        let genesis = |i| stream(seed, Purpose::Genesis, 0, i);
        let (h, t) = (HybridGenome::random(&p, &mut genesis(0)), TreeGenome::random(&p.body, &mut genesis(0)));
        prop_assert_eq!(&h.body, &t.root.shape());
        let (h2, t2) = (HybridGenome::random(&p, &mut genesis(1)), TreeGenome::random(&p.body, &mut genesis(1)));
        let mut registry = InnovationRegistry::new();
        let hc = h.crossover(None, &h2, None, &p, &mut stream(seed, Purpose::Crossover, 1, 0));
        let tc = t.crossover(&t2, &p.body, &mut stream(seed, Purpose::Crossover, 1, 0));
        prop_assert_eq!(&hc.body, &tc.root.shape());
        let hm = hc.mutate(&p, &mut registry, &mut stream(seed, Purpose::Mutation, 1, 0));
        let tm = tc.mutate(&p.body, &mut stream(seed, Purpose::Mutation, 1, 0));
        prop_assert_eq!(&hm.body, &tm.root.shape());
    }

    #[test]
    fn decoding_is_deterministic_and_files_round_trip(seed: u64) {
        let p = HybridParams::default();
        let g = HybridGenome::random(&p, &mut stream(seed, Purpose::Genesis, 0, 0));
        let settings = p.decode_settings();
        prop_assert_eq!(g.decode(&settings).unwrap(), g.decode(&settings).unwrap());
        prop_assert_eq!(&HybridGenome::from_json(&g.to_json()).unwrap(), &g);
        let genotype = Genotype::Hybrid(g);
        prop_assert_eq!(Genotype::from_json(&genotype.to_json()).unwrap(), genotype);
    }
}

#[test]
fn a_body_that_does_not_fit_is_rejected_when_decoded() {
    let p = HybridParams::default();
    let g = (0..100)
        .map(|i| HybridGenome::random(&p, &mut stream(1, Purpose::Genesis, 0, i)))
        .find(|g| g.body.size() > 3)
        .unwrap();
    let e = g
        .decode(&DecodeSettings::default().with_max_modules(3))
        .unwrap_err();
    assert!(e.to_string().starts_with("body: "), "{e}");
    assert!(Body::build(&g.body).is_ok());
    let e =
        HybridGenome::from_json(r#"{"body": {"module": "core"}, "cppn": {}, "x": 1}"#).unwrap_err();
    assert!(e.to_string().contains("unknown key \"x\""), "{e}");
    let e = HybridGenome::from_json(
        r#"{"body": {"module": "core", "oscillator": {}}, "cppn": {"nodes": [], "links": []}}"#,
    )
    .unwrap_err();
    assert!(e.to_string().contains("oscillator"), "{e}");
}
