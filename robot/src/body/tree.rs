//! The module tree: a core at the root, bricks and joints below, each node carrying a payload `P`.
//!
//! A plain body uses `P = ()`; the tree encoding stores each joint's oscillator genes in the payload, so that
//! variation operators move genes together with the modules that carry them.

use crate::grid::{Rotation, Slot};
use std::fmt;

/// The three kinds of module.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum ModuleKind {
    /// The unique root module ("head"), four slots.
    Core,
    /// A passive structural block, three child slots.
    Brick,
    /// A motorised hinge, one child slot.
    Joint,
}

impl ModuleKind {
    /// The name used in body files.
    pub const fn name(self) -> &'static str {
        match self {
            ModuleKind::Core => "core",
            ModuleKind::Brick => "brick",
            ModuleKind::Joint => "joint",
        }
    }

    /// The kind for a body-file name.
    pub fn from_name(name: &str) -> Option<ModuleKind> {
        [ModuleKind::Core, ModuleKind::Brick, ModuleKind::Joint]
            .into_iter()
            .find(|k| k.name() == name)
    }

    /// The slots children may occupy, in canonical order.
    pub const fn slots(self) -> &'static [Slot] {
        match self {
            ModuleKind::Core => &[Slot::Front, Slot::Left, Slot::Right, Slot::Back],
            ModuleKind::Brick => &[Slot::Front, Slot::Left, Slot::Right],
            ModuleKind::Joint => &[Slot::Front],
        }
    }

    /// Whether a child may sit in `slot`.
    pub fn has_slot(self, slot: Slot) -> bool {
        self.slots().contains(&slot)
    }
}

impl fmt::Display for ModuleKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// One module of a tree with its children, indexed by slot.
#[derive(Debug, Clone, PartialEq)]
pub struct Node<P = ()> {
    /// What module this is.
    pub kind: ModuleKind,
    /// Rotation about the attachment axis relative to the parent (always `R0` for the core).
    pub rotation: Rotation,
    /// Per-module data (genes) carried along with the module.
    pub payload: P,
    children: [Option<Box<Node<P>>>; 4],
}

/// A body without genes: what body files describe.
pub type BodyTree = Node<()>;

impl<P> Node<P> {
    /// A childless module.
    pub fn new(kind: ModuleKind, rotation: Rotation, payload: P) -> Self {
        Node {
            kind,
            rotation,
            payload,
            children: [None, None, None, None],
        }
    }

    /// The child in `slot`, if any.
    pub fn child(&self, slot: Slot) -> Option<&Node<P>> {
        self.children[slot.index()].as_deref()
    }

    /// Mutable access to the child in `slot`.
    pub fn child_mut(&mut self, slot: Slot) -> Option<&mut Node<P>> {
        self.children[slot.index()].as_deref_mut()
    }

    /// Puts `child` into `slot`, returning what was there.
    ///
    /// # Panics
    /// If this kind of module has no such slot: callers check `kind.has_slot` (a programming error, never input).
    pub fn set_child(&mut self, slot: Slot, child: Node<P>) -> Option<Node<P>> {
        assert!(
            self.kind.has_slot(slot),
            "{} has no {} slot",
            self.kind,
            slot
        );
        self.children[slot.index()]
            .replace(Box::new(child))
            .map(|b| *b)
    }

    /// Removes and returns the child in `slot`.
    pub fn take_child(&mut self, slot: Slot) -> Option<Node<P>> {
        self.children[slot.index()].take().map(|b| *b)
    }

    /// Children with their slots, in canonical slot order.
    pub fn children(&self) -> impl Iterator<Item = (Slot, &Node<P>)> {
        Slot::ALL
            .into_iter()
            .filter_map(|s| self.child(s).map(|c| (s, c)))
    }

    /// Mutable children with their slots, in canonical slot order.
    pub fn children_mut(&mut self) -> impl Iterator<Item = (Slot, &mut Node<P>)> {
        Slot::ALL
            .into_iter()
            .zip(self.children.iter_mut())
            .filter_map(|(s, c)| c.as_deref_mut().map(|c| (s, c)))
    }

    /// Free slots of this module, in canonical order.
    pub fn free_slots(&self) -> impl Iterator<Item = Slot> + '_ {
        self.kind
            .slots()
            .iter()
            .copied()
            .filter(|s| self.child(*s).is_none())
    }

    /// Whether this module has no children.
    pub fn is_leaf(&self) -> bool {
        self.children.iter().all(Option::is_none)
    }

    /// Number of modules in this subtree.
    pub fn size(&self) -> usize {
        1 + self.children().map(|(_, c)| c.size()).sum::<usize>()
    }

    /// The subtree at `path` (slots from this node down).
    pub fn at(&self, path: &[Slot]) -> Option<&Node<P>> {
        path.iter().try_fold(self, |n, s| n.child(*s))
    }

    /// The mutable subtree at `path`.
    pub fn at_mut(&mut self, path: &[Slot]) -> Option<&mut Node<P>> {
        path.iter().try_fold(self, |n, s| n.child_mut(*s))
    }

    /// Paths of every module in depth-first pre-order (children in canonical slot order); the root is `[]`.
    pub fn paths(&self) -> Vec<Vec<Slot>> {
        let mut out = Vec::new();
        let mut stack = vec![(self, Vec::new())];
        while let Some((n, p)) = stack.pop() {
            // Push in reverse so that the canonical first slot is visited first.
            for (s, c) in n.children().collect::<Vec<_>>().into_iter().rev() {
                let mut cp = p.clone();
                cp.push(s);
                stack.push((c, cp));
            }
            out.push(p);
        }
        out
    }

    /// The same tree with every payload mapped.
    pub fn map<Q>(&self, f: &mut impl FnMut(&Node<P>) -> Q) -> Node<Q> {
        let mut out = Node::new(self.kind, self.rotation, f(self));
        for (s, c) in self.children() {
            out.children[s.index()] = Some(Box::new(c.map(f)));
        }
        out
    }

    /// The path of the first joint (depth-first pre-order) whose parent is a joint, if any.
    pub fn joint_on_joint(&self) -> Option<Vec<Slot>> {
        let mut stack = vec![(self, Vec::new())];
        while let Some((n, p)) = stack.pop() {
            for (s, c) in n.children().collect::<Vec<_>>().into_iter().rev() {
                let mut cp = p.clone();
                cp.push(s);
                stack.push((c, cp));
            }
            if n.kind == ModuleKind::Joint
                && let Some((s, _)) = n.children().find(|(_, c)| c.kind == ModuleKind::Joint)
            {
                let mut cp = p;
                cp.push(s);
                return Some(cp);
            }
        }
        None
    }

    /// The bare body of this tree, dropping payloads.
    pub fn shape(&self) -> BodyTree {
        self.map(&mut |_| ())
    }
}

/// Dotted path of a module from the core, for messages: `core.back.front`.
pub fn path_name(path: &[Slot]) -> String {
    let mut s = String::from("core");
    for slot in path {
        s.push('.');
        s.push_str(slot.name());
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn children_mut_visits_children_in_slot_order() {
        let mut core = Node::new(ModuleKind::Core, Rotation::R0, 0);
        for (i, slot) in [Slot::Back, Slot::Front, Slot::Right]
            .into_iter()
            .enumerate()
        {
            core.set_child(slot, Node::new(ModuleKind::Brick, Rotation::R0, i));
        }
        let seen: Vec<(Slot, usize)> = core.children_mut().map(|(s, c)| (s, c.payload)).collect();
        assert_eq!(
            seen,
            vec![(Slot::Front, 1), (Slot::Right, 2), (Slot::Back, 0)]
        );
        for (_, c) in core.children_mut() {
            c.payload += 10;
        }
        assert_eq!(core.child(Slot::Right).map(|c| c.payload), Some(12));
    }
}
