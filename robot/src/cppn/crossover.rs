//! NEAT crossover without speciation: genes aligned by innovation number.

use super::CppnGenome;
use super::genes::Link;
use crate::shares::Shares;
use crate::tree::choose::chance;
use rand::Rng;
use std::collections::BTreeMap;

/// Fitness for choosing the fitter parent: `None` for a failed evaluation, which loses to any number.
pub type Fitness = Option<f64>;

/// Whether `b` is strictly fitter than `a` (a NaN counts as a failed evaluation).
pub fn fitter(a: Fitness, b: Fitness) -> bool {
    let clean = |f: Fitness| f.filter(|x| !x.is_nan());
    match (clean(a), clean(b)) {
        (Some(a), Some(b)) => b > a,
        (None, Some(_)) => true,
        _ => false,
    }
}

/// A child of `a` and `b`: the fitter parent's genes (its topology: disjoint and excess genes come from
/// it), with the weight of every link the other parent has too (same innovation number and endpoints)
/// set to the mean of both, and the activation of every hidden node both have drawn from either parent
/// with a fair coin (one draw per shared node, in id order). Ties go to `a`, the first parent.
///
/// The child's topology is the fitter parent's, so it is acyclic with no dangling link. Returned with `a`'s
/// share of the child's genes (links and hidden nodes): a link both have counts half to each, a hidden node
/// both have counts to the parent whose activation it took, every other gene to the fitter parent.
pub fn crossover(
    a: &CppnGenome,
    fa: Fitness,
    b: &CppnGenome,
    fb: Fitness,
    rng: &mut impl Rng,
) -> (CppnGenome, f64) {
    let a_is_best = !fitter(fa, fb);
    let (best, other) = if a_is_best { (a, b) } else { (b, a) };
    // Genes (in halves) the fitter parent gave.
    let mut from_best = 0usize;
    let others: BTreeMap<u64, &Link> = other.links().iter().map(|l| (l.innovation, l)).collect();
    let links: Vec<Link> = best
        .links()
        .iter()
        .map(|l| match others.get(&l.innovation) {
            Some(o) if o.from == l.from && o.to == l.to => {
                from_best += 1;
                Link {
                    weight: (l.weight + o.weight) / 2.0,
                    ..*l
                }
            }
            _ => {
                from_best += 2;
                *l
            }
        })
        .collect();
    let other_nodes: BTreeMap<u64, _> = other.hidden().iter().map(|n| (n.id, n)).collect();
    let mut hidden = best.hidden().to_vec();
    for n in &mut hidden {
        match other_nodes.get(&n.id) {
            Some(o) if chance(rng, 0.5) => n.activation = o.activation,
            _ => from_best += 2,
        }
    }
    let genes = 2 * (links.len() + hidden.len());
    let best_share = Shares::fraction(from_best as f64, genes as f64);
    let a_share = if a_is_best {
        best_share
    } else {
        1.0 - best_share
    };
    // Same topology as a valid parent, weights within the parents' bounds: always valid.
    let child = CppnGenome::new(hidden, links).unwrap_or_else(|_| best.clone());
    (child, a_share)
}
