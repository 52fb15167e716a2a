//! The innovation registry of a run: one counter of link innovation numbers and one of hidden node
//! ids, and, within the current generation, the numbers already given to each structural change.

use super::error::CppnError;
use super::genes::{FIRST_HIDDEN, INPUTS, OUTPUT, is_source_only};
use serde::{Deserialize, Serialize};
use std::collections::BTreeMap;

/// Innovation numbers of the initial genome's links: input `i` (and the bias, `i = 8`) to the output
/// has number `i`.
pub const INITIAL_LINKS: u64 = INPUTS as u64 + 1;

/// What splitting a link creates: a node and the two links that replace the split one.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Split {
    /// The new hidden node.
    pub node: u64,
    /// Innovation of the link from the split link's source into the node.
    pub into: u64,
    /// Innovation of the link from the node to the split link's target.
    pub out: u64,
}

/// Numbers for structural mutations, kept by the master for a whole run.
///
/// The same structural change within one generation gets the same numbers: a new link between the
/// same two nodes, or the split of the same link (by its innovation number). [`begin_generation`]
/// forgets those changes and keeps the counters, so numbers are never reused within a run. Its state
/// is saved with every generation (JSON) so that a resumed run hands out exactly the same numbers.
///
/// [`begin_generation`]: InnovationRegistry::begin_generation
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct InnovationRegistry {
    next_innovation: u64,
    next_node: u64,
    links: BTreeMap<(u64, u64), u64>,
    splits: BTreeMap<u64, Split>,
}

impl Default for InnovationRegistry {
    fn default() -> Self {
        InnovationRegistry::new()
    }
}

/// The registry as stored: counters, then this generation's changes as lists (JSON has no tuple keys).
#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct Stored {
    next_innovation: u64,
    next_node: u64,
    links: Vec<StoredLink>,
    splits: Vec<StoredSplit>,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct StoredLink {
    from: u64,
    to: u64,
    innovation: u64,
}

#[derive(Debug, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct StoredSplit {
    link: u64,
    node: u64,
    into: u64,
    out: u64,
}

impl InnovationRegistry {
    /// The registry at the start of a run: the initial genome's numbers are taken.
    pub fn new() -> InnovationRegistry {
        InnovationRegistry {
            next_innovation: INITIAL_LINKS,
            next_node: FIRST_HIDDEN,
            links: BTreeMap::new(),
            splits: BTreeMap::new(),
        }
    }

    /// Forgets this generation's changes (counters stay): call before breeding each generation.
    pub fn begin_generation(&mut self) {
        self.links.clear();
        self.splits.clear();
    }

    /// The innovation number of a new link `from -> to`. A link from an input or the bias to the output
    /// (one the initial genome has, removed and added again) always gets its initial number.
    pub fn link(&mut self, from: u64, to: u64) -> u64 {
        if to == OUTPUT && is_source_only(from) {
            return from;
        }
        let next = &mut self.next_innovation;
        *self.links.entry((from, to)).or_insert_with(|| {
            let n = *next;
            *next += 1;
            n
        })
    }

    /// The node and links that replace the link with innovation `link` when it is split.
    pub fn split(&mut self, link: u64) -> Split {
        if let Some(s) = self.splits.get(&link) {
            return *s;
        }
        let s = Split {
            node: self.next_node,
            into: self.next_innovation,
            out: self.next_innovation + 1,
        };
        self.next_node += 1;
        self.next_innovation += 2;
        self.splits.insert(link, s);
        s
    }

    /// The next innovation number to be handed out.
    pub fn next_innovation(&self) -> u64 {
        self.next_innovation
    }

    /// The next hidden node id to be handed out.
    pub fn next_node(&self) -> u64 {
        self.next_node
    }

    /// The state as compact JSON.
    pub fn to_json(&self) -> String {
        let stored = Stored {
            next_innovation: self.next_innovation,
            next_node: self.next_node,
            links: self
                .links
                .iter()
                .map(|(&(from, to), &innovation)| StoredLink {
                    from,
                    to,
                    innovation,
                })
                .collect(),
            splits: self
                .splits
                .iter()
                .map(|(&link, s)| StoredSplit {
                    link,
                    node: s.node,
                    into: s.into,
                    out: s.out,
                })
                .collect(),
        };
        // Plain integers always serialise.
        serde_json::to_string(&stored).unwrap_or_default()
    }

    /// A registry from [`InnovationRegistry::to_json`]; every recorded number must lie below its counter.
    pub fn from_json(text: &str) -> Result<InnovationRegistry, CppnError> {
        let bad = |m: String| CppnError::Registry(m);
        let s: Stored = serde_json::from_str(text).map_err(|e| bad(e.to_string()))?;
        if s.next_innovation < INITIAL_LINKS || s.next_node < FIRST_HIDDEN {
            return Err(bad(format!(
                "counters {} / {} are below the initial genome's {INITIAL_LINKS} / {FIRST_HIDDEN}",
                s.next_innovation, s.next_node
            )));
        }
        let mut r = InnovationRegistry {
            next_innovation: s.next_innovation,
            next_node: s.next_node,
            links: BTreeMap::new(),
            splits: BTreeMap::new(),
        };
        for l in s.links {
            if l.innovation >= r.next_innovation
                || r.links.insert((l.from, l.to), l.innovation).is_some()
            {
                return Err(bad(format!(
                    "link {} -> {} with innovation {} is repeated or not below the counter",
                    l.from, l.to, l.innovation
                )));
            }
        }
        for sp in s.splits {
            let split = Split {
                node: sp.node,
                into: sp.into,
                out: sp.out,
            };
            if sp.node >= r.next_node
                || sp.into >= r.next_innovation
                || sp.out >= r.next_innovation
                || r.splits.insert(sp.link, split).is_some()
            {
                return Err(bad(format!(
                    "split of link {} is repeated or not below the counters",
                    sp.link
                )));
            }
        }
        Ok(r)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_same_change_in_one_generation_gets_the_same_numbers() {
        let mut r = InnovationRegistry::new();
        assert_eq!(r.link(4, 9), 4, "initial links keep their numbers");
        let a = r.link(0, 10);
        assert_eq!(a, INITIAL_LINKS);
        assert_eq!(r.link(0, 10), a);
        let b = r.link(1, 10);
        assert_eq!(b, a + 1);
        let s = r.split(3);
        assert_eq!(r.split(3), s);
        assert_eq!(s.node, FIRST_HIDDEN);
        assert_eq!((s.into, s.out), (b + 1, b + 2));
        r.begin_generation();
        // A new generation: the same change gets fresh numbers, nothing is reused.
        assert_eq!(r.link(0, 10), b + 3);
        let s2 = r.split(3);
        assert_eq!(s2.node, FIRST_HIDDEN + 1);
        assert!(s2.into > b + 3);
    }

    #[test]
    fn the_state_round_trips_and_bad_states_are_refused() {
        let mut r = InnovationRegistry::new();
        r.link(2, 10);
        r.split(4);
        r.link(10, 9);
        let text = r.to_json();
        let back = InnovationRegistry::from_json(&text).unwrap();
        assert_eq!(back, r);
        // The restored registry continues exactly as the original would.
        let (mut x, mut y) = (r.clone(), back);
        assert_eq!(x.link(5, 11), y.link(5, 11));
        assert_eq!(x.split(4), y.split(4));
        assert!(InnovationRegistry::from_json("{}").is_err());
        assert!(
            InnovationRegistry::from_json(
                r#"{"next_innovation":3,"next_node":10,"links":[],"splits":[]}"#
            )
            .is_err()
        );
        assert!(
            InnovationRegistry::from_json(
                r#"{"next_innovation":12,"next_node":10,"links":[{"from":0,"to":9,"innovation":12}],"splits":[]}"#
            )
            .is_err()
        );
        assert!(
            InnovationRegistry::from_json(
                r#"{"next_innovation":12,"next_node":10,"links":[],"splits":[],"extra":1}"#
            )
            .is_err()
        );
    }
}
