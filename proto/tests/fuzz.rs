//! Fuzz harness kept as a test: whatever bytes arrive, prost decoding plus conversion returns a value or an
//! error, never panics, and whatever it accepts converts back to the same message.

mod common;

use evaluation::Settings;
use proptest::prelude::*;
use prost::Message;
use proto::convert::*;
use proto::v1;
use robot::Genotype;
use robot::body::MAX_MODULES;

/// Decodes and converts every message type from the same bytes; each step may fail, none may panic.
fn feed(bytes: &[u8]) {
    if let Ok(req) = v1::EvaluateRequest::decode(bytes)
        && let Ok(job) = job_from_proto(&req)
    {
        // Anything accepted must survive a second round trip unchanged.
        assert_eq!(job_from_proto(&evaluate_request(&job)).unwrap(), job);
    }
    if let Ok(g) = v1::Genotype::decode(bytes) {
        let _ = genotype_from_proto(&g, MAX_MODULES);
    }
    if let Ok(b) = v1::Body::decode(bytes)
        && let Ok(tree) = body_from_proto(&b, MAX_MODULES)
    {
        assert_eq!(
            body_from_proto(&body_to_proto(&tree), MAX_MODULES).unwrap(),
            tree
        );
    }
    if let Ok(r) = v1::EvaluateResponse::decode(bytes) {
        let _ = outcome_from_proto(&r);
    }
    if let Ok(s) = v1::SimSettings::decode(bytes) {
        let _ = sim_settings_from_proto(&s);
    }
}

/// Valid encoded requests of the reference bodies, to mutate: random bytes alone rarely reach deep fields.
fn seeds() -> Vec<Vec<u8>> {
    common::reference_bodies()
        .iter()
        .enumerate()
        .map(|(i, (_, body))| {
            evaluate_request(&EvaluateJob {
                individual_id: i as u64,
                seed: 42,
                genotype: Genotype::Tree(common::with_random_genes(body, i as u64)),
                decode: robot::DecodeSettings::default().with_max_modules(MAX_MODULES),
                settings: Settings::default(),
            })
            .encode_to_vec()
        })
        .collect()
}

#[derive(Debug, Clone)]
enum Edit {
    Flip { at: usize, bit: u8 },
    Set { at: usize, byte: u8 },
    Insert { at: usize, byte: u8 },
    Remove { at: usize },
    Truncate { at: usize },
}

fn apply(bytes: &mut Vec<u8>, edit: &Edit) {
    let n = bytes.len().max(1);
    match *edit {
        Edit::Flip { at, bit } if !bytes.is_empty() => bytes[at % n] ^= 1 << (bit % 8),
        Edit::Set { at, byte } if !bytes.is_empty() => bytes[at % n] = byte,
        Edit::Insert { at, byte } => bytes.insert(at % (bytes.len() + 1), byte),
        Edit::Remove { at } if !bytes.is_empty() => {
            bytes.remove(at % n);
        }
        Edit::Truncate { at } => bytes.truncate(at % n),
        _ => {}
    }
}

fn edit_strategy() -> impl Strategy<Value = Edit> {
    prop_oneof![
        (any::<usize>(), any::<u8>()).prop_map(|(at, bit)| Edit::Flip { at, bit }),
        (any::<usize>(), any::<u8>()).prop_map(|(at, byte)| Edit::Set { at, byte }),
        (any::<usize>(), any::<u8>()).prop_map(|(at, byte)| Edit::Insert { at, byte }),
        any::<usize>().prop_map(|at| Edit::Remove { at }),
        any::<usize>().prop_map(|at| Edit::Truncate { at }),
    ]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(3000))]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in prop::collection::vec(any::<u8>(), 0..512)) {
        feed(&bytes);
    }

    #[test]
    fn mutated_valid_requests_never_panic(which in 0usize..4, edits in prop::collection::vec(edit_strategy(), 1..8)) {
        let mut bytes = seeds().swap_remove(which);
        for e in &edits {
            apply(&mut bytes, e);
        }
        feed(&bytes);
    }
}

/// A flat module list of random, mostly plausible fields: reaches the structural checks far more often
/// than random bytes do.
fn module_list() -> impl Strategy<Value = Vec<v1::Module>> {
    let module = (
        0i32..5,
        prop::sample::select(vec![0u32, 90, 180, 270, 45]),
        0u32..12,
        0i32..6,
        any::<bool>(),
    )
        .prop_map(|(kind, rotation, parent, slot, genes)| v1::Module {
            kind,
            rotation,
            oscillator: genes.then_some(v1::Oscillator {
                period: 1.0,
                phase: 0.5,
                amplitude: 0.5,
            }),
            parent,
            slot,
        });
    prop::collection::vec(module, 0..12)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(5000))]

    #[test]
    fn arbitrary_module_lists_never_panic(mut modules in module_list(), core_first in any::<bool>()) {
        if core_first && !modules.is_empty() {
            modules[0] = v1::Module { kind: v1::ModuleKind::Core as i32, rotation: 0, oscillator: None, parent: 0, slot: 0 };
        }
        let body = v1::Body { modules: modules.clone() };
        if let Ok(tree) = body_from_proto(&body, MAX_MODULES) {
            prop_assert_eq!(body_from_proto(&body_to_proto(&tree), MAX_MODULES).unwrap(), tree);
        }
        let genome = v1::TreeGenome { modules };
        if let Ok(g) = tree_genome_from_proto(&genome, MAX_MODULES) {
            prop_assert_eq!(tree_genome_from_proto(&tree_genome_to_proto(&g), MAX_MODULES).unwrap(), g);
        }
    }
}

#[test]
fn a_huge_module_list_is_refused_by_its_length() {
    let modules = vec![v1::Module::default(); 1_000_000];
    let bytes = v1::Body { modules }.encode_to_vec();
    feed(&bytes);
    let body = v1::Body::decode(bytes.as_slice()).unwrap();
    let err = body_from_proto(&body, MAX_MODULES).unwrap_err();
    assert!(err.to_string().contains("1000000 modules"), "{err}");
}
