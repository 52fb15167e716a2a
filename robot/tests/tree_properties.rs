//! Properties of the tree encoding over thousands of seeds: every operator gives valid bodies within its
//! bounds, the same seed gives the same genome, and genome files round-trip bit for bit.

use proptest::prelude::*;
use robot::body::{self, Body};
use robot::brain::{Brain, Oscillator};
use robot::rng::{Purpose, StreamRng, stream};
use robot::{TreeGenome, TreeParams};

const CASES: u32 = 2000;

/// The paper's parameters, bodies that press against the module limit, and every step always on.
fn params(preset: u8) -> TreeParams {
    let base = TreeParams::default();
    match preset {
        0 => base,
        1 => TreeParams {
            random_size_mean: 40.0,
            random_size_sd: 12.0,
            ..base
        },
        _ => TreeParams {
            p_delete_subtree: 1.0,
            p_add_module: 1.0,
            p_duplicate_subtree: 1.0,
            p_swap_subtrees: 1.0,
            p_perturb_oscillators: 1.0,
            p_perturb_joint: 1.0,
            oscillator_sigma: 2.0,
            ..base
        },
    }
}

fn rng(seed: u64, purpose: Purpose, generation: u64, id: u64) -> StreamRng {
    stream(seed, purpose, generation, id)
}

/// Decodes, and checks the phenotype is a valid body within [lo, hi] with one in-range gene per joint.
fn assert_valid(g: &TreeGenome, lo: usize, hi: usize) -> Result<(), TestCaseError> {
    let p = g
        .decode(50)
        .map_err(|e| TestCaseError::fail(format!("{e}\n{}", g.to_json())))?;
    let size = p.body.size();
    prop_assert!(
        (lo..=hi).contains(&size),
        "size {size} outside [{lo}, {hi}]"
    );
    prop_assert!((1..=50).contains(&size));
    prop_assert_eq!(p.body.size(), g.root.size());
    let Brain::Oscillators(oscs) = &p.brain else {
        return Err(TestCaseError::fail(
            "tree genomes drive joints with oscillators",
        ));
    };
    prop_assert_eq!(oscs.len(), p.body.joint_count());
    Ok(())
}

fn assert_bit_exact(a: &TreeGenome, b: &TreeGenome) -> Result<(), TestCaseError> {
    prop_assert_eq!(a, b);
    let bits = |g: &TreeGenome| {
        let mut v = Vec::new();
        g.root.map(&mut |n| {
            if let Some(o) = n.payload {
                v.extend([o.period.to_bits(), o.phase.to_bits(), o.amplitude.to_bits()]);
            }
        });
        v
    };
    prop_assert_eq!(bits(a), bits(b));
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    #[test]
    fn random_genomes_are_valid_and_reproducible(seed: u64, id in 0u64..1000, preset in 0u8..2) {
        let p = params(preset);
        let g = TreeGenome::random(&p, &mut rng(seed, Purpose::Genesis, 0, id));
        assert_valid(&g, 1, 50)?;
        let again = TreeGenome::random(&p, &mut rng(seed, Purpose::Genesis, 0, id));
        assert_bit_exact(&g, &again)?;
    }

    #[test]
    fn mutation_chains_stay_valid_and_reproducible(seed: u64, steps in 1u64..12, preset in 0u8..3) {
        let p = params(preset);
        let mut g = TreeGenome::random(&p, &mut rng(seed, Purpose::Genesis, 0, 0));
        for k in 0..steps {
            let before = g.root.size();
            let child = g.mutate(&p, &mut rng(seed, Purpose::Mutation, k, 0));
            // Deletion never takes a body below min_modules, and one already below it never shrinks.
            assert_valid(&child, before.min(p.min_modules), p.max_modules)?;
            let again = g.mutate(&p, &mut rng(seed, Purpose::Mutation, k, 0));
            assert_bit_exact(&child, &again)?;
            g = child;
        }
    }

    #[test]
    fn crossover_children_stay_valid_and_reproducible(seed: u64, preset in 0u8..3) {
        let p = params(preset);
        let a = TreeGenome::random(&p, &mut rng(seed, Purpose::Genesis, 0, 0));
        let b = TreeGenome::random(&p, &mut rng(seed, Purpose::Genesis, 0, 1));
        let child = a.crossover(&b, &p, &mut rng(seed, Purpose::Crossover, 1, 0));
        assert_valid(&child, a.root.size().min(p.min_modules), p.max_modules)?;
        let again = a.crossover(&b, &p, &mut rng(seed, Purpose::Crossover, 1, 0));
        assert_bit_exact(&child, &again)?;
    }

    #[test]
    fn genome_files_round_trip_bit_for_bit(seed: u64, steps in 0u64..4) {
        let p = params(2);
        let mut g = TreeGenome::random(&params(0), &mut rng(seed, Purpose::Genesis, 0, 0));
        for k in 0..steps {
            g = g.mutate(&p, &mut rng(seed, Purpose::Mutation, k, 0));
        }
        let back = TreeGenome::from_json(&g.to_json()).map_err(|e| TestCaseError::fail(e.to_string()))?;
        assert_bit_exact(&g, &back)?;
        // The genes dropped, the same file is a body file of the same body.
        let shape = body::from_json(&body::to_json(&g.root)).map_err(|e| TestCaseError::fail(e.to_string()))?;
        prop_assert_eq!(&shape, &g.root.shape());
        prop_assert_eq!(Body::build(&shape).ok(), g.decode(50).ok().map(|ph| ph.body));
    }

    #[test]
    fn any_in_range_gene_round_trips(
        period in 0.25f64..=5.0,
        phase in 0.0f64..1.0,
        amplitude in 0.0f64..=1.0,
        bits in any::<u64>(),
    ) {
        // Also a gene drawn from raw bits, for values proptest's ranges seldom produce.
        let raw = f64::from_bits(bits >> 12 | 0x3FF0_0000_0000_0000) - 1.0;
        for osc in [Oscillator { period, phase, amplitude }, Oscillator { period: 0.25 + 4.75 * raw, phase: raw, amplitude: raw }] {
            let body = body::from_json(r#"{"module":"core","children":{"front":{"module":"joint","rotation":90}}}"#)
                .map_err(|e| TestCaseError::fail(e.to_string()))?;
            let g = TreeGenome::from_body(&body, &[osc]).map_err(|e| TestCaseError::fail(e.to_string()))?;
            let back = TreeGenome::from_json(&g.to_json()).map_err(|e| TestCaseError::fail(e.to_string()))?;
            assert_bit_exact(&g, &back)?;
        }
    }
}

proptest! {
    // Each case runs forty operators; the single-operator properties above carry the thousands of seeds.
    #![proptest_config(ProptestConfig::with_cases(CASES / 4))]

    #[test]
    fn a_short_evolution_stays_valid(seed: u64, preset in 0u8..3) {
        // Four lineages, five generations of crossover then mutation, as the master will run them.
        let p = params(preset);
        let mut pop: Vec<TreeGenome> = (0..4)
            .map(|id| TreeGenome::random(&p, &mut rng(seed, Purpose::Genesis, 0, id)))
            .collect();
        for generation in 1..=5 {
            pop = (0..4u64)
                .map(|id| {
                    let (a, b) = (&pop[id as usize], &pop[(id as usize + 1) % 4]);
                    let child = a.crossover(b, &p, &mut rng(seed, Purpose::Crossover, generation, id));
                    child.mutate(&p, &mut rng(seed, Purpose::Mutation, generation, id))
                })
                .collect();
            for g in &pop {
                assert_valid(g, 1, p.max_modules)?;
            }
        }
    }
}

proptest! {
    // Each case breeds eight lineages for ten generations; the single-operator properties above carry the
    // thousands of seeds.
    #![proptest_config(ProptestConfig::with_cases(CASES / 8))]

    #[test]
    fn no_joint_ever_carries_a_joint_unless_allowed_and_children_keep_the_size_window(
        seed: u64,
        preset in 0u8..3,
        allow: bool,
    ) {
        let p = TreeParams { allow_joint_on_joint: allow, ..params(preset) };
        let n = 8u64;
        let mut pop: Vec<TreeGenome> = (0..n)
            .map(|id| TreeGenome::random(&p, &mut rng(seed, Purpose::Genesis, 0, id)))
            .collect();
        for g in &pop {
            prop_assert!(allow || g.root.joint_on_joint().is_none(), "{}", g.to_json());
        }
        for generation in 1..=10 {
            let mut next = Vec::new();
            for id in 0..n {
                let (a, b) = (&pop[id as usize], &pop[((id + 3) % n) as usize]);
                let crossed = a.crossover(b, &p, &mut rng(seed, Purpose::Crossover, generation, id));
                // Within [min_modules, max_modules], or the original's fallback: a copy of the first parent.
                let size = crossed.root.size();
                prop_assert!(
                    (p.min_modules..=p.max_modules).contains(&size) || &crossed == a,
                    "crossover child of {size} modules"
                );
                let child = crossed.mutate(&p, &mut rng(seed, Purpose::Mutation, generation, id));
                let size = child.root.size();
                prop_assert!(size <= p.max_modules);
                prop_assert!(size >= crossed.root.size().min(p.min_modules));
                if !allow {
                    prop_assert_eq!(child.root.joint_on_joint(), None, "{}", child.to_json());
                    assert_valid(&child, 1, p.max_modules)?;
                }
                let settings = robot::DecodeSettings {
                    allow_joint_on_joint: true,
                    ..robot::DecodeSettings::default()
                };
                child.decode_with(&settings).map_err(|e| TestCaseError::fail(e.to_string()))?;
                next.push(child);
            }
            pop = next;
        }
    }
}

#[test]
fn allowing_a_joint_on_a_joint_lets_variation_make_chains() {
    // The setting does something: with it, chains of joints turn up in random growth and in evolution.
    let p = TreeParams {
        allow_joint_on_joint: true,
        ..params(2)
    };
    let mut chains = 0;
    for seed in 0..40 {
        let mut g = TreeGenome::random(&p, &mut rng(seed, Purpose::Genesis, 0, 0));
        for k in 0..5 {
            g = g.mutate(&p, &mut rng(seed, Purpose::Mutation, k, 0));
        }
        chains += usize::from(g.root.joint_on_joint().is_some());
    }
    assert!(chains > 10, "{chains}");
}

#[test]
fn a_joint_on_a_joint_is_refused_by_default_and_accepted_when_allowed() {
    let text = r#"{"module":"core","children":{"left":{"module":"brick","rotation":0,"children":{
        "front":{"module":"joint","rotation":90,"oscillator":{"period":1.0,"phase":0.0,"amplitude":0.5},
        "children":{"front":{"module":"joint","rotation":0,
            "oscillator":{"period":2.0,"phase":0.5,"amplitude":1.0}}}}}}}}"#;
    let genotype = robot::Genotype::from_json(text).unwrap();
    let e = genotype
        .decode(&robot::DecodeSettings::default())
        .unwrap_err();
    assert_eq!(
        e.to_string(),
        "joint at core.left.front.front hangs on a joint: a joint may not carry a joint \
         (decode.allow_joint_on_joint is off)"
    );
    let allowed = robot::DecodeSettings {
        allow_joint_on_joint: true,
        ..robot::DecodeSettings::default()
    };
    let p = genotype.decode(&allowed).unwrap();
    assert_eq!(p.body.joint_count(), 2);
    // The hybrid encoding's body follows the same rule.
    let body = body::from_json(
        r#"{"module":"core","children":{"front":{"module":"joint","rotation":0,
        "children":{"front":{"module":"joint","rotation":90}}}}}"#,
    )
    .unwrap();
    let params = robot::HybridParams::default();
    let hybrid = robot::HybridGenome {
        body,
        cppn: robot::CppnGenome::random(&params.cppn, &mut rng(1, Purpose::Genesis, 0, 0)),
    };
    let e = hybrid.decode(&params.decode_settings()).unwrap_err();
    assert!(e.to_string().contains("core.front.front"), "{e}");
    assert!(e.to_string().contains("hangs on a joint"), "{e}");
    assert!(hybrid.decode(&allowed).is_ok());
}
