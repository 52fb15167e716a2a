//! Checking a CPPN genome (no dangling link, no cycle) and compiling it into a feed-forward network
//! that is evaluated in topological order, every node once per query.

use super::error::CppnError;
use super::genes::{
    Activation, BIAS, FIRST_HIDDEN, HiddenNode, INPUTS, Link, MAX_WEIGHT, OUTPUT, is_source_only,
};

/// The most hidden nodes a genome may have (evolution adds one with probability 0.01 per child).
pub const MAX_HIDDEN: usize = 1000;
/// The most links a genome may have.
pub const MAX_LINKS: usize = 10_000;

/// Dense index of a node: inputs and bias keep their id (0-8), the output is 9, hidden node k (by id)
/// is 10 + k. `None` for an id the genome does not have.
fn index_of(hidden: &[HiddenNode], id: u64) -> Option<usize> {
    if id <= OUTPUT {
        return Some(id as usize);
    }
    hidden
        .binary_search_by_key(&id, |n| n.id)
        .ok()
        .map(|k| FIRST_HIDDEN as usize + k)
}

/// Checks a genome whose hidden nodes are sorted by id and links by innovation number, and returns
/// the hidden nodes (as positions in `hidden`) in a topological order: every node after all that feed it.
pub fn check(hidden: &[HiddenNode], links: &[Link]) -> Result<Vec<usize>, CppnError> {
    if hidden.len() > MAX_HIDDEN {
        return Err(CppnError::TooLarge {
            what: "hidden nodes",
            count: hidden.len(),
            max: MAX_HIDDEN,
        });
    }
    if links.len() > MAX_LINKS {
        return Err(CppnError::TooLarge {
            what: "links",
            count: links.len(),
            max: MAX_LINKS,
        });
    }
    for (k, n) in hidden.iter().enumerate() {
        if n.id < FIRST_HIDDEN {
            return Err(CppnError::ReservedNode { id: n.id });
        }
        if k > 0 && hidden[k - 1].id == n.id {
            return Err(CppnError::DuplicateNode { id: n.id });
        }
    }
    let mut pairs: Vec<(usize, usize)> = Vec::with_capacity(links.len());
    for (k, l) in links.iter().enumerate() {
        if k > 0 && links[k - 1].innovation == l.innovation {
            return Err(CppnError::DuplicateInnovation {
                innovation: l.innovation,
            });
        }
        if !(l.weight.is_finite() && l.weight.abs() <= MAX_WEIGHT) {
            return Err(CppnError::BadWeight {
                innovation: l.innovation,
                weight: l.weight,
                max: MAX_WEIGHT,
            });
        }
        let dangling = |missing| CppnError::DanglingLink {
            innovation: l.innovation,
            from: l.from,
            to: l.to,
            missing,
        };
        if l.from == OUTPUT {
            return Err(CppnError::LinkFromOutput {
                innovation: l.innovation,
                from: l.from,
            });
        }
        let from = index_of(hidden, l.from).ok_or_else(|| dangling(l.from))?;
        if is_source_only(l.to) {
            return Err(CppnError::LinkIntoInput {
                innovation: l.innovation,
                to: l.to,
            });
        }
        let to = index_of(hidden, l.to).ok_or_else(|| dangling(l.to))?;
        pairs.push((from, to));
    }
    let mut sorted = pairs.clone();
    sorted.sort_unstable();
    if let Some(w) = sorted.windows(2).find(|w| w[0] == w[1]) {
        let id = |i: usize| {
            if i < FIRST_HIDDEN as usize {
                i as u64
            } else {
                hidden[i - FIRST_HIDDEN as usize].id
            }
        };
        return Err(CppnError::DuplicateLink {
            from: id(w[0].0),
            to: id(w[0].1),
        });
    }
    topological_order(hidden, &pairs)
}

/// Kahn's algorithm over the hidden nodes (inputs and bias are ready from the start, the output comes
/// last by construction since no link leaves it); on a cycle, the nodes of one cycle.
fn topological_order(
    hidden: &[HiddenNode],
    pairs: &[(usize, usize)],
) -> Result<Vec<usize>, CppnError> {
    let first = FIRST_HIDDEN as usize;
    let n = hidden.len();
    let inner: Vec<(usize, usize)> = pairs
        .iter()
        .filter(|(f, t)| *f >= first && *t >= first)
        .map(|(f, t)| (f - first, t - first))
        .collect();
    let mut waiting = vec![0usize; n];
    let mut successors: Vec<Vec<usize>> = vec![Vec::new(); n];
    for &(f, t) in &inner {
        waiting[t] += 1;
        successors[f].push(t);
    }
    let mut ready: Vec<usize> = (0..n).rev().filter(|&k| waiting[k] == 0).collect();
    let mut order = Vec::with_capacity(n);
    while let Some(k) = ready.pop() {
        order.push(k);
        for &next in &successors[k] {
            waiting[next] -= 1;
            if waiting[next] == 0 {
                ready.push(next);
            }
        }
    }
    if order.len() == n {
        return Ok(order);
    }
    // Every node left waits on another node left, so walking back along such links must loop.
    let predecessor = |k: usize| {
        inner
            .iter()
            .filter(|(f, t)| *t == k && waiting[*f] > 0)
            .map(|(f, _)| *f)
            .min()
    };
    let mut walk: Vec<usize> = Vec::new();
    let mut at = (0..n).find(|&k| waiting[k] > 0);
    while let Some(k) = at {
        if let Some(p) = walk.iter().position(|w| *w == k) {
            let mut nodes: Vec<u64> = walk
                .split_off(p)
                .into_iter()
                .map(|k| hidden[k].id)
                .collect();
            nodes.reverse();
            // Start the cycle at its smallest node, so that the same cycle is always named alike.
            if let Some(k) = (0..nodes.len()).min_by_key(|&k| nodes[k]) {
                nodes.rotate_left(k);
            }
            return Err(CppnError::Cycle { nodes });
        }
        walk.push(k);
        at = predecessor(k);
    }
    // Unreachable for a real cycle; report what is left rather than panic.
    Err(CppnError::Cycle {
        nodes: (0..n)
            .filter(|&k| waiting[k] > 0)
            .map(|k| hidden[k].id)
            .collect(),
    })
}

/// One node's computation: the activation of the weighted sum of `terms`.
#[derive(Debug, Clone)]
struct Step {
    activation: Activation,
    terms: std::ops::Range<usize>,
}

/// A compiled CPPN: evaluates the whole network in topological order for each query.
///
/// Value slots: 0-7 the inputs, 8 the bias, then the hidden nodes in topological order, the output last.
#[derive(Debug, Clone)]
pub struct Cppn {
    steps: Vec<Step>,
    /// (source slot, weight) of every link, grouped by target in step order, each group in innovation order.
    terms: Vec<(usize, f64)>,
}

impl Cppn {
    /// Compiles a checked genome; `order` is what [`check`] returned for it.
    pub(crate) fn compile(hidden: &[HiddenNode], links: &[Link], order: &[usize]) -> Cppn {
        let first = FIRST_HIDDEN as usize;
        let n = hidden.len();
        // Dense index (see `index_of`) -> value slot.
        let mut slot: Vec<usize> = (0..first + n).collect();
        for (p, &k) in order.iter().enumerate() {
            slot[first + k] = BIAS as usize + 1 + p;
        }
        slot[OUTPUT as usize] = BIAS as usize + 1 + n;
        // Links stay in innovation order within each target: the summation order is part of the result.
        let mut by_target: Vec<Vec<(usize, f64)>> = vec![Vec::new(); first + n];
        for l in links {
            if let (Some(f), Some(t)) = (index_of(hidden, l.from), index_of(hidden, l.to)) {
                by_target[t].push((slot[f], l.weight));
            }
        }
        let mut steps = Vec::with_capacity(n + 1);
        let mut terms = Vec::with_capacity(links.len());
        let targets = order
            .iter()
            .map(|&k| (first + k, hidden[k].activation))
            .chain(std::iter::once((OUTPUT as usize, Activation::Tanh)));
        for (t, activation) in targets {
            let start = terms.len();
            terms.extend_from_slice(&by_target[t]);
            steps.push(Step {
                activation,
                terms: start..terms.len(),
            });
        }
        Cppn { steps, terms }
    }

    /// Number of value slots a query needs.
    pub fn slots(&self) -> usize {
        INPUTS + 1 + self.steps.len()
    }

    /// The output for `input` (x1, y1, z1, w1, x2, y2, z2, w2), in [-1, 1]; `scratch` is reused
    /// between queries to avoid allocating.
    pub fn query_with(&self, input: [f64; INPUTS], scratch: &mut Vec<f64>) -> f64 {
        scratch.clear();
        scratch.extend_from_slice(&input);
        scratch.push(1.0);
        for step in &self.steps {
            let sum: f64 = self.terms[step.terms.clone()]
                .iter()
                .map(|&(s, w)| scratch[s] * w)
                .sum();
            scratch.push(step.activation.apply(sum));
        }
        // The output step is last; a NaN input is the only way to a non-finite value.
        scratch.last().copied().unwrap_or(0.0)
    }

    /// The output for `input`; see [`Cppn::query_with`].
    pub fn query(&self, input: [f64; INPUTS]) -> f64 {
        self.query_with(input, &mut Vec::with_capacity(self.slots()))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn link(innovation: u64, from: u64, to: u64, weight: f64) -> Link {
        Link {
            innovation,
            from,
            to,
            weight,
        }
    }

    fn node(id: u64, activation: Activation) -> HiddenNode {
        HiddenNode { id, activation }
    }

    #[test]
    fn a_small_network_computes_by_hand() {
        // out = tanh(0.5 * x1 + 2 * sin(w2 - bias) + 0.25 * linear(sin(w2 - bias)))
        let hidden = [node(10, Activation::Sine), node(11, Activation::Linear)];
        let links = [
            link(0, 0, OUTPUT, 0.5),
            link(7, 7, 10, 1.0),
            link(8, BIAS, 10, -1.0),
            link(20, 10, OUTPUT, 2.0),
            link(21, 10, 11, 1.0),
            link(22, 11, OUTPUT, 0.25),
        ];
        let order = check(&hidden, &links).unwrap();
        assert_eq!(order, vec![0, 1]);
        let net = Cppn::compile(&hidden, &links, &order);
        let input = [0.3, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 2.5];
        let h = (2.5f64 - 1.0).sin();
        let expected = (0.5 * 0.3 + 2.0 * h + 0.25 * h).tanh();
        assert_eq!(net.query(input), expected);
    }

    #[test]
    fn cycles_are_named() {
        let hidden = [
            node(10, Activation::Tanh),
            node(11, Activation::Tanh),
            node(12, Activation::Tanh),
        ];
        let links = [
            link(0, 0, 10, 1.0),
            link(1, 10, 11, 1.0),
            link(2, 11, 12, 1.0),
            link(3, 12, 11, 1.0),
            link(4, 12, OUTPUT, 1.0),
        ];
        let err = check(&hidden, &links).unwrap_err();
        assert_eq!(
            err,
            CppnError::Cycle {
                nodes: vec![11, 12]
            }
        );
        assert_eq!(
            err.to_string(),
            "links form a cycle through nodes 11 -> 12 -> 11"
        );
        let self_loop = [link(0, 10, 10, 1.0)];
        assert_eq!(
            check(&hidden[..1], &self_loop),
            Err(CppnError::Cycle { nodes: vec![10] })
        );
    }

    #[test]
    fn bad_links_are_typed_errors() {
        let hidden = [node(10, Activation::Tanh)];
        assert!(matches!(
            check(&hidden, &[link(5, 3, 12, 1.0)]),
            Err(CppnError::DanglingLink { missing: 12, .. })
        ));
        assert!(matches!(
            check(&hidden, &[link(5, 13, 10, 1.0)]),
            Err(CppnError::DanglingLink { missing: 13, .. })
        ));
        assert!(matches!(
            check(&hidden, &[link(5, 10, 2, 1.0)]),
            Err(CppnError::LinkIntoInput { to: 2, .. })
        ));
        assert!(matches!(
            check(&hidden, &[link(5, OUTPUT, 10, 1.0)]),
            Err(CppnError::LinkFromOutput { .. })
        ));
        assert!(matches!(
            check(&hidden, &[link(5, 0, 10, 1.0), link(5, 1, 10, 1.0)]),
            Err(CppnError::DuplicateInnovation { innovation: 5 })
        ));
        assert!(matches!(
            check(&hidden, &[link(5, 0, 10, 1.0), link(6, 0, 10, 1.0)]),
            Err(CppnError::DuplicateLink { from: 0, to: 10 })
        ));
        assert!(matches!(
            check(&hidden, &[link(5, 0, 10, f64::NAN)]),
            Err(CppnError::BadWeight { .. })
        ));
        assert!(matches!(
            check(&hidden, &[link(5, 0, 10, 8.5)]),
            Err(CppnError::BadWeight { .. })
        ));
        assert!(matches!(
            check(&[node(9, Activation::Tanh)], &[]),
            Err(CppnError::ReservedNode { id: 9 })
        ));
        assert!(matches!(
            check(
                &[node(10, Activation::Tanh), node(10, Activation::Sine)],
                &[]
            ),
            Err(CppnError::DuplicateNode { id: 10 })
        ));
    }
}
