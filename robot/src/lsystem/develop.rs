//! Development of a grammar: parallel rewriting of the axiom, then a turtle that reads the sentence
//! and attaches modules on the grid.

use super::grammar::{Grammar, ModuleSymbol, Move, Symbol};
use crate::body::{ModuleKind, Node};
use crate::grid::{Cell, Frame, Rotation, Slot};
use std::collections::HashSet;

/// Rewriting passes applied to the axiom, as in the paper.
pub const REWRITE_PASSES: usize = 3;

/// Once a pass has written this many symbols it stops expanding: the rest of the sentence is copied
/// as it is. Genomes from evolution stay far below it (a few hundred symbols); it bounds the memory
/// and time a hostile grammar can ask for to about `REWRITE_PASSES * MAX_SENTENCE_LENGTH` symbols.
pub const MAX_SENTENCE_LENGTH: usize = 100_000;

/// The sentence after [`REWRITE_PASSES`] parallel passes from the axiom C.
///
/// In each pass every module symbol present at its start is replaced by its rule and every command is
/// copied, until the pass has written [`MAX_SENTENCE_LENGTH`] symbols (see there).
pub fn rewrite(grammar: &Grammar) -> Vec<Symbol> {
    let mut sentence = vec![Symbol::CORE];
    for _ in 0..REWRITE_PASSES {
        let mut next = Vec::with_capacity(sentence.len() * 4);
        let mut full = false;
        for &symbol in &sentence {
            match symbol {
                Symbol::Module(m) if !full => {
                    let rule = grammar.rule(m);
                    if next.len() + rule.len() > MAX_SENTENCE_LENGTH {
                        full = true;
                        next.push(symbol);
                    } else {
                        next.extend_from_slice(rule);
                    }
                }
                _ => next.push(symbol),
            }
        }
        sentence = next;
    }
    sentence
}

/// The rotation of a module with `child` symbol attached to a parent with `parent` symbol.
///
/// "Vertical" is a property of the symbol: BV and AJ2 are vertical, C, B and AJ1 are not. A vertical
/// symbol on a non-vertical parent turns 90 degrees, a non-vertical one on a vertical parent 270, all
/// others 0; summed along any chain from the core, a vertical module is thus rolled a quarter turn
/// about its attachment axis relative to the non-vertical modules of its lineage.
pub const fn rotation(parent: ModuleSymbol, child: ModuleSymbol) -> Rotation {
    match (parent.is_vertical(), child.is_vertical()) {
        (false, true) => Rotation::R90,
        (true, false) => Rotation::R270,
        _ => Rotation::R0,
    }
}

/// What a slot holding one of the original code's touch sensors points to (see [`Reader::sensor`]).
const SENSOR: usize = usize::MAX;

/// A module the turtle attached.
#[derive(Debug, Clone)]
struct Placed {
    symbol: ModuleSymbol,
    rotation: Rotation,
    cell: Cell,
    frame: Frame,
    parent: Option<(usize, Slot)>,
    children: [Option<usize>; 4],
}

/// Why the turtle dropped a module symbol (for tests and statistics).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Dropped {
    /// No mounting command was pending.
    NoMount,
    /// The cursor's module has no such slot (a joint has only its front).
    NoSlot,
    /// The slot already holds a module.
    SlotTaken,
    /// A joint on a joint.
    JointOnJoint,
    /// The body already has the maximum number of modules.
    Full,
    /// Another module already fills the cell.
    Collision,
}

/// What reading a sentence did, besides building the body.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Reading {
    /// Symbols read before the body was full (reading stops there: nothing more can attach).
    pub read: usize,
    /// Module symbols dropped, per reason.
    pub dropped: Vec<(Dropped, usize)>,
}

/// How long a mounting command stays pending.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum MountRule {
    /// The next module symbol consumes it, attached or dropped; moves in between keep it (ours).
    #[default]
    NextModule,
    /// It stays pending until a module is attached (the original code's).
    UntilAttached,
    /// Only a module symbol right after it uses it; any other symbol in between clears it (the paper's
    /// "must be followed by a module symbol", read literally).
    Adjacent,
}

/// What mounting and moving do on a joint, whose only slot is its front.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum JointRule {
    /// add_left / add_right on a joint drop the module, move_left / move_right on it do nothing (ours).
    #[default]
    FrontOnly,
    /// Every mount on a joint goes to its front; move_left / move_right on a joint go to its front child,
    /// and a left or right move that lands on a joint steps on into its front child (the original code's).
    AnyToFront,
}

/// What the original code's touch sensors fill (see [`Reader::sensor`]).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub enum SensorRule {
    /// A sensor takes its slot and nothing else: a module may still fill its cell from elsewhere.
    #[default]
    Slot,
    /// A sensor also fills its cell, as the original's grid check counts sensors. Placing a sensor is not
    /// checked there, so one may land on a filled cell; the original then re-checks the whole body at
    /// every later module and finds that overlap each time, so from then on no module attaches.
    Cell,
}

/// The turtle's reading rules. The default is ours; the others exist to measure what the original
/// code's rules change (`robot/examples/lsystem_size_heritability.rs`).
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq)]
pub struct ReadRules {
    /// How long a mounting command stays pending.
    pub mount: MountRule,
    /// Mounting and moving on a joint.
    pub joints: JointRule,
    /// What a touch sensor fills.
    pub sensors: SensorRule,
    /// Once the core's front, left and right slots are taken, every mount on the core goes to its back
    /// slot (the original code's special case); otherwise the back slot is never used (ours).
    pub core_back: bool,
}

/// The turtle: the body so far, the cursor and the pending mounting command.
struct Turtle {
    modules: Vec<Placed>,
    occupied: HashSet<Cell>,
    cursor: usize,
    pending: Option<Slot>,
    max_modules: usize,
    rules: ReadRules,
    /// A sensor overlaps another module or sensor: no module attaches any more ([`SensorRule::Cell`]).
    jammed: bool,
}

impl Turtle {
    fn new(max_modules: usize, rules: ReadRules) -> Turtle {
        Turtle {
            modules: vec![Placed {
                symbol: ModuleSymbol::Core,
                rotation: Rotation::R0,
                cell: Cell::ORIGIN,
                frame: Frame::CORE,
                parent: None,
                children: [None; 4],
            }],
            occupied: HashSet::from([Cell::ORIGIN]),
            cursor: 0,
            pending: None,
            max_modules: max_modules.max(1),
            rules,
            jammed: false,
        }
    }

    fn step(&mut self, symbol: Symbol) -> Option<Dropped> {
        if self.rules.mount == MountRule::Adjacent && !matches!(symbol, Symbol::Module(_)) {
            self.pending = None;
        }
        match symbol {
            // The only C of a sentence is its first symbol, the core the turtle starts on.
            Symbol::Module(ModuleSymbol::Core) => {}
            Symbol::Mount(m) => self.pending = Some(m.slot()),
            Symbol::Move(m) => self.walk(m),
            Symbol::Module(m) => {
                let pending = self.pending;
                let attached = self.attach(m);
                if attached.is_err() && self.rules.mount == MountRule::UntilAttached {
                    self.pending = pending;
                }
                return attached.err();
            }
        }
        None
    }

    fn is_joint(&self, index: usize) -> bool {
        self.modules[index].symbol.kind() == ModuleKind::Joint
    }

    fn walk(&mut self, m: Move) {
        let original = self.rules.joints == JointRule::AnyToFront;
        let sideways = matches!(m, Move::Left | Move::Right);
        let here = &self.modules[self.cursor];
        let next = match m {
            Move::Back => here.parent.map(|(p, _)| p),
            _ if original && sideways && self.is_joint(self.cursor) => {
                here.children[Slot::Front.index()]
            }
            Move::Front => here.children[Slot::Front.index()],
            Move::Left => here.children[Slot::Left.index()],
            Move::Right => here.children[Slot::Right.index()],
        };
        if let Some(n) = next.filter(|&n| n != SENSOR) {
            self.cursor = n;
            if original
                && sideways
                && self.is_joint(n)
                && let Some(front) = self.modules[n].children[Slot::Front.index()]
            {
                self.cursor = front;
            }
        }
    }

    /// The slot a mount on `slot` goes to on the cursor's module, under the reading rules.
    fn mount_slot(&self, slot: Slot) -> Slot {
        let here = &self.modules[self.cursor];
        if self.rules.joints == JointRule::AnyToFront && self.is_joint(self.cursor) {
            return Slot::Front;
        }
        let taken = |s: Slot| here.children[s.index()].is_some();
        if self.rules.core_back
            && self.cursor == 0
            && [Slot::Front, Slot::Left, Slot::Right]
                .into_iter()
                .all(taken)
            && !taken(Slot::Back)
        {
            return Slot::Back;
        }
        slot
    }

    /// Attaches `symbol` where the pending mount says, consuming the mount whatever happens.
    fn attach(&mut self, symbol: ModuleSymbol) -> Result<(), Dropped> {
        let pending = self.pending.take().ok_or(Dropped::NoMount)?;
        let slot = self.mount_slot(pending);
        let parent = &self.modules[self.cursor];
        let parent_kind = parent.symbol.kind();
        if !parent_kind.has_slot(slot) {
            return Err(Dropped::NoSlot);
        }
        if parent.children[slot.index()].is_some() {
            return Err(Dropped::SlotTaken);
        }
        if parent_kind == ModuleKind::Joint && symbol.kind() == ModuleKind::Joint {
            return Err(Dropped::JointOnJoint);
        }
        if self.modules.len() >= self.max_modules {
            return Err(Dropped::Full);
        }
        let cell = parent.cell + parent.frame.slot_direction(slot);
        if self.jammed || self.occupied.contains(&cell) {
            return Err(Dropped::Collision);
        }
        let rot = rotation(parent.symbol, symbol);
        let frame = parent.frame.child(slot, rot);
        let index = self.modules.len();
        self.modules[self.cursor].children[slot.index()] = Some(index);
        self.modules.push(Placed {
            symbol,
            rotation: rot,
            cell,
            frame,
            parent: Some((self.cursor, slot)),
            children: [None; 4],
        });
        self.occupied.insert(cell);
        self.cursor = index;
        Ok(())
    }

    /// The module tree, each module carrying its symbol.
    fn into_tree(self) -> Node<ModuleSymbol> {
        let links: Vec<Option<(usize, Slot)>> = self.modules.iter().map(|m| m.parent).collect();
        let mut nodes: Vec<Option<Node<ModuleSymbol>>> = self
            .modules
            .iter()
            .map(|m| Some(Node::new(m.symbol.kind(), m.rotation, m.symbol)))
            .collect();
        // Children are appended after their parents, so walking backwards completes every subtree
        // before it is attached.
        for index in (1..nodes.len()).rev() {
            if let (Some((parent, slot)), Some(child)) = (links[index], nodes[index].take())
                && let Some(p) = nodes[parent].as_mut()
            {
                p.set_child(slot, child);
            }
        }
        nodes
            .swap_remove(0)
            .unwrap_or_else(|| Node::new(ModuleKind::Core, Rotation::R0, ModuleSymbol::Core))
    }
}

/// Reads `sentence` with the turtle and returns the module tree (each module with its symbol) and what
/// the reading did.
///
/// The cursor starts on the core. A mounting command sets the slot (of the module under the cursor)
/// where the next module symbol goes; the next module symbol consumes it, whether it is attached or
/// dropped, and a module symbol with no pending mount is dropped. A module is attached only if the
/// cursor's module has that slot, the slot is free, it is not a joint on a joint, the body has fewer
/// than `max_modules` modules and its cell is empty; the cursor then moves onto it. move_back goes to
/// the parent (nothing at the core), the other moves into the child in that slot (nothing if empty).
pub fn read(sentence: &[Symbol], max_modules: usize) -> (Node<ModuleSymbol>, Reading) {
    read_with(sentence, max_modules, ReadRules::default())
}

/// [`read`] under other reading rules (see [`ReadRules`]).
pub fn read_with(
    sentence: &[Symbol],
    max_modules: usize,
    rules: ReadRules,
) -> (Node<ModuleSymbol>, Reading) {
    let mut reader = Reader::new(max_modules, rules);
    for &symbol in sentence {
        if reader.is_full() {
            break;
        }
        reader.step(symbol);
    }
    reader.finish()
}

/// A turtle read one symbol at a time, for studies that feed it symbols of their own (the original
/// code's touch sensors, see [`Reader::sensor`]); [`read`] and [`read_with`] are what decoding uses.
pub struct Reader {
    turtle: Turtle,
    reading: Reading,
}

impl Reader {
    /// A turtle on the core of an empty body.
    pub fn new(max_modules: usize, rules: ReadRules) -> Reader {
        Reader {
            turtle: Turtle::new(max_modules, rules),
            reading: Reading::default(),
        }
    }

    /// Whether the body has its maximum number of modules (nothing more can attach).
    pub fn is_full(&self) -> bool {
        self.turtle.modules.len() >= self.turtle.max_modules
    }

    /// Reads one symbol.
    pub fn step(&mut self, symbol: Symbol) {
        self.reading.read += 1;
        if let Some(reason) = self.turtle.step(symbol) {
            match self.reading.dropped.iter_mut().find(|(r, _)| *r == reason) {
                Some((_, n)) => *n += 1,
                None => self.reading.dropped.push((reason, 1)),
            }
        }
    }

    /// Reads the original code's touch-sensor symbol: with a mount pending on a core or brick whose
    /// slot (after the reading rules' core-back case) is free, the sensor takes the slot and the mount;
    /// the cursor stays, nothing counts towards the body, and no move enters it. Under
    /// [`SensorRule::Cell`] it also fills its cell, or jams the body if that cell is filled already.
    /// Otherwise nothing happens and the mount stays pending.
    pub fn sensor(&mut self) {
        self.reading.read += 1;
        let t = &mut self.turtle;
        if t.rules.mount == MountRule::Adjacent {
            t.pending = None;
        }
        let Some(pending) = t.pending else { return };
        let slot = t.mount_slot(pending);
        let here = &mut t.modules[t.cursor];
        if here.symbol.kind() != ModuleKind::Joint && here.children[slot.index()].is_none() {
            here.children[slot.index()] = Some(SENSOR);
            t.pending = None;
            if t.rules.sensors == SensorRule::Cell {
                let cell = here.cell + here.frame.slot_direction(slot);
                t.jammed |= !t.occupied.insert(cell);
            }
        }
    }

    /// The module tree (each module with its symbol) and what the reading did.
    pub fn finish(self) -> (Node<ModuleSymbol>, Reading) {
        (self.turtle.into_tree(), self.reading)
    }
}

/// The module tree `grammar` develops into, with at most `max_modules` modules.
pub fn develop(grammar: &Grammar, max_modules: usize) -> Node<ModuleSymbol> {
    read(&rewrite(grammar), max_modules).0
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::body::Body;
    use crate::lsystem::grammar::Mount;

    #[test]
    fn rotations_follow_verticality() {
        use ModuleSymbol::*;
        assert_eq!(rotation(Core, BrickVertical), Rotation::R90);
        assert_eq!(rotation(Brick, JointVertical), Rotation::R90);
        assert_eq!(rotation(JointVertical, Brick), Rotation::R270);
        assert_eq!(rotation(BrickVertical, JointHorizontal), Rotation::R270);
        assert_eq!(rotation(BrickVertical, JointVertical), Rotation::R0);
        assert_eq!(rotation(Core, JointHorizontal), Rotation::R0);
    }

    #[test]
    fn the_turtle_places_cells_as_the_body_does() {
        use Symbol::{Module as M, Mount as A, Move as V};
        let s = [
            Symbol::CORE,
            A(Mount::Front),
            M(ModuleSymbol::BrickVertical),
            A(Mount::Left),
            M(ModuleSymbol::Brick),
            V(Move::Back),
            A(Mount::Right),
            M(ModuleSymbol::JointHorizontal),
            A(Mount::Front),
            M(ModuleSymbol::JointVertical),
            V(Move::Back),
            V(Move::Back),
            V(Move::Back),
            A(Mount::Left),
            M(ModuleSymbol::Brick),
        ];
        let (tree, reading) = read(&s, 50);
        assert_eq!(reading.dropped, vec![(Dropped::JointOnJoint, 1)]);
        let body = Body::build(&tree).unwrap();
        let cells: Vec<Cell> = body.modules().iter().map(|m| m.cell).collect();
        // Core; front BV at +x, rolled so its left points up; its left brick above it, its right joint
        // below it; then the core's left brick.
        assert_eq!(
            cells,
            vec![
                Cell::ORIGIN,
                Cell::new(1, 0, 0),
                Cell::new(1, 0, 1),
                Cell::new(1, 0, -1),
                Cell::new(0, 1, 0),
            ]
        );
    }

    #[test]
    fn the_sentence_is_capped() {
        use Symbol::Module as M;
        let b = M(ModuleSymbol::Brick);
        let mut core = vec![Symbol::CORE];
        core.extend(std::iter::repeat_n(b, 999));
        let g = Grammar::new([core, vec![b; 1000], vec![], vec![], vec![]]).unwrap();
        let s = rewrite(&g);
        assert!(s.len() > MAX_SENTENCE_LENGTH, "{}", s.len());
        assert!(s.len() <= REWRITE_PASSES * MAX_SENTENCE_LENGTH + 1);
        assert_eq!(s[0], Symbol::CORE);
        assert_eq!(s.iter().filter(|x| **x == Symbol::CORE).count(), 1);
    }

    fn size_under(sentence: &[Symbol], rules: ReadRules) -> usize {
        read_with(sentence, 50, rules).0.size()
    }

    #[test]
    fn the_original_rules_read_the_same_sentence_differently() {
        use Symbol::{Module as M, Mount as A, Move as V};
        let ours = ReadRules::default();
        let rules = |mount, joints| ReadRules {
            mount,
            joints,
            ..ReadRules::default()
        };
        // A brick into a taken slot is dropped; with the mount kept, the next brick takes it elsewhere.
        let s = [
            Symbol::CORE,
            A(Mount::Front),
            M(ModuleSymbol::Brick),
            V(Move::Back),
            A(Mount::Front),
            M(ModuleSymbol::Brick),
            V(Move::Front),
            M(ModuleSymbol::Brick),
        ];
        assert_eq!(size_under(&s, ours), 2);
        assert_eq!(
            size_under(&s, rules(MountRule::UntilAttached, JointRule::FrontOnly)),
            3
        );
        // A move between the mount and its module clears it when read literally.
        let s = [
            Symbol::CORE,
            A(Mount::Left),
            V(Move::Front),
            M(ModuleSymbol::Brick),
        ];
        assert_eq!(size_under(&s, ours), 2);
        assert_eq!(
            size_under(&s, rules(MountRule::Adjacent, JointRule::FrontOnly)),
            1
        );
        // add_left on a joint: dropped by ours, the joint's front in the original.
        let s = [
            Symbol::CORE,
            A(Mount::Front),
            M(ModuleSymbol::JointHorizontal),
            A(Mount::Left),
            M(ModuleSymbol::Brick),
        ];
        assert_eq!(size_under(&s, ours), 2);
        assert_eq!(
            size_under(&s, rules(MountRule::NextModule, JointRule::AnyToFront)),
            3
        );
    }

    #[test]
    fn a_sensor_takes_a_slot_and_is_never_entered() {
        use Symbol::{Module as M, Mount as A, Move as V};
        let mut reader = Reader::new(50, ReadRules::default());
        for s in [Symbol::CORE, A(Mount::Front)] {
            reader.step(s);
        }
        reader.sensor();
        for s in [
            V(Move::Front),
            A(Mount::Front),
            M(ModuleSymbol::Brick),
            A(Mount::Left),
            M(ModuleSymbol::Brick),
        ] {
            reader.step(s);
        }
        let (tree, reading) = reader.finish();
        // The cursor stayed on the core: its front is the sensor's, its left took the brick.
        assert_eq!(tree.size(), 2);
        assert_eq!(reading.dropped, vec![(Dropped::SlotTaken, 1)]);
    }

    fn read_with_sensors(symbols: &[Option<Symbol>], rules: ReadRules) -> (usize, Reading) {
        let mut reader = Reader::new(50, rules);
        for s in symbols {
            match s {
                Some(s) => reader.step(*s),
                None => reader.sensor(),
            }
        }
        let (tree, reading) = reader.finish();
        (tree.size(), reading)
    }

    #[test]
    fn a_sensor_in_its_cell_blocks_it_and_one_on_a_filled_cell_jams_the_body() {
        use Symbol::{Module as M, Mount as A, Move as V};
        let b = || Some(M(ModuleSymbol::Brick));
        let cells = ReadRules {
            sensors: SensorRule::Cell,
            ..ReadRules::default()
        };
        // A sensor on the core's front; then bricks left, right, right curl round into that cell.
        let curl = [
            Some(Symbol::CORE),
            Some(A(Mount::Front)),
            None,
            Some(A(Mount::Left)),
            b(),
            Some(A(Mount::Right)),
            b(),
            Some(A(Mount::Right)),
            b(),
        ];
        assert_eq!(read_with_sensors(&curl, ReadRules::default()).0, 4);
        let (size, reading) = read_with_sensors(&curl, cells);
        assert_eq!(size, 3);
        assert_eq!(reading.dropped, vec![(Dropped::Collision, 1)]);
        // The bricks first, then the sensor onto the last one's cell: no module attaches after it.
        let jam = [
            Some(Symbol::CORE),
            Some(A(Mount::Left)),
            b(),
            Some(A(Mount::Right)),
            b(),
            Some(A(Mount::Right)),
            b(),
            Some(V(Move::Back)),
            Some(V(Move::Back)),
            Some(V(Move::Back)),
            Some(A(Mount::Front)),
            None,
            Some(A(Mount::Right)),
            b(),
        ];
        assert_eq!(read_with_sensors(&jam, ReadRules::default()).0, 5);
        let (size, reading) = read_with_sensors(&jam, cells);
        assert_eq!(size, 4);
        assert_eq!(reading.dropped, vec![(Dropped::Collision, 1)]);
    }

    #[test]
    fn the_core_back_takes_every_mount_once_the_other_slots_are_full() {
        use Symbol::{Module as M, Mount as A, Move as V};
        let b = M(ModuleSymbol::Brick);
        let mut s = vec![Symbol::CORE];
        for m in [
            Mount::Front,
            Mount::Left,
            Mount::Right,
            Mount::Front,
            Mount::Left,
        ] {
            s.extend([A(m), b, V(Move::Back)]);
        }
        let back = ReadRules {
            core_back: true,
            ..ReadRules::default()
        };
        assert_eq!(size_under(&s, ReadRules::default()), 4);
        let (tree, reading) = read_with(&s, 50, back);
        assert_eq!(tree.size(), 5);
        assert!(tree.child(Slot::Back).is_some());
        assert_eq!(reading.dropped, vec![(Dropped::SlotTaken, 1)]);
    }
}
