//! Crossover: the first parent with one slot's content replaced by a copy of a subtree of the second.

use super::choose::pick;
use super::layout::Layout;
use super::mutation::allowed_under;
use super::{Gene, TreeParams};
use crate::body::{ModuleKind, Node};
use crate::grid::Slot;
use crate::shares::Shares;
use rand::{Rng, RngExt};

/// What one successful crossover did.
#[derive(Debug, Clone, PartialEq)]
pub struct Graft {
    /// The child.
    pub child: Node<Gene>,
    /// Path in the first parent of the slot whose content was replaced (parent's path plus the slot).
    pub slot_path: Vec<Slot>,
    /// Path in the second parent of the copied subtree.
    pub source_path: Vec<Slot>,
}

/// A child of `a` and `b` with `a`'s shares of it, or a copy of `a` when no graft fits within `crossover_tries` attempts, when
/// `b` is a lone core, or when either parent is not a valid body of at most `max_modules` modules.
pub fn crossover(
    a: &Node<Gene>,
    b: &Node<Gene>,
    params: &TreeParams,
    rng: &mut impl Rng,
) -> (Node<Gene>, Shares) {
    match graft(a, b, params, rng) {
        Some(g) => {
            let shares = g.shares();
            (g.child, shares)
        }
        None => (a.clone(), Shares::FIRST),
    }
}

impl Graft {
    /// The first parent's shares of the child: of its modules (body) and of its joints' oscillators
    /// (brain; the body's share when the child has no joint).
    pub fn shares(&self) -> Shares {
        let grafted = self.child.at(&self.slot_path);
        let (modules, joints) = (self.child.size(), count_joints(&self.child));
        let (grafted_modules, grafted_joints) =
            grafted.map_or((0, 0), |g| (g.size(), count_joints(g)));
        let body = Shares::fraction((modules - grafted_modules) as f64, modules as f64);
        let brain = if joints > 0 {
            Shares::fraction((joints - grafted_joints) as f64, joints as f64)
        } else {
            body
        };
        Shares { body, brain }
    }
}

fn count_joints(n: &Node<Gene>) -> usize {
    usize::from(n.kind == ModuleKind::Joint)
        + n.children().map(|(_, c)| count_joints(c)).sum::<usize>()
}

/// Each attempt draws a slot uniformly among every slot of `a` (occupied or free) and a subtree
/// uniformly among the non-core modules of `b`. It is accepted if the child's size stays within
/// [min_modules, max_modules] (as the original code had it, even when `a` is smaller), the copy puts no
/// joint on a joint (unless `allow_joint_on_joint`), and it fits in `a` once the slot's old content is
/// gone.
pub fn graft(
    a: &Node<Gene>,
    b: &Node<Gene>,
    params: &TreeParams,
    rng: &mut impl Rng,
) -> Option<Graft> {
    let la = Layout::of(a, params.max_modules)?;
    let lb = Layout::of(b, params.max_modules)?;
    if lb.size() < 2 {
        return None;
    }
    let slots = la.all_slots();
    let size_a = la.size();
    for _ in 0..params.crossover_tries {
        let at = pick(rng, &slots)?;
        let src = rng.random_range(1..lb.size());
        let old = la.child(at);
        let size = size_a - old.map_or(0, |c| la.subtree_size(c)) + lb.subtree_size(src);
        if size < params.min_modules || size > params.max_modules {
            continue;
        }
        let removed: Vec<_> = old.map(|c| la.subtree(c)).into_iter().collect();
        let source_path = lb.module(src).path.clone();
        let sub = b.at(&source_path)?;
        if !allowed_under(&la, at.parent, sub.kind, params) || !la.fits(&[(at, sub)], &removed) {
            continue;
        }
        let mut child = a.clone();
        let mut slot_path = la.module(at.parent).path.clone();
        child.at_mut(&slot_path)?.set_child(at.slot, sub.clone());
        slot_path.push(at.slot);
        return Some(Graft {
            child,
            slot_path,
            source_path,
        });
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::Body;
    use crate::rng::{Purpose, stream};
    use crate::tree::TreeGenome;

    fn random(id: u64, mean: f64) -> Node<Gene> {
        let params = TreeParams {
            random_size_mean: mean,
            ..TreeParams::default()
        };
        TreeGenome::random(&params, &mut stream(21, Purpose::Genesis, 0, id)).root
    }

    #[test]
    fn crossover_replaces_exactly_one_slots_content() {
        let params = TreeParams::default();
        let mut grafts = 0;
        let mut into_free = 0;
        for id in 0..300 {
            let (a, b) = (random(2 * id, 14.0), random(2 * id + 1, 14.0));
            let Some(g) = graft(&a, &b, &params, &mut stream(22, Purpose::Crossover, 0, id)) else {
                continue;
            };
            grafts += 1;
            // The replaced slot holds a copy of the chosen subtree of the second parent ...
            assert_eq!(g.child.at(&g.slot_path), b.at(&g.source_path));
            // ... and putting the first parent's content back gives the first parent.
            let (slot, parent) = g.slot_path.split_last().unwrap();
            let mut restored = g.child.clone();
            let holder = restored.at_mut(parent).unwrap();
            match a.at(&g.slot_path) {
                Some(old) => {
                    holder.set_child(*slot, old.clone());
                }
                None => {
                    into_free += 1;
                    holder.take_child(*slot);
                }
            }
            assert_eq!(restored, a);
            // The second parent gave the grafted modules and joints, the first the rest.
            let copied = b.at(&g.source_path).unwrap();
            let shares = g.shares();
            let size = g.child.size();
            let first = (size - copied.size()) as f64 / size as f64;
            assert_eq!(shares.body, first);
            let joints = count_joints(&g.child);
            if joints > 0 {
                let first = (joints - count_joints(copied)) as f64 / joints as f64;
                assert_eq!(shares.brain, first);
            }
            assert!(shares.body > 0.0 && shares.body < 1.0);
            assert!(size <= params.max_modules);
            assert!(size >= params.min_modules);
            Body::build_with_limit(&g.child, params.max_modules).unwrap();
        }
        assert!(grafts > 250, "{grafts}");
        assert!(into_free > 20, "{into_free}");
    }

    #[test]
    fn no_fitting_graft_gives_a_copy_of_the_first_parent() {
        let a = random(1, 12.0);
        let lone_core = TreeGenome::random(
            &TreeParams {
                slot_weights: [1.0, 0.0, 0.0],
                ..TreeParams::default()
            },
            &mut stream(0, Purpose::Genesis, 0, 0),
        )
        .root;
        assert_eq!(lone_core.size(), 1);
        let params = TreeParams::default();
        let mut rng = stream(23, Purpose::Crossover, 0, 0);
        let copy = (a.clone(), Shares::FIRST);
        assert_eq!(crossover(&a, &lone_core, &params, &mut rng), copy);
        let no_tries = TreeParams {
            crossover_tries: 0,
            ..params.clone()
        };
        assert_eq!(crossover(&a, &random(2, 12.0), &no_tries, &mut rng), copy);
        // A size window nothing fits in: the child would have to have exactly 50 modules.
        let window = TreeParams {
            min_modules: 50,
            ..params
        };
        let big = random(3, 20.0);
        assert!(big.size() < 50);
        for id in 0..20 {
            let (child, _) = crossover(&big, &random(4 + id, 10.0), &window, &mut rng);
            // Only a child of exactly 50 modules would do: else the copy of the first parent.
            assert!(child.size() == 50 || child == big, "{}", child.size());
        }
    }
}
