//! Properties of the L-system encoding over thousands of seeds: every random, mutated, crossed or
//! arbitrary grammar develops into a valid body; development and decoding are deterministic; CPPN
//! variation keeps genomes acyclic with consistent innovation numbers; genome files round-trip.

use proptest::prelude::*;
use robot::DecodeSettings;
use robot::body::{Body, ModuleKind};
use robot::brain::Brain;
use robot::cppn::{CppnGenome, CppnParams, InnovationRegistry};
use robot::lsystem::operators::{crossover_grammar, mutate_grammar, random_grammar};
use robot::lsystem::{Grammar, LSystemGenome, LSystemParams, ModuleSymbol, Symbol, develop};
use robot::rng::{Purpose, StreamRng, stream};
use std::collections::BTreeMap;

const CASES: u32 = 2000;

fn rng(seed: u64, purpose: Purpose, generation: u64, id: u64) -> StreamRng {
    stream(seed, purpose, generation, id)
}

fn fail(e: impl std::fmt::Display) -> TestCaseError {
    TestCaseError::fail(e.to_string())
}

/// Develops `grammar` and checks the body: it lays out (no two modules in a cell), has at most
/// `max_modules` modules, no joint hangs on a joint, and the turtle's tree is what the body holds.
fn assert_valid_body(grammar: &Grammar, max_modules: usize) -> Result<Body, TestCaseError> {
    let tree = develop(grammar, max_modules);
    let body = Body::build_with_limit(&tree, max_modules).map_err(fail)?;
    prop_assert!(body.size() <= max_modules);
    prop_assert_eq!(body.size(), tree.size());
    for m in body.modules() {
        if let Some((p, slot)) = m.parent {
            let parent = body.modules()[p].kind;
            prop_assert!(parent.has_slot(slot));
            prop_assert!(
                !(parent == ModuleKind::Joint && m.kind == ModuleKind::Joint),
                "joint on a joint at {:?}",
                m.path
            );
        }
    }
    Ok(body)
}

/// An arbitrary grammar: rules of any symbols (C only where the rules allow it) and any length up to 40.
fn arbitrary_grammar() -> impl Strategy<Value = Grammar> {
    let symbol = (1usize..12).prop_map(|i| Symbol::ALL[i]);
    let rule = prop::collection::vec(symbol, 0..40);
    prop::array::uniform5(rule).prop_map(|mut rules| {
        rules[0].insert(0, Symbol::CORE);
        Grammar::new(rules).expect("C leads its rule and appears nowhere else")
    })
}

/// Checks a CPPN genome is valid on its own (acyclic, nothing dangling) and gives finite outputs.
fn assert_valid_cppn(g: &CppnGenome) -> Result<(), TestCaseError> {
    let rebuilt = CppnGenome::new(g.hidden().to_vec(), g.links().to_vec()).map_err(fail)?;
    prop_assert_eq!(&rebuilt, g);
    let net = g.compile();
    for k in 0..4 {
        let x = f64::from(k) - 1.5;
        let out = net.query([x, -x, 0.5 * x, 1.0, x * x, 0.0, -1.0, -1.0]);
        prop_assert!(out.is_finite() && out.abs() <= 1.0, "{out}");
    }
    Ok(())
}

/// Records every (innovation -> endpoints) and (hidden node id) seen, and fails on a number that
/// means two different things or lies beyond the registry's counters.
#[derive(Default)]
struct Ledger {
    links: BTreeMap<u64, (u64, u64)>,
}

impl Ledger {
    fn record(
        &mut self,
        g: &CppnGenome,
        registry: &InnovationRegistry,
    ) -> Result<(), TestCaseError> {
        for l in g.links() {
            prop_assert!(l.innovation < registry.next_innovation());
            let seen = *self.links.entry(l.innovation).or_insert((l.from, l.to));
            prop_assert_eq!(seen, (l.from, l.to), "innovation {} reused", l.innovation);
        }
        for n in g.hidden() {
            prop_assert!(n.id < registry.next_node());
        }
        Ok(())
    }
}

/// Structure-heavy CPPN parameters, so that short runs exercise every operator.
fn busy_cppn() -> CppnParams {
    CppnParams {
        p_add_node: 0.3,
        p_add_link: 0.3,
        p_remove_link: 0.1,
        p_perturb_weights: 0.2,
        p_change_activation: 0.1,
        weight_sigma: 3.0,
        ..CppnParams::default()
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(CASES))]

    #[test]
    fn random_grammars_develop_into_valid_bodies_deterministically(seed: u64, max_segments in 1usize..6) {
        let g = random_grammar(max_segments, &mut rng(seed, Purpose::Genesis, 0, 0));
        let again = random_grammar(max_segments, &mut rng(seed, Purpose::Genesis, 0, 0));
        prop_assert_eq!(&g, &again);
        let body = assert_valid_body(&g, 50)?;
        prop_assert_eq!(Some(body), Body::build(&develop(&again, 50)).ok());
        for (m, rule) in g.rules() {
            let segments = if m == ModuleSymbol::Core { rule.len() - 1 } else { rule.len() };
            prop_assert!(segments % 3 == 0 && (3..=3 * max_segments).contains(&segments));
        }
    }

    #[test]
    fn mutated_grammars_stay_valid(seed: u64, steps in 1u64..20) {
        let mut g = random_grammar(3, &mut rng(seed, Purpose::Genesis, 0, 0));
        for k in 0..steps {
            let (child, what) = mutate_grammar(&g, 0.59, &mut rng(seed, Purpose::Mutation, k, 0));
            let (again, what_again) = mutate_grammar(&g, 0.59, &mut rng(seed, Purpose::Mutation, k, 0));
            prop_assert_eq!(&child, &again);
            prop_assert_eq!(what, what_again);
            prop_assert_eq!(child.rule(ModuleSymbol::Core).first(), Some(&Symbol::CORE));
            assert_valid_body(&child, 50)?;
            g = child;
        }
    }

    #[test]
    fn crossed_grammars_take_every_rule_from_a_parent(seed: u64) {
        let a = random_grammar(3, &mut rng(seed, Purpose::Genesis, 0, 0));
        let b = random_grammar(3, &mut rng(seed, Purpose::Genesis, 0, 1));
        let (child, share) = crossover_grammar(&a, &b, &mut rng(seed, Purpose::Crossover, 1, 0));
        prop_assert_eq!(&child, &crossover_grammar(&a, &b, &mut rng(seed, Purpose::Crossover, 1, 0)).0);
        for m in ModuleSymbol::ALL {
            prop_assert!(child.rule(m) == a.rule(m) || child.rule(m) == b.rule(m));
        }
        // The first parent's share counts the symbols of the rules it gave: at least those only it has,
        // at most those it has too.
        let symbols = |from_a: &dyn Fn(ModuleSymbol) -> bool| -> f64 {
            ModuleSymbol::ALL.into_iter().filter(|&m| from_a(m)).map(|m| child.rule(m).len()).sum::<usize>() as f64
        };
        let only_a = symbols(&|m| child.rule(m) == a.rule(m) && child.rule(m) != b.rule(m));
        let as_a = symbols(&|m| child.rule(m) == a.rule(m));
        let given = share * child.len() as f64;
        prop_assert!(given >= only_a - 1e-9 && given <= as_a + 1e-9, "{share}: {only_a}..{as_a}");
        assert_valid_body(&child, 50)?;
    }

    #[test]
    fn arbitrary_grammars_develop_into_valid_bodies(g in arbitrary_grammar(), max_modules in 1usize..60) {
        let body = assert_valid_body(&g, max_modules)?;
        prop_assert_eq!(Some(body), Body::build_with_limit(&develop(&g, max_modules), max_modules).ok());
    }

    #[test]
    fn cppn_mutation_keeps_genomes_acyclic_and_numbers_consistent(seed: u64, steps in 1u64..25, busy: bool) {
        let params = if busy { busy_cppn() } else { CppnParams::default() };
        let mut registry = InnovationRegistry::new();
        let mut ledger = Ledger::default();
        let mut g = CppnGenome::random(&params, &mut rng(seed, Purpose::Genesis, 0, 0));
        ledger.record(&g, &registry)?;
        for k in 0..steps {
            registry.begin_generation();
            let before = registry.clone();
            let (child, op, _) = g.mutate(&params, &mut registry, &mut rng(seed, Purpose::Mutation, k, 0));
            // The same parent, stream and registry state give the same child and the same numbers.
            let mut replay = before.clone();
            let (again, op_again, _) = g.mutate(&params, &mut replay, &mut rng(seed, Purpose::Mutation, k, 0));
            prop_assert_eq!(&child, &again);
            prop_assert_eq!(op, op_again);
            prop_assert_eq!(&replay, &registry);
            assert_valid_cppn(&child)?;
            ledger.record(&child, &registry)?;
            g = child;
        }
    }

    #[test]
    fn cppn_crossover_keeps_the_fitter_topology(seed: u64, fa in prop::option::of(-5.0f64..5.0), fb in prop::option::of(-5.0f64..5.0)) {
        let params = busy_cppn();
        let mut registry = InnovationRegistry::new();
        let mut a = CppnGenome::random(&params, &mut rng(seed, Purpose::Genesis, 0, 0));
        let mut b = CppnGenome::random(&params, &mut rng(seed, Purpose::Genesis, 0, 1));
        for k in 0..6 {
            registry.begin_generation();
            a = a.mutate(&params, &mut registry, &mut rng(seed, Purpose::Mutation, k, 0)).0;
            b = b.mutate(&params, &mut registry, &mut rng(seed, Purpose::Mutation, k, 1)).0;
        }
        let child = a.crossover(fa, &b, fb, &mut rng(seed, Purpose::Crossover, 9, 0));
        assert_valid_cppn(&child)?;
        let best = if robot::cppn::fitter(fa, fb) { &b } else { &a };
        let other = if std::ptr::eq(best, &a) { &b } else { &a };
        let topology = |g: &CppnGenome| g.links().iter().map(|l| (l.innovation, l.from, l.to)).collect::<Vec<_>>();
        prop_assert_eq!(topology(&child), topology(best));
        for (c, l) in child.links().iter().zip(best.links()) {
            match other.links().iter().find(|o| o.innovation == l.innovation) {
                Some(o) => prop_assert_eq!(c.weight, (l.weight + o.weight) / 2.0),
                None => prop_assert_eq!(c.weight, l.weight),
            }
        }
        prop_assert_eq!(&child, &a.crossover(fa, &b, fb, &mut rng(seed, Purpose::Crossover, 9, 0)));
        // The other parent gives half of each shared link and some shared hidden nodes' activations,
        // nothing else: its share lies between half the shared links' and all shared genes' fraction.
        let (again, a_share) = a.crossover_with_share(fa, &b, fb, &mut rng(seed, Purpose::Crossover, 9, 0));
        prop_assert_eq!(&again, &child);
        let genes = (child.links().len() + child.hidden().len()) as f64;
        let shared_links = child.links().iter().filter(|l| other.links().iter().any(|o| o.innovation == l.innovation && o.from == l.from && o.to == l.to)).count() as f64;
        let shared_nodes = child.hidden().iter().filter(|n| other.hidden().iter().any(|o| o.id == n.id)).count() as f64;
        let other_share = if std::ptr::eq(other, &a) { a_share } else { 1.0 - a_share };
        let low = shared_links / 2.0 / genes;
        let high = (shared_links / 2.0 + shared_nodes) / genes;
        prop_assert!(other_share >= low - 1e-12 && other_share <= high + 1e-12, "{other_share}: {low}..{high}");
    }

    #[test]
    fn genome_files_round_trip_bit_for_bit(seed: u64, steps in 0u64..8) {
        let params = LSystemParams { cppn: busy_cppn(), ..LSystemParams::default() };
        let mut registry = InnovationRegistry::new();
        let mut g = LSystemGenome::random(&params, &mut rng(seed, Purpose::Genesis, 0, 0));
        for k in 0..steps {
            g = g.mutate(&params, &mut registry, &mut rng(seed, Purpose::Mutation, k, 0));
        }
        let back = LSystemGenome::from_json(&g.to_json()).map_err(fail)?;
        prop_assert_eq!(&back, &g);
        let bits = |g: &LSystemGenome| g.cppn.links().iter().map(|l| l.weight.to_bits()).collect::<Vec<_>>();
        prop_assert_eq!(bits(&back), bits(&g));
        let s = DecodeSettings::default();
        prop_assert_eq!(back.decode(&s).ok(), g.decode(&s).ok());
    }
}

proptest! {
    // Each case breeds a small population for several generations; the single-operator properties
    // above carry the thousands of seeds.
    #![proptest_config(ProptestConfig::with_cases(CASES / 8))]

    #[test]
    fn a_short_evolution_stays_valid_with_one_registry(seed: u64, busy: bool) {
        let params = LSystemParams {
            cppn: if busy { busy_cppn() } else { CppnParams::default() },
            ..LSystemParams::default()
        };
        let settings = params.decode_settings();
        let n = 8u64;
        let mut registry = InnovationRegistry::new();
        let mut ledger = Ledger::default();
        let mut pop: Vec<LSystemGenome> = (0..n)
            .map(|id| LSystemGenome::random(&params, &mut rng(seed, Purpose::Genesis, 0, id)))
            .collect();
        for generation in 1..=6u64 {
            registry.begin_generation();
            let mut next = Vec::new();
            for id in 0..n {
                let (a, b) = (&pop[id as usize], &pop[((id + 1) % n) as usize]);
                let fitness = |k: u64| Some(((seed ^ (generation * 31 + k)) % 7) as f64);
                let child = a.crossover(fitness(id), b, fitness(id + 1), &mut rng(seed, Purpose::Crossover, generation, id));
                let child = child.mutate(&params, &mut registry, &mut rng(seed, Purpose::Mutation, generation, id));
                assert_valid_cppn(&child.cppn)?;
                ledger.record(&child.cppn, &registry)?;
                assert_valid_body(&child.grammar, settings.max_modules)?;
                // The L-system's development never puts a joint on a joint (no setting changes that).
                prop_assert_eq!(child.develop(settings.max_modules).joint_on_joint(), None);
                let p = child.decode(&settings).map_err(fail)?;
                let Brain::Cpg(net) = &p.brain else {
                    return Err(fail("an L-system robot has a CPG brain"));
                };
                prop_assert_eq!(net.oscillator_weights.len(), p.body.joint_count());
                prop_assert!(net.oscillator_weights.iter().all(|w| w.abs() <= settings.weight_scale));
                prop_assert_eq!(p.brain.parameter_count(), p.body.joint_count() + net.connections.len());
                prop_assert_eq!(Some(p), child.decode(&settings).ok());
                next.push(child);
            }
            pop = next;
        }
    }
}
