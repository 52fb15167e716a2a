//! Mutation: four structural steps, each applied independently and only if it keeps the body valid,
//! then a perturbation of the oscillator genes.

use super::choose::{chance, pick, rotation, weighted};
use super::genes::{perturb, random_oscillator};
use super::layout::Layout;
use super::{Gene, TreeParams};
use crate::body::{ModuleKind, Node};
use crate::grid::Slot;
use rand::{Rng, RngExt};

/// Attempts the duplication and swap steps make to find a change that fits before giving up for this
/// mutation (each attempt draws fresh candidates).
pub const STRUCTURAL_TRIES: usize = 20;

/// A mutated copy of `root`: delete, add, duplicate and swap, each with its own probability and in this
/// order, then (with `p_perturb_oscillators`) the oscillator perturbation.
///
/// A parent that is not a valid body of at most `max_modules` modules gets no structural change.
pub fn mutate(root: &Node<Gene>, params: &TreeParams, rng: &mut impl Rng) -> Node<Gene> {
    let mut root = root.clone();
    if chance(rng, params.p_delete_subtree) {
        delete_subtree(&mut root, params, rng);
    }
    if chance(rng, params.p_add_module) {
        add_module(&mut root, params, rng);
    }
    if chance(rng, params.p_duplicate_subtree) {
        duplicate_subtree(&mut root, params, rng);
    }
    if chance(rng, params.p_swap_subtrees) {
        swap_subtrees(&mut root, params, rng);
    }
    if chance(rng, params.p_perturb_oscillators) {
        perturb_oscillators(&mut root, params, rng);
    }
    root
}

/// Removes a random non-core subtree, chosen uniformly among those whose removal leaves at least
/// `min_modules` modules; returns its path, or `None` when no subtree is small enough.
pub fn delete_subtree(
    root: &mut Node<Gene>,
    params: &TreeParams,
    rng: &mut impl Rng,
) -> Option<Vec<Slot>> {
    let layout = Layout::of(root, params.max_modules)?;
    let n = layout.size();
    let candidates: Vec<usize> = (1..n)
        .filter(|&i| n - layout.subtree_size(i) >= params.min_modules)
        .collect();
    let i = pick(rng, &candidates)?;
    let path = layout.module(i).path.clone();
    let (slot, parent) = path.split_last()?;
    root.at_mut(parent)?.take_child(*slot)?;
    Some(path)
}

/// Adds one module in a free slot chosen uniformly among those whose cell is empty: a brick or a joint
/// (weighted as in random growth, without "none"; a brick only on a joint unless
/// `allow_joint_on_joint`), a uniform rotation, random genes for a joint.
/// Returns the new module's path; `None` at `max_modules` or when no slot is free.
pub fn add_module(
    root: &mut Node<Gene>,
    params: &TreeParams,
    rng: &mut impl Rng,
) -> Option<Vec<Slot>> {
    let layout = Layout::of(root, params.max_modules)?;
    if layout.size() >= params.max_modules {
        return None;
    }
    let at = pick(rng, &layout.free_slots())?;
    let [_, brick, mut joint] = params.slot_weights;
    if !allowed_under(&layout, at.parent, ModuleKind::Joint, params) {
        joint = 0.0;
    }
    let kind = match weighted(rng, &[0.0, brick, joint])? {
        1 => ModuleKind::Brick,
        _ => ModuleKind::Joint,
    };
    let rot = rotation(rng);
    let gene = (kind == ModuleKind::Joint).then(|| random_oscillator(rng));
    let mut path = layout.module(at.parent).path.clone();
    root.at_mut(&path)?
        .set_child(at.slot, Node::new(kind, rot, gene));
    path.push(at.slot);
    Some(path)
}

/// Copies a random non-core subtree (small enough to stay within `max_modules`) into a random free slot
/// where the copy fits; the slot may lie inside the copied subtree. Returns (source path, copy path);
/// `None` if no fitting pair turned up in [`STRUCTURAL_TRIES`] attempts.
pub fn duplicate_subtree(
    root: &mut Node<Gene>,
    params: &TreeParams,
    rng: &mut impl Rng,
) -> Option<(Vec<Slot>, Vec<Slot>)> {
    let layout = Layout::of(root, params.max_modules)?;
    let n = layout.size();
    let room = params.max_modules.saturating_sub(n);
    let sources: Vec<usize> = (1..n).filter(|&i| layout.subtree_size(i) <= room).collect();
    let free = layout.free_slots();
    if sources.is_empty() || free.is_empty() {
        return None;
    }
    for _ in 0..STRUCTURAL_TRIES {
        let src = pick(rng, &sources)?;
        let at = pick(rng, &free)?;
        let source_path = &layout.module(src).path;
        let sub = root.at(source_path)?;
        if allowed_under(&layout, at.parent, sub.kind, params) && layout.fits(&[(at, sub)], &[]) {
            let copy = sub.clone();
            let mut target = layout.module(at.parent).path.clone();
            root.at_mut(&target)?.set_child(at.slot, copy);
            target.push(at.slot);
            return Some((source_path.clone(), target));
        }
    }
    None
}

/// Exchanges two disjoint non-core subtrees (neither contains the other), each keeping its rotation
/// relative to its new parent. Returns their paths; `None` if no fitting pair turned up in
/// [`STRUCTURAL_TRIES`] attempts.
pub fn swap_subtrees(
    root: &mut Node<Gene>,
    params: &TreeParams,
    rng: &mut impl Rng,
) -> Option<(Vec<Slot>, Vec<Slot>)> {
    let layout = Layout::of(root, params.max_modules)?;
    let n = layout.size();
    if n < 3 {
        return None;
    }
    for _ in 0..STRUCTURAL_TRIES {
        let a = rng.random_range(1..n);
        let ra = layout.subtree(a);
        let others: Vec<usize> = (1..n)
            .filter(|&b| !ra.contains(&b) && !layout.subtree(b).contains(&a))
            .collect();
        let Some(b) = pick(rng, &others) else {
            continue;
        };
        let (aa, ab) = (layout.attachment_of(a)?, layout.attachment_of(b)?);
        let (pa, pb) = (&layout.module(a).path, &layout.module(b).path);
        let (sa, sb) = (root.at(pa)?, root.at(pb)?);
        if !allowed_under(&layout, ab.parent, sa.kind, params)
            || !allowed_under(&layout, aa.parent, sb.kind, params)
            || !layout.fits(&[(ab, sa), (aa, sb)], &[ra, layout.subtree(b)])
        {
            continue;
        }
        // Work on a copy so that the tree is never left half-swapped.
        let mut next = root.clone();
        let parent_a = &layout.module(aa.parent).path;
        let parent_b = &layout.module(ab.parent).path;
        let ta = next.at_mut(parent_a)?.take_child(aa.slot)?;
        let tb = next.at_mut(parent_b)?.take_child(ab.slot)?;
        next.at_mut(parent_a)?.set_child(aa.slot, tb);
        next.at_mut(parent_b)?.set_child(ab.slot, ta);
        *root = next;
        return Some((pa.clone(), pb.clone()));
    }
    None
}

/// Whether a module of `kind` may hang on module `parent` of `layout`: anything but a joint on a joint,
/// unless `allow_joint_on_joint`.
pub(crate) fn allowed_under(
    layout: &Layout,
    parent: usize,
    kind: ModuleKind,
    params: &TreeParams,
) -> bool {
    params.allow_joint_on_joint
        || kind != ModuleKind::Joint
        || layout.module(parent).kind != ModuleKind::Joint
}

/// Gives each joint, with probability `p_perturb_joint`, N(0, `oscillator_sigma`) on each of its genes
/// (see [`perturb`]); visits joints in body order and returns how many were perturbed.
pub fn perturb_oscillators(
    root: &mut Node<Gene>,
    params: &TreeParams,
    rng: &mut impl Rng,
) -> usize {
    let mut perturbed = 0;
    let mut stack = vec![root];
    while let Some(node) = stack.pop() {
        if node.kind == ModuleKind::Joint
            && let Some(osc) = node.payload.as_mut()
            && chance(rng, params.p_perturb_joint)
        {
            perturb(osc, params.oscillator_sigma, rng);
            perturbed += 1;
        }
        let mut kids: Vec<&mut Node<Gene>> = node.children_mut().map(|(_, c)| c).collect();
        kids.reverse();
        stack.extend(kids);
    }
    perturbed
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::{Body, BodyTree, from_json};
    use crate::brain::reference_gait;
    use crate::rng::{Purpose, stream};
    use crate::tree::TreeGenome;

    fn reference(name: &str) -> Node<Gene> {
        let path = format!("{}/../bodies/{name}.json", env!("CARGO_MANIFEST_DIR"));
        let body: BodyTree = from_json(&std::fs::read_to_string(path).unwrap()).unwrap();
        let joints = Body::build(&body).unwrap().joint_count();
        TreeGenome::from_body(&body, &reference_gait(joints))
            .unwrap()
            .root
    }

    fn valid(root: &Node<Gene>, max: usize) -> bool {
        Body::build_with_limit(root, max).is_ok()
    }

    /// `root` with the subtree at `path` taken out.
    fn without(root: &Node<Gene>, path: &[Slot]) -> Node<Gene> {
        let mut r = root.clone();
        let (slot, parent) = path.split_last().unwrap();
        r.at_mut(parent).unwrap().take_child(*slot).unwrap();
        r
    }

    #[test]
    fn deletion_never_goes_below_min_modules() {
        let params = TreeParams::default();
        let mut deleted = 0;
        for id in 0..200 {
            let mut rng = stream(1, Purpose::Mutation, 0, id);
            let mut root = reference("spider");
            let mut last = root.size();
            while let Some(path) = delete_subtree(&mut root, &params, &mut rng) {
                assert!(root.size() >= params.min_modules);
                assert!(root.size() < last);
                assert!(!path.is_empty());
                last = root.size();
                deleted += 1;
            }
            // Stops only when every subtree is too large to remove: at most the 7 modules above 10.
            let layout = Layout::of(&root, 50).unwrap();
            assert!((1..layout.size()).all(|i| root.size() - layout.subtree_size(i) < 10));
        }
        assert!(deleted > 200);
        // A body already below the minimum loses nothing.
        let mut small = reference("gecko");
        let tight = TreeParams {
            min_modules: 13,
            ..params
        };
        assert_eq!(
            delete_subtree(&mut small, &tight, &mut stream(2, Purpose::Mutation, 0, 0)),
            None
        );
        assert_eq!(small, reference("gecko"));
    }

    #[test]
    fn deletion_removes_exactly_one_subtree() {
        let params = TreeParams {
            min_modules: 1,
            ..TreeParams::default()
        };
        for id in 0..100 {
            let before = reference("ant");
            let mut after = before.clone();
            let path = delete_subtree(
                &mut after,
                &params,
                &mut stream(3, Purpose::Mutation, 0, id),
            )
            .unwrap();
            assert_eq!(after, without(&before, &path));
        }
    }

    #[test]
    fn addition_adds_one_module_in_a_free_cell() {
        let params = TreeParams::default();
        let mut kinds = [0usize; 2];
        for id in 0..300 {
            let before = reference("gecko");
            let mut after = before.clone();
            let path = add_module(
                &mut after,
                &params,
                &mut stream(4, Purpose::Mutation, 0, id),
            )
            .unwrap();
            assert_eq!(after.size(), before.size() + 1);
            let added = after.at(&path).unwrap();
            assert!(added.is_leaf());
            assert_eq!(added.kind == ModuleKind::Joint, added.payload.is_some());
            kinds[usize::from(added.kind == ModuleKind::Joint)] += 1;
            assert_eq!(without(&after, &path), before);
            assert!(valid(&after, 50));
        }
        assert!(kinds[0] > 80 && kinds[1] > 80, "{kinds:?}");
        // At the limit nothing is added.
        let mut full = reference("gecko");
        let capped = TreeParams {
            max_modules: 13,
            ..params
        };
        assert_eq!(
            add_module(&mut full, &capped, &mut stream(5, Purpose::Mutation, 0, 0)),
            None
        );
    }

    #[test]
    fn duplication_places_a_copy() {
        let params = TreeParams::default();
        let mut done = 0;
        for id in 0..300 {
            let before = reference("spider");
            let mut after = before.clone();
            let Some((source, target)) = duplicate_subtree(
                &mut after,
                &params,
                &mut stream(6, Purpose::Mutation, 0, id),
            ) else {
                continue;
            };
            done += 1;
            let copy = after.at(&target).unwrap();
            assert_eq!(copy, before.at(&source).unwrap());
            assert_eq!(after.size(), before.size() + copy.size());
            assert_eq!(without(&after, &target), before);
            assert!(valid(&after, 50));
        }
        assert!(done > 150, "{done}");
        // No room for any subtree: nothing changes.
        let mut full = reference("spider");
        let capped = TreeParams {
            max_modules: 17,
            ..params
        };
        assert_eq!(
            duplicate_subtree(&mut full, &capped, &mut stream(7, Purpose::Mutation, 0, 0)),
            None
        );
        assert_eq!(full, reference("spider"));
    }

    #[test]
    fn swap_exchanges_two_disjoint_subtrees() {
        let params = TreeParams::default();
        let mut done = 0;
        for id in 0..300 {
            let before = reference("gecko");
            let mut after = before.clone();
            let Some((pa, pb)) = swap_subtrees(
                &mut after,
                &params,
                &mut stream(8, Purpose::Mutation, 0, id),
            ) else {
                continue;
            };
            done += 1;
            assert!(!pa.starts_with(&pb) && !pb.starts_with(&pa));
            assert_eq!(after.at(&pa).unwrap(), before.at(&pb).unwrap());
            assert_eq!(after.at(&pb).unwrap(), before.at(&pa).unwrap());
            assert_eq!(after.size(), before.size());
            assert!(valid(&after, 50));
            // Swapping back restores the parent.
            let mut back = after.clone();
            let ta = back.at(&pa).unwrap().clone();
            let tb = back.at(&pb).unwrap().clone();
            let (sa, parent_a) = pa.split_last().unwrap();
            let (sb, parent_b) = pb.split_last().unwrap();
            back.at_mut(parent_a).unwrap().set_child(*sa, tb);
            back.at_mut(parent_b).unwrap().set_child(*sb, ta);
            assert_eq!(back, before);
        }
        assert!(done > 150, "{done}");
    }

    #[test]
    fn the_swap_check_agrees_with_building_the_swapped_tree() {
        // Every disjoint pair of a few random bodies: the geometric check accepts exactly the swaps
        // whose result builds.
        let params = TreeParams {
            random_size_mean: 20.0,
            ..TreeParams::default()
        };
        let mut outcomes = [0usize; 2];
        for id in 0..40 {
            let root = TreeGenome::random(&params, &mut stream(9, Purpose::Genesis, 0, id)).root;
            let layout = Layout::of(&root, 50).unwrap();
            let n = layout.size();
            for a in 1..n {
                for b in (a + 1)..n {
                    if layout.subtree(a).contains(&b) {
                        continue;
                    }
                    let (pa, pb) = (&layout.module(a).path, &layout.module(b).path);
                    let (sa, sb) = (root.at(pa).unwrap(), root.at(pb).unwrap());
                    let (aa, ab) = (
                        layout.attachment_of(a).unwrap(),
                        layout.attachment_of(b).unwrap(),
                    );
                    let predicted = layout.fits(
                        &[(ab, sa), (aa, sb)],
                        &[layout.subtree(a), layout.subtree(b)],
                    );
                    let mut swapped = root.clone();
                    let (sla, para) = pa.split_last().unwrap();
                    let (slb, parb) = pb.split_last().unwrap();
                    swapped.at_mut(para).unwrap().set_child(*sla, sb.clone());
                    swapped.at_mut(parb).unwrap().set_child(*slb, sa.clone());
                    let actual = valid(&swapped, 50);
                    assert_eq!(predicted, actual, "body {id}, swap {pa:?} <-> {pb:?}");
                    outcomes[usize::from(actual)] += 1;
                }
            }
        }
        assert!(outcomes[0] > 100 && outcomes[1] > 100, "{outcomes:?}");
    }

    #[test]
    fn perturbation_changes_genes_only_and_keeps_them_in_range() {
        let params = TreeParams::default();
        let before = reference("spider");
        let mut total = 0;
        for id in 0..200 {
            let mut after = before.clone();
            total += perturb_oscillators(
                &mut after,
                &params,
                &mut stream(10, Purpose::Mutation, 0, id),
            );
            assert_eq!(after.shape(), before.shape());
            let genome = TreeGenome { root: after };
            genome.decode(50).unwrap();
        }
        // Eight joints, each perturbed with probability 0.5.
        let mean = total as f64 / 200.0;
        assert!((mean - 4.0).abs() < 0.5, "{mean}");
        let sure = TreeParams {
            p_perturb_joint: 1.0,
            ..params
        };
        let mut after = before.clone();
        assert_eq!(
            perturb_oscillators(&mut after, &sure, &mut stream(11, Purpose::Mutation, 0, 0)),
            8
        );
        assert_ne!(after, before);
    }

    #[test]
    fn with_all_probabilities_zero_mutation_is_a_copy() {
        let params = TreeParams {
            p_delete_subtree: 0.0,
            p_add_module: 0.0,
            p_duplicate_subtree: 0.0,
            p_swap_subtrees: 0.0,
            p_perturb_oscillators: 0.0,
            ..TreeParams::default()
        };
        let before = reference("ant");
        assert_eq!(
            mutate(&before, &params, &mut stream(12, Purpose::Mutation, 0, 0)),
            before
        );
    }

    #[test]
    fn an_invalid_parent_gets_no_structural_change() {
        // Two modules in one cell: a ring of bricks closing on the core's left.
        let ring = r#"{"module":"core","children":{"left":{"module":"brick","rotation":0},
            "front":{"module":"brick","rotation":0,"children":{"left":{"module":"brick","rotation":0,
            "children":{"left":{"module":"brick","rotation":0}}}}}}}"#;
        let bad = from_json(ring).unwrap().map(&mut |_| None);
        let params = TreeParams {
            p_delete_subtree: 1.0,
            p_add_module: 1.0,
            p_duplicate_subtree: 1.0,
            p_swap_subtrees: 1.0,
            ..TreeParams::default()
        };
        assert_eq!(
            mutate(&bad, &params, &mut stream(13, Purpose::Mutation, 0, 0)),
            bad
        );
    }
}
