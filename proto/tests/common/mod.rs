//! Helpers shared by the conversion tests: reference bodies and random trees grown without the tree encoding.

#![allow(dead_code)]

use rand::RngExt;
use robot::brain::Oscillator;
use robot::rng::{Purpose, stream};
use robot::{Body, BodyTree, ModuleKind, Node, Rotation, Slot, TreeGenome};
use std::path::PathBuf;

/// The reference bodies shipped in `bodies/`, with their file names.
pub fn reference_bodies() -> Vec<(String, BodyTree)> {
    let dir = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../bodies");
    let mut out: Vec<(String, BodyTree)> = std::fs::read_dir(&dir)
        .expect("bodies/ exists")
        .map(|e| e.expect("readable entry").path())
        .filter(|p| p.extension().is_some_and(|x| x == "json"))
        .map(|p| {
            let text = std::fs::read_to_string(&p).expect("readable body");
            let tree = robot::body::from_json(&text).expect("valid reference body");
            (p.file_name().unwrap().to_string_lossy().into_owned(), tree)
        })
        .collect();
    out.sort_by(|a, b| a.0.cmp(&b.0));
    assert_eq!(out.len(), 4, "four reference bodies");
    out
}

/// Genes drawn uniformly over each range, with the phase allowed to hit its edges exactly.
pub fn random_oscillator(rng: &mut robot::rng::StreamRng) -> Oscillator {
    Oscillator {
        period: rng.random_range(0.25..=5.0),
        phase: rng.random_range(0.0..1.0),
        amplitude: rng.random_range(0.0..=1.0),
    }
}

/// `tree` with random oscillator genes on its joints.
pub fn with_random_genes(tree: &BodyTree, seed: u64) -> TreeGenome {
    let mut rng = stream(seed, Purpose::Simulation, 0, 1);
    TreeGenome {
        root: tree.map(&mut |n| (n.kind == ModuleKind::Joint).then(|| random_oscillator(&mut rng))),
    }
}

/// A random valid body of up to `target` modules, grown by trying random kinds in random free slots and
/// keeping only the ones that do not collide. Independent of the tree encoding on purpose.
pub fn random_body(seed: u64, target: usize) -> BodyTree {
    let mut rng = stream(seed, Purpose::Simulation, 0, 0);
    let mut tree: BodyTree = Node::new(ModuleKind::Core, Rotation::R0, ());
    for _ in 0..target * 4 {
        if tree.size() >= target {
            break;
        }
        let paths = tree.paths();
        let path = &paths[rng.random_range(0..paths.len())];
        let free: Vec<Slot> = tree.at(path).unwrap().free_slots().collect();
        if free.is_empty() {
            continue;
        }
        let slot = free[rng.random_range(0..free.len())];
        let kind = if rng.random_bool(0.5) {
            ModuleKind::Brick
        } else {
            ModuleKind::Joint
        };
        let rotation = Rotation::ALL[rng.random_range(0..4)];
        let mut candidate = tree.clone();
        candidate
            .at_mut(path)
            .unwrap()
            .set_child(slot, Node::new(kind, rotation, ()));
        if Body::build(&candidate).is_ok() {
            tree = candidate;
        }
    }
    tree
}
