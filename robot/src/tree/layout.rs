//! Where a valid tree's modules sit, and whether a subtree would fit at an attachment point.
//!
//! Variation operators check a candidate change geometrically against this layout before applying it,
//! so that they only ever produce valid bodies without rebuilding the whole tree for every attempt.

use crate::body::{Body, Node, PlacedModule};
use crate::grid::{Cell, Frame, Slot};
use std::collections::HashMap;
use std::ops::Range;

/// A slot of a placed module: where a subtree can be attached.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Attachment {
    /// Index of the module in body order.
    pub parent: usize,
    /// Its slot.
    pub slot: Slot,
}

/// A valid body's modules with their cells, subtree extents and children.
pub struct Layout {
    body: Body,
    /// Modules in each module's subtree; in body order the subtree of `i` is `i..i + sizes[i]`.
    sizes: Vec<usize>,
    /// Child module index in each slot of each module.
    children: Vec<[Option<usize>; 4]>,
    occupied: HashMap<Cell, usize>,
}

impl Layout {
    /// The layout of `root`, or `None` if it is not a valid body of at most `max_modules` modules.
    pub fn of<P>(root: &Node<P>, max_modules: usize) -> Option<Layout> {
        let body = Body::build_with_limit(root, max_modules).ok()?;
        let n = body.size();
        let mut sizes = vec![1; n];
        let mut children = vec![[None; 4]; n];
        let mut occupied = HashMap::with_capacity(n);
        for (i, m) in body.modules().iter().enumerate() {
            occupied.insert(m.cell, i);
            if let Some((p, s)) = m.parent {
                children[p][s.index()] = Some(i);
            }
        }
        // Children come after their parents in body order.
        for i in (1..n).rev() {
            if let Some((p, _)) = body.modules()[i].parent {
                sizes[p] += sizes[i];
            }
        }
        Some(Layout {
            body,
            sizes,
            children,
            occupied,
        })
    }

    /// Number of modules.
    pub fn size(&self) -> usize {
        self.body.size()
    }

    /// The placed module `i`.
    pub fn module(&self, i: usize) -> &PlacedModule {
        &self.body.modules()[i]
    }

    /// Modules in the subtree of `i`.
    pub fn subtree_size(&self, i: usize) -> usize {
        self.sizes[i]
    }

    /// Body-order indices of the subtree of `i`.
    pub fn subtree(&self, i: usize) -> Range<usize> {
        i..i + self.sizes[i]
    }

    /// The module in `a`, if the slot is occupied.
    pub fn child(&self, a: Attachment) -> Option<usize> {
        self.children[a.parent][a.slot.index()]
    }

    /// Where module `i` hangs from (`None` for the core).
    pub fn attachment_of(&self, i: usize) -> Option<Attachment> {
        self.module(i)
            .parent
            .map(|(parent, slot)| Attachment { parent, slot })
    }

    /// Every slot of every module, occupied or not, in body order.
    pub fn all_slots(&self) -> Vec<Attachment> {
        self.body
            .modules()
            .iter()
            .enumerate()
            .flat_map(|(parent, m)| {
                m.kind
                    .slots()
                    .iter()
                    .map(move |&slot| Attachment { parent, slot })
            })
            .collect()
    }

    /// Empty slots whose cell no module fills: where one new module can always go.
    pub fn free_slots(&self) -> Vec<Attachment> {
        self.all_slots()
            .into_iter()
            .filter(|a| self.child(*a).is_none() && !self.occupied.contains_key(&self.cell_at(*a)))
            .collect()
    }

    /// The cell a module attached at `a` fills.
    pub fn cell_at(&self, a: Attachment) -> Cell {
        let m = self.module(a.parent);
        m.cell + m.frame.slot_direction(a.slot)
    }

    /// Whether placing each subtree at its attachment, after the subtrees of `removed` are taken out,
    /// leaves every module in a cell of its own. The placed subtrees must not contain a core.
    pub fn fits<P>(&self, placements: &[(Attachment, &Node<P>)], removed: &[Range<usize>]) -> bool {
        let mut new_cells: Vec<Cell> = Vec::new();
        for &(a, sub) in placements {
            let parent = self.module(a.parent);
            let start = self.cell_at(a);
            let frame = parent.frame.child(a.slot, sub.rotation);
            let mut stack: Vec<(&Node<P>, Cell, Frame)> = vec![(sub, start, frame)];
            while let Some((node, cell, frame)) = stack.pop() {
                let taken_by_kept = self
                    .occupied
                    .get(&cell)
                    .is_some_and(|k| !removed.iter().any(|r| r.contains(k)));
                if taken_by_kept || new_cells.contains(&cell) {
                    return false;
                }
                new_cells.push(cell);
                for (slot, child) in node.children() {
                    stack.push((
                        child,
                        cell + frame.slot_direction(slot),
                        frame.child(slot, child.rotation),
                    ));
                }
            }
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::ModuleKind;
    use crate::grid::Rotation;
    use crate::rng::{Purpose, stream};
    use crate::tree::{TreeGenome, TreeParams};
    use rand::RngExt;

    fn brick() -> Node {
        Node::new(ModuleKind::Brick, Rotation::R0, ())
    }

    #[test]
    fn sizes_and_children_follow_the_tree() {
        let mut core = Node::new(ModuleKind::Core, Rotation::R0, ());
        let mut b = brick();
        b.set_child(Slot::Left, brick());
        b.set_child(Slot::Front, brick());
        core.set_child(Slot::Back, b);
        core.set_child(Slot::Front, brick());
        let l = Layout::of(&core, 50).unwrap();
        // Body order: core, front brick, back brick, its front, its left.
        assert_eq!(l.size(), 5);
        assert_eq!(l.subtree(0), 0..5);
        assert_eq!(l.subtree(2), 2..5);
        assert_eq!(l.subtree_size(1), 1);
        let back = Attachment {
            parent: 0,
            slot: Slot::Back,
        };
        assert_eq!(l.child(back), Some(2));
        assert_eq!(l.attachment_of(2), Some(back));
        assert_eq!(l.all_slots().len(), 4 + 3 * 4);
        // Free: core left/right, front brick's three, back brick's right, the two leaves' three each.
        assert_eq!(l.free_slots().len(), 2 + 3 + 1 + 3 + 3);
        assert!(Layout::of(&core, 4).is_none());
    }

    /// The geometric check agrees with building the changed tree, for every kind of change it judges.
    #[test]
    fn fits_agrees_with_building_the_result() {
        let params = TreeParams {
            random_size_mean: 25.0,
            random_size_sd: 10.0,
            ..TreeParams::default()
        };
        let mut agree = [0usize; 2];
        for id in 0..400 {
            let mut rng = stream(11, Purpose::Genesis, 0, id);
            let a = TreeGenome::random(&params, &mut rng).root;
            let b = TreeGenome::random(&params, &mut rng).root;
            let la = Layout::of(&a, usize::MAX).unwrap();
            let lb = Layout::of(&b, usize::MAX).unwrap();
            if lb.size() < 2 {
                continue;
            }
            for _ in 0..10 {
                // Replace one slot's content of `a` by a subtree of `b`.
                let slots = la.all_slots();
                let at = slots[rng.random_range(0..slots.len())];
                let src = rng.random_range(1..lb.size());
                let sub = b.at(&lb.module(src).path).unwrap();
                let removed: Vec<_> = la.child(at).map(|c| la.subtree(c)).into_iter().collect();
                let predicted = la.fits(&[(at, sub)], &removed);
                let mut changed = a.clone();
                changed
                    .at_mut(&la.module(at.parent).path)
                    .unwrap()
                    .set_child(at.slot, sub.clone());
                let actual = Body::build_with_limit(&changed, usize::MAX).is_ok();
                assert_eq!(predicted, actual, "replacement, tree {id}");
                agree[usize::from(actual)] += 1;
            }
        }
        // Both outcomes occur, so the comparison tested something.
        assert!(agree[0] > 100 && agree[1] > 100, "{agree:?}");
    }
}
