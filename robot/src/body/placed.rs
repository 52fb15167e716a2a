//! A body laid out on the grid: every module with its cell and frame, checked for collisions and size.

use super::error::BodyError;
use super::tree::{ModuleKind, Node, path_name};
use crate::grid::{Cell, Frame, Rotation, Slot};
use std::collections::HashMap;

/// The most modules a body may have unless a caller sets another limit.
pub const MAX_MODULES: usize = 50;

/// One module of a placed body.
#[derive(Debug, Clone, PartialEq)]
pub struct PlacedModule {
    /// Module kind.
    pub kind: ModuleKind,
    /// Rotation relative to the parent.
    pub rotation: Rotation,
    /// Grid cell it fills.
    pub cell: Cell,
    /// Orientation in the world.
    pub frame: Frame,
    /// Index of the parent module in [`Body::modules`] and the parent's slot it hangs from (none for the core).
    pub parent: Option<(usize, Slot)>,
    /// Slots from the core down to this module.
    pub path: Vec<Slot>,
    /// Number of children.
    pub children: usize,
}

impl PlacedModule {
    /// Whether this is a non-core module without children.
    pub fn is_leaf(&self) -> bool {
        self.kind != ModuleKind::Core && self.children == 0
    }
}

/// A module waiting to be placed: node, parent index and slot, cell, frame, path.
type Pending<'a, P> = (&'a Node<P>, Option<(usize, Slot)>, Cell, Frame, Vec<Slot>);

/// A valid body: modules in depth-first pre-order (children in canonical slot order), the core first.
///
/// That order is also the order of joints, and so of the brain's oscillators, everywhere in heredity.
#[derive(Debug, Clone, PartialEq)]
pub struct Body {
    modules: Vec<PlacedModule>,
}

impl Body {
    /// Places a tree with the default module limit ([`MAX_MODULES`]).
    pub fn build<P>(tree: &Node<P>) -> Result<Body, BodyError> {
        Body::build_with_limit(tree, MAX_MODULES)
    }

    /// Places a tree, rejecting it if the root is not a core, if it has a core elsewhere, if two modules
    /// share a cell, or if it has more than `max_modules` modules.
    pub fn build_with_limit<P>(tree: &Node<P>, max_modules: usize) -> Result<Body, BodyError> {
        if tree.kind != ModuleKind::Core {
            return Err(BodyError::RootNotCore { found: tree.kind });
        }
        let size = tree.size();
        if size > max_modules {
            return Err(BodyError::TooManyModules {
                count: size,
                max: max_modules,
            });
        }
        let mut modules: Vec<PlacedModule> = Vec::with_capacity(size);
        let mut occupied: HashMap<Cell, usize> = HashMap::with_capacity(size);
        // Explicit stack: depth is bounded by the module limit, but we never recurse on input anyway.
        let mut stack: Vec<Pending<'_, P>> =
            vec![(tree, None, Cell::ORIGIN, Frame::CORE, Vec::new())];
        while let Some((node, parent, cell, frame, path)) = stack.pop() {
            if parent.is_some() && node.kind == ModuleKind::Core {
                return Err(BodyError::NestedCore {
                    path: path_name(&path),
                });
            }
            if let Some(&other) = occupied.get(&cell) {
                return Err(BodyError::Collision {
                    cell,
                    first: path_name(&modules[other].path),
                    second: path_name(&path),
                });
            }
            let index = modules.len();
            occupied.insert(cell, index);
            let kids: Vec<_> = node.children().collect();
            for &(slot, child) in kids.iter().rev() {
                if !node.kind.has_slot(slot) {
                    return Err(BodyError::NoSuchSlot {
                        kind: node.kind,
                        slot: slot.name().to_string(),
                        path: path_name(&path),
                    });
                }
                let cframe = frame.child(slot, child.rotation);
                let mut cpath = path.clone();
                cpath.push(slot);
                stack.push((
                    child,
                    Some((index, slot)),
                    cell + frame.slot_direction(slot),
                    cframe,
                    cpath,
                ));
            }
            modules.push(PlacedModule {
                kind: node.kind,
                rotation: node.rotation,
                cell,
                frame,
                parent,
                path,
                children: kids.len(),
            });
        }
        Ok(Body { modules })
    }

    /// Every module, the core first, in depth-first pre-order.
    pub fn modules(&self) -> &[PlacedModule] {
        &self.modules
    }

    /// Number of modules, the core included.
    pub fn size(&self) -> usize {
        self.modules.len()
    }

    /// Indices (into [`Body::modules`]) of the joints, in body order.
    pub fn joint_indices(&self) -> impl Iterator<Item = usize> + '_ {
        self.modules
            .iter()
            .enumerate()
            .filter(|(_, m)| m.kind == ModuleKind::Joint)
            .map(|(i, _)| i)
    }

    /// Number of joints.
    pub fn joint_count(&self) -> usize {
        self.joint_indices().count()
    }

    /// Inclusive bounds (min, max) of the occupied cells.
    pub fn bounds(&self) -> (Cell, Cell) {
        let mut lo = Cell::ORIGIN;
        let mut hi = Cell::ORIGIN;
        for m in &self.modules {
            let c = m.cell;
            lo = Cell::new(lo.x.min(c.x), lo.y.min(c.y), lo.z.min(c.z));
            hi = Cell::new(hi.x.max(c.x), hi.y.max(c.y), hi.z.max(c.z));
        }
        (lo, hi)
    }

    /// Extent of the bounding box in cells along x, y and z.
    pub fn extent(&self) -> [u32; 3] {
        let (lo, hi) = self.bounds();
        [
            (hi.x - lo.x + 1) as u32,
            (hi.y - lo.y + 1) as u32,
            (hi.z - lo.z + 1) as u32,
        ]
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn brick() -> Node {
        Node::new(ModuleKind::Brick, Rotation::R0, ())
    }

    #[test]
    fn modules_are_placed_along_slot_directions() {
        let mut core = Node::new(ModuleKind::Core, Rotation::R0, ());
        let mut b = brick();
        b.set_child(Slot::Left, brick());
        core.set_child(Slot::Back, b);
        let body = Body::build(&core).unwrap();
        let cells: Vec<Cell> = body.modules().iter().map(|m| m.cell).collect();
        // The back brick faces -x, so its left is -y.
        assert_eq!(
            cells,
            vec![Cell::ORIGIN, Cell::new(-1, 0, 0), Cell::new(-1, -1, 0)]
        );
    }

    #[test]
    fn a_ring_of_bricks_collides_and_names_the_cell() {
        // front (1,0,0) facing +x; its left (1,1,0) facing +y; that one's left is -x: (0,1,0),
        // which the core's left brick already fills.
        let mut core = Node::new(ModuleKind::Core, Rotation::R0, ());
        let mut b1 = brick();
        let mut b2 = brick();
        b2.set_child(Slot::Left, brick());
        b1.set_child(Slot::Left, b2);
        core.set_child(Slot::Front, b1);
        core.set_child(Slot::Left, brick());
        let err = Body::build(&core).unwrap_err();
        match &err {
            BodyError::Collision { cell, .. } => assert_eq!(*cell, Cell::new(0, 1, 0)),
            other => panic!("expected a collision, got {other}"),
        }
        assert!(err.to_string().contains("(0, 1, 0)"), "{err}");
    }

    #[test]
    fn too_many_modules_is_rejected() {
        let mut core = Node::new(ModuleKind::Core, Rotation::R0, ());
        let mut chain = brick();
        for _ in 0..5 {
            let mut b = brick();
            b.set_child(Slot::Front, chain);
            chain = b;
        }
        core.set_child(Slot::Front, chain);
        assert!(matches!(
            Body::build_with_limit(&core, 5),
            Err(BodyError::TooManyModules { count: 7, max: 5 })
        ));
        assert_eq!(Body::build(&core).unwrap().size(), 7);
    }
}
