//! Random individuals: a target size, then breadth-first growth from the core.

use super::choose::{rotation, weighted};
use super::genes::random_oscillator;
use super::{Gene, TreeParams};
use crate::body::{ModuleKind, Node};
use crate::grid::{Cell, Frame, Slot};
use crate::rng::standard_normal;
use rand::Rng;
use std::collections::{HashSet, VecDeque};

/// Target size N(mean, sd), rounded and clamped to [1, max_modules] (a `max_modules` of 0 counts as 1,
/// since the core alone is one module). Consumes two uniform draws.
pub fn target_size(params: &TreeParams, rng: &mut impl Rng) -> usize {
    let hi = params.max_modules.max(1);
    let t = (params.random_size_mean + params.random_size_sd * standard_normal(rng)).round();
    if t.is_nan() {
        1
    } else {
        t.clamp(1.0, hi as f64) as usize
    }
}

/// Grows a random tree breadth-first from the core.
///
/// Modules are visited in the order they were added; each of a module's slots, in canonical order, draws
/// none/brick/joint with `params.slot_weights`, then a uniform rotation, then (joints) oscillator genes.
/// A slot whose cell is already filled is skipped without drawing. A joint's slot draws from none/brick
/// only (the weights without the joint's) unless `params.allow_joint_on_joint`. A slot that drew "none"
/// stays empty for this individual. Growth stops as soon as the target size is reached or no slot is
/// left.
pub fn random_tree(params: &TreeParams, rng: &mut impl Rng) -> Node<Gene> {
    let target = target_size(params, rng);
    let mut root: Node<Gene> = Node::new(ModuleKind::Core, Default::default(), None);
    let mut occupied: HashSet<Cell> = HashSet::from([Cell::ORIGIN]);
    let mut queue: VecDeque<(Vec<Slot>, Cell, Frame, ModuleKind)> =
        VecDeque::from([(Vec::new(), Cell::ORIGIN, Frame::CORE, ModuleKind::Core)]);
    let mut size = 1;
    'grow: while let Some((path, cell, frame, kind)) = queue.pop_front() {
        for &slot in kind.slots() {
            if size >= target {
                break 'grow;
            }
            let child_cell = cell + frame.slot_direction(slot);
            if occupied.contains(&child_cell) {
                continue;
            }
            let weights = if kind == ModuleKind::Joint && !params.allow_joint_on_joint {
                let [none, brick, _] = params.slot_weights;
                [none, brick, 0.0]
            } else {
                params.slot_weights
            };
            let child_kind = match weighted(rng, &weights) {
                Some(1) => ModuleKind::Brick,
                Some(2) => ModuleKind::Joint,
                _ => continue,
            };
            let rot = rotation(rng);
            let gene = (child_kind == ModuleKind::Joint).then(|| random_oscillator(rng));
            // Queued paths always exist: modules are only ever added.
            let Some(parent) = root.at_mut(&path) else {
                continue;
            };
            parent.set_child(slot, Node::new(child_kind, rot, gene));
            occupied.insert(child_cell);
            size += 1;
            let mut child_path = path.clone();
            child_path.push(slot);
            queue.push_back((child_path, child_cell, frame.child(slot, rot), child_kind));
        }
    }
    root
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::Body;
    use crate::rng::{Purpose, stream};

    fn params(mean: f64, sd: f64, weights: [f64; 3]) -> TreeParams {
        TreeParams {
            random_size_mean: mean,
            random_size_sd: sd,
            slot_weights: weights,
            ..TreeParams::default()
        }
    }

    #[test]
    fn the_target_size_is_reached_when_slots_allow() {
        // Joints only, allowed on joints: four straight arms that can never collide.
        let joints = TreeParams {
            allow_joint_on_joint: true,
            ..params(13.0, 0.0, [0.0, 0.0, 1.0])
        };
        for id in 0..50 {
            let t = random_tree(&joints, &mut stream(1, Purpose::Genesis, 0, id));
            assert_eq!(t.size(), 13);
            let body = Body::build(&t).unwrap();
            assert_eq!(body.joint_count(), 12);
        }
        // Bricks only, a large target: the grid has room.
        for id in 0..50 {
            let t = random_tree(
                &params(40.0, 0.0, [0.0, 1.0, 0.0]),
                &mut stream(2, Purpose::Genesis, 0, id),
            );
            assert_eq!(t.size(), 40);
            Body::build(&t).unwrap();
        }
    }

    #[test]
    fn growth_is_breadth_first() {
        // With no "none" draws and a target of 5, the core's four slots are filled before any grandchild.
        for id in 0..50 {
            let t = random_tree(
                &params(5.0, 0.0, [0.0, 0.5, 0.5]),
                &mut stream(3, Purpose::Genesis, 0, id),
            );
            assert_eq!(t.size(), 5);
            assert_eq!(t.children().count(), 4);
            assert!(t.children().all(|(_, c)| c.is_leaf()));
        }
    }

    #[test]
    fn joints_only_on_joints_when_allowed() {
        // Joints only, not allowed on joints: the core's four joints, nothing after them.
        for id in 0..20 {
            let t = random_tree(
                &params(13.0, 0.0, [0.0, 0.0, 1.0]),
                &mut stream(7, Purpose::Genesis, 0, id),
            );
            assert_eq!(t.size(), 5);
            assert_eq!(t.joint_on_joint(), None);
        }
        let mut chains = 0;
        for id in 0..200 {
            let p = params(20.0, 0.0, [0.1, 0.4, 0.5]);
            let t = random_tree(&p, &mut stream(8, Purpose::Genesis, 0, id));
            assert_eq!(t.joint_on_joint(), None);
            let allowed = TreeParams {
                allow_joint_on_joint: true,
                ..p
            };
            let t = random_tree(&allowed, &mut stream(8, Purpose::Genesis, 0, id));
            chains += usize::from(t.joint_on_joint().is_some());
        }
        assert!(chains > 50, "{chains}");
    }

    #[test]
    fn none_everywhere_leaves_a_lone_core() {
        let t = random_tree(
            &params(30.0, 0.0, [1.0, 0.0, 0.0]),
            &mut stream(4, Purpose::Genesis, 0, 0),
        );
        assert_eq!(t.size(), 1);
    }

    #[test]
    fn sizes_are_clamped_and_genes_sit_on_joints() {
        let mut small = 0;
        for id in 0..2000 {
            let p = params(10.0, 40.0, [0.1, 0.4, 0.5]);
            let t = random_tree(&p, &mut stream(5, Purpose::Genesis, 0, id));
            let body = Body::build_with_limit(&t, 50).unwrap();
            assert!((1..=50).contains(&body.size()));
            small += usize::from(body.size() == 1);
            let mut ok = true;
            t.map(&mut |n| ok &= (n.kind == ModuleKind::Joint) == n.payload.is_some());
            assert!(ok);
        }
        // A sd of 40 often draws below 1: those individuals are lone cores.
        assert!(small > 100, "{small}");
    }

    #[test]
    fn target_sizes_follow_the_normal() {
        let p = TreeParams::default();
        let mut rng = stream(6, Purpose::Genesis, 0, 0);
        let xs: Vec<f64> = (0..20_000)
            .map(|_| target_size(&p, &mut rng) as f64)
            .collect();
        let mean = xs.iter().sum::<f64>() / xs.len() as f64;
        // Clamping at 1 lifts the mean slightly above 10.
        assert!((mean - 10.0).abs() < 0.15, "{mean}");
        let nan = TreeParams {
            random_size_mean: f64::NAN,
            max_modules: 0,
            ..p
        };
        assert_eq!(target_size(&nan, &mut rng), 1);
    }
}
