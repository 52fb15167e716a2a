//! Module trees: plain bodies, tree genomes and genotypes.

use super::ConvertError;
use super::hybrid::{hybrid_genome_from_proto, hybrid_genome_to_proto};
use super::lsystem::{lsystem_genome_from_proto, lsystem_genome_to_proto};
use crate::v1;
use robot::body::path_name;
use robot::brain::Oscillator;
use robot::tree::{PERIOD_MAX, PERIOD_MIN};
use robot::{Body, BodyError, BodyTree, Genotype, ModuleKind, Node, Rotation, Slot, TreeGenome};
use std::collections::HashSet;

/// A plain body (or the shape of any tree) as a message; payloads are dropped.
pub fn body_to_proto<P>(tree: &Node<P>) -> v1::Body {
    v1::Body {
        modules: modules_to_proto(tree, &|_| None),
    }
}

/// A body from a message, laid out with [`Body::build_with_limit`] so that collisions and oversize bodies
/// are rejected here. A plain body carries no oscillator genes.
pub fn body_from_proto(body: &v1::Body, max_modules: usize) -> Result<BodyTree, ConvertError> {
    let tree = tree_from_proto(
        &body.modules,
        "body",
        max_modules,
        &mut |kind, osc, path| match osc {
            None => Ok(()),
            Some(_) => Err(ConvertError::UnexpectedOscillator {
                path: path.to_string(),
                kind,
                expected: "a plain body has no genes",
            }),
        },
    )?;
    Ok(tree)
}

/// A tree genome as a message: its tree with each joint's oscillator genes.
pub fn tree_genome_to_proto(genome: &TreeGenome) -> v1::TreeGenome {
    v1::TreeGenome {
        modules: modules_to_proto(&genome.root, &|gene| {
            gene.map(|o| v1::Oscillator {
                period: o.period,
                phase: o.phase,
                amplitude: o.amplitude,
            })
        }),
    }
}

/// A tree genome from a message: every joint must carry genes within their ranges and no other module
/// may carry any; the tree must lay out as a body of at most `max_modules` modules.
pub fn tree_genome_from_proto(
    genome: &v1::TreeGenome,
    max_modules: usize,
) -> Result<TreeGenome, ConvertError> {
    let root = tree_from_proto(
        &genome.modules,
        "tree genome",
        max_modules,
        &mut |kind, osc, path| match (kind, osc) {
            (ModuleKind::Joint, Some(o)) => oscillator_from_proto(o, path).map(Some),
            (ModuleKind::Joint, None) => Err(ConvertError::MissingOscillator {
                path: path.to_string(),
            }),
            (_, None) => Ok(None),
            (kind, Some(_)) => Err(ConvertError::UnexpectedOscillator {
                path: path.to_string(),
                kind,
                expected: "only joints do",
            }),
        },
    )?;
    Ok(TreeGenome { root })
}

/// A genotype of any encoding as a message.
pub fn genotype_to_proto(genotype: &Genotype) -> v1::Genotype {
    let encoding = match genotype {
        Genotype::Tree(g) => v1::genotype::Encoding::Tree(tree_genome_to_proto(g)),
        Genotype::LSystem(g) => v1::genotype::Encoding::Lsystem(lsystem_genome_to_proto(g)),
        Genotype::Hybrid(g) => v1::genotype::Encoding::Hybrid(hybrid_genome_to_proto(g)),
    };
    v1::Genotype {
        encoding: Some(encoding),
    }
}

/// A genotype from a message, with tree and hybrid bodies capped at `max_modules` (an L-system genome is
/// capped when it is developed, so the limit is not needed to read it).
pub fn genotype_from_proto(
    genotype: &v1::Genotype,
    max_modules: usize,
) -> Result<Genotype, ConvertError> {
    match &genotype.encoding {
        Some(v1::genotype::Encoding::Tree(g)) => {
            Ok(Genotype::Tree(tree_genome_from_proto(g, max_modules)?))
        }
        Some(v1::genotype::Encoding::Lsystem(g)) => {
            Ok(Genotype::LSystem(lsystem_genome_from_proto(g)?))
        }
        Some(v1::genotype::Encoding::Hybrid(g)) => {
            Ok(Genotype::Hybrid(hybrid_genome_from_proto(g, max_modules)?))
        }
        None => Err(ConvertError::Missing("genotype encoding")),
    }
}

/// Period range of the tree encoding's oscillators (s), the same bounds as `TreeGenome::decode` checks.
const PERIOD: (f64, f64, &str) = (PERIOD_MIN, PERIOD_MAX, "[0.25, 5] s");
/// Amplitude range.
const AMPLITUDE: (f64, f64, &str) = (0.0, 1.0, "[0, 1]");

fn oscillator_from_proto(o: &v1::Oscillator, path: &str) -> Result<Oscillator, ConvertError> {
    let bad = |gene, value, range| ConvertError::BadGene {
        path: path.to_string(),
        gene,
        value,
        range,
    };
    // `contains` is false for NaN, so non-finite genes are rejected too.
    let gene = |gene, value: f64, (lo, hi, range): (f64, f64, &'static str)| {
        if (lo..=hi).contains(&value) {
            Ok(value)
        } else {
            Err(bad(gene, value, range))
        }
    };
    // The phase is a fraction of a turn: 1 is 0 written another way, and decoding rejects it.
    if !(0.0..1.0).contains(&o.phase) {
        return Err(bad("phase", o.phase, "[0, 1)"));
    }
    Ok(Oscillator {
        period: gene("period", o.period, PERIOD)?,
        phase: o.phase,
        amplitude: gene("amplitude", o.amplitude, AMPLITUDE)?,
    })
}

/// The tree as a flat list in depth-first pre-order, children in canonical slot order.
fn modules_to_proto<P>(
    root: &Node<P>,
    genes: &dyn Fn(&P) -> Option<v1::Oscillator>,
) -> Vec<v1::Module> {
    let mut out = Vec::with_capacity(root.size());
    // (module, parent index, slot); no recursion, so no depth limit on the writer either.
    let mut stack: Vec<(&Node<P>, usize, Option<Slot>)> = vec![(root, 0, None)];
    while let Some((node, parent, slot)) = stack.pop() {
        let index = out.len();
        out.push(v1::Module {
            kind: kind_to_proto(node.kind) as i32,
            rotation: node.rotation.degrees(),
            oscillator: genes(&node.payload),
            // Indices beyond u32 cannot occur: MAX_DECODE_MODULES bounds every body we accept.
            parent: u32::try_from(parent).unwrap_or(u32::MAX),
            slot: slot.map_or(v1::Slot::Unspecified, slot_to_proto) as i32,
        });
        for (s, child) in node.children().collect::<Vec<_>>().into_iter().rev() {
            stack.push((child, index, Some(s)));
        }
    }
    out
}

/// Decides a module's payload from its kind, its genes (if any) and its path.
type PayloadFn<'a, P> =
    dyn FnMut(ModuleKind, Option<&v1::Oscillator>, &str) -> Result<P, ConvertError> + 'a;

/// Rebuilds a tree from its flat list and lays it out. Every module must come after its parent, which
/// makes the list a tree by construction (no cycles); the work is iterative, so any message is safe.
fn tree_from_proto<P>(
    modules: &[v1::Module],
    what: &'static str,
    max_modules: usize,
    payload: &mut PayloadFn<'_, P>,
) -> Result<Node<P>, ConvertError> {
    if modules.is_empty() {
        return Err(ConvertError::NoModules(what));
    }
    if modules.len() > max_modules {
        return Err(BodyError::TooManyModules {
            count: modules.len(),
            max: max_modules,
        }
        .into());
    }
    // links[i] = (parent, slot) of module i; links[0] is a placeholder for the core.
    let mut links: Vec<(usize, Slot)> = Vec::with_capacity(modules.len());
    let mut kinds: Vec<ModuleKind> = Vec::with_capacity(modules.len());
    let mut taken: HashSet<(usize, Slot)> = HashSet::with_capacity(modules.len());
    let mut nodes: Vec<Option<Node<P>>> = Vec::with_capacity(modules.len());
    for (index, m) in modules.iter().enumerate() {
        if index == 0 {
            if m.parent != 0 || m.slot != v1::Slot::Unspecified as i32 {
                return Err(ConvertError::RootAttached {
                    parent: m.parent,
                    slot: m.slot,
                });
            }
            links.push((0, Slot::Front));
        } else {
            let parent = usize::try_from(m.parent)
                .ok()
                .filter(|p| *p < index)
                .ok_or(ConvertError::BadParent {
                    index,
                    parent: m.parent,
                })?;
            let parent_path = || path_of(&links, parent);
            let slot = v1::Slot::try_from(m.slot)
                .ok()
                .and_then(slot_from_proto)
                .ok_or_else(|| ConvertError::UnknownSlot {
                    path: parent_path(),
                    value: m.slot,
                })?;
            let parent_kind = kinds[parent];
            if !parent_kind.has_slot(slot) {
                return Err(ConvertError::NoSuchSlot {
                    path: parent_path(),
                    kind: parent_kind,
                    slot,
                });
            }
            if !taken.insert((parent, slot)) {
                return Err(ConvertError::DuplicateSlot {
                    path: parent_path(),
                    slot,
                });
            }
            links.push((parent, slot));
        }
        let here = path_of(&links, index);
        let kind = v1::ModuleKind::try_from(m.kind)
            .ok()
            .and_then(kind_from_proto)
            .ok_or_else(|| ConvertError::UnknownKind {
                path: here.clone(),
                value: m.kind,
            })?;
        match (index, kind) {
            (0, ModuleKind::Core) | (1.., ModuleKind::Brick | ModuleKind::Joint) => {}
            (0, found) => return Err(ConvertError::RootNotCore { found }),
            (1.., ModuleKind::Core) => return Err(ConvertError::NestedCore { path: here }),
        }
        let rotation = Rotation::from_degrees(i64::from(m.rotation)).ok_or_else(|| {
            ConvertError::BadRotation {
                path: here.clone(),
                value: m.rotation,
            }
        })?;
        if kind == ModuleKind::Core && rotation != Rotation::R0 {
            return Err(ConvertError::CoreRotation {
                path: here,
                value: m.rotation,
            });
        }
        let genes = payload(kind, m.oscillator.as_ref(), &here)?;
        kinds.push(kind);
        nodes.push(Some(Node::new(kind, rotation, genes)));
    }
    // Children always sit after their parents, so walking backwards finishes every subtree before it is
    // attached to its parent.
    for index in (1..nodes.len()).rev() {
        let (parent, slot) = links[index];
        if let (Some(child), Some(p)) = (nodes[index].take(), nodes[parent].as_mut()) {
            p.set_child(slot, child);
        }
    }
    let tree = nodes.swap_remove(0).ok_or(ConvertError::NoModules(what))?;
    Body::build_with_limit(&tree, max_modules)?;
    Ok(tree)
}

/// Dotted path of module `index`, found by walking up the links (only when a message needs it).
fn path_of(links: &[(usize, Slot)], mut index: usize) -> String {
    let mut slots = Vec::new();
    while index != 0 {
        let (parent, slot) = links[index];
        slots.push(slot);
        index = parent;
    }
    slots.reverse();
    path_name(&slots)
}

fn kind_to_proto(kind: ModuleKind) -> v1::ModuleKind {
    match kind {
        ModuleKind::Core => v1::ModuleKind::Core,
        ModuleKind::Brick => v1::ModuleKind::Brick,
        ModuleKind::Joint => v1::ModuleKind::Joint,
    }
}

fn kind_from_proto(kind: v1::ModuleKind) -> Option<ModuleKind> {
    match kind {
        v1::ModuleKind::Unspecified => None,
        v1::ModuleKind::Core => Some(ModuleKind::Core),
        v1::ModuleKind::Brick => Some(ModuleKind::Brick),
        v1::ModuleKind::Joint => Some(ModuleKind::Joint),
    }
}

fn slot_to_proto(slot: Slot) -> v1::Slot {
    match slot {
        Slot::Front => v1::Slot::Front,
        Slot::Left => v1::Slot::Left,
        Slot::Right => v1::Slot::Right,
        Slot::Back => v1::Slot::Back,
    }
}

fn slot_from_proto(slot: v1::Slot) -> Option<Slot> {
    match slot {
        v1::Slot::Unspecified => None,
        v1::Slot::Front => Some(Slot::Front),
        v1::Slot::Left => Some(Slot::Left),
        v1::Slot::Right => Some(Slot::Right),
        v1::Slot::Back => Some(Slot::Back),
    }
}
