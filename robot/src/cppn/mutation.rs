//! CPPN mutation: exactly one operator per child, chosen by roulette over the operators' weights.

use super::genes::{Activation, BIAS, HiddenNode, Link, OUTPUT, is_source_only};
use super::innovation::InnovationRegistry;
use super::{
    CppnGenome, CppnParams, MULTINEAT_MAX_POWER, MULTINEAT_REPLACEMENT_POWER,
    MULTINEAT_REPLACEMENT_RATE, MULTINEAT_SEVERE_PROB, WeightPerturbation,
};
use crate::rng::standard_normal;
use crate::tree::choose::weighted;
use rand::{Rng, RngExt};
use std::collections::{BTreeMap, BTreeSet};

/// The operators, in roulette order.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum CppnMutation {
    /// Split a link with a new hidden node.
    AddNode,
    /// Link two unlinked nodes, keeping the network acyclic.
    AddLink,
    /// Remove a link.
    RemoveLink,
    /// Add Gaussian noise to every weight.
    PerturbWeights,
    /// Give a hidden node another activation.
    ChangeActivation,
}

impl CppnMutation {
    /// Every operator, in roulette order.
    pub const ALL: [CppnMutation; 5] = [
        CppnMutation::AddNode,
        CppnMutation::AddLink,
        CppnMutation::RemoveLink,
        CppnMutation::PerturbWeights,
        CppnMutation::ChangeActivation,
    ];
}

/// A mutated copy of `genome` and the operator drawn; `applied` is false when the operator had nothing
/// to work on (no link to split or remove, no pair left to link, no hidden node) and the child is a copy.
pub fn mutate(
    genome: &CppnGenome,
    params: &CppnParams,
    registry: &mut InnovationRegistry,
    rng: &mut impl Rng,
) -> (CppnGenome, Option<CppnMutation>, bool) {
    let weights = [
        params.p_add_node,
        params.p_add_link,
        params.p_remove_link,
        params.p_perturb_weights,
        params.p_change_activation,
    ];
    let Some(op) = weighted(rng, &weights).map(|i| CppnMutation::ALL[i]) else {
        return (genome.clone(), None, false);
    };
    let mut hidden = genome.hidden().to_vec();
    let mut links = genome.links().to_vec();
    let applied = match op {
        CppnMutation::AddNode => add_node(&mut hidden, &mut links, registry, rng),
        CppnMutation::AddLink => add_link(&hidden, &mut links, params, registry, rng),
        CppnMutation::RemoveLink => {
            if links.is_empty() {
                false
            } else {
                links.remove(rng.random_range(0..links.len()));
                true
            }
        }
        CppnMutation::PerturbWeights => perturb_weights(&mut links, params, rng),
        CppnMutation::ChangeActivation => {
            if hidden.is_empty() {
                false
            } else {
                let k = rng.random_range(0..hidden.len());
                let others: Vec<Activation> = Activation::ALL
                    .into_iter()
                    .filter(|a| *a != hidden[k].activation)
                    .collect();
                hidden[k].activation = others[rng.random_range(0..others.len())];
                true
            }
        }
    };
    if !applied {
        return (genome.clone(), Some(op), false);
    }
    // Every operator keeps the genome valid; should one not, the child is a copy of its parent.
    match CppnGenome::new(hidden, links) {
        Ok(child) => (child, Some(op), true),
        Err(_) => (genome.clone(), Some(op), false),
    }
}

/// The perturb-weights operator, as `params.weight_perturbation` has it; false when nothing could change.
fn perturb_weights(links: &mut [Link], params: &CppnParams, rng: &mut impl Rng) -> bool {
    let bound = params.max_weight.clamp(0.0, super::genes::MAX_WEIGHT);
    match params.weight_perturbation {
        WeightPerturbation::Gaussian => {
            for l in links.iter_mut() {
                let w = l.weight + params.weight_sigma * standard_normal(rng);
                // A NaN from a broken sigma keeps the old weight.
                if w.is_finite() {
                    l.weight = w.clamp(-bound, bound);
                }
            }
        }
        WeightPerturbation::MultiNeat => {
            // The severe branch of that MultiNEAT computes new weights but never stores them.
            if rng.random::<f64>() < MULTINEAT_SEVERE_PROB {
                return false;
            }
            for l in links.iter_mut() {
                let w = if rng.random::<f64>() < MULTINEAT_REPLACEMENT_RATE {
                    rng.random_range(-MULTINEAT_REPLACEMENT_POWER..=MULTINEAT_REPLACEMENT_POWER)
                } else {
                    l.weight + rng.random_range(-MULTINEAT_MAX_POWER..=MULTINEAT_MAX_POWER)
                };
                l.weight = w.clamp(-bound, bound);
            }
        }
    }
    !links.is_empty()
}

/// Splits a uniform link a -> b with weight w into a -> n (weight 1) and n -> b (weight w), n a new
/// hidden node with a uniform activation; the split link is removed.
fn add_node(
    hidden: &mut Vec<HiddenNode>,
    links: &mut Vec<Link>,
    registry: &mut InnovationRegistry,
    rng: &mut impl Rng,
) -> bool {
    if links.is_empty() {
        return false;
    }
    let k = rng.random_range(0..links.len());
    let activation = Activation::ALL[rng.random_range(0..Activation::ALL.len())];
    let old = links[k];
    let split = registry.split(old.innovation);
    // A genome holding one of these numbers already (possible only for a genome from elsewhere) keeps
    // its shape rather than get two genes with one number.
    if hidden.iter().any(|n| n.id == split.node)
        || links
            .iter()
            .any(|l| l.innovation == split.into || l.innovation == split.out)
    {
        return false;
    }
    links.remove(k);
    hidden.push(HiddenNode {
        id: split.node,
        activation,
    });
    links.push(Link {
        innovation: split.into,
        from: old.from,
        to: split.node,
        weight: 1.0,
    });
    links.push(Link {
        innovation: split.out,
        from: split.node,
        to: old.to,
        weight: old.weight,
    });
    true
}

/// Links a uniform pair (source: an input, the bias or a hidden node; target: a hidden node or the
/// output) that is not linked yet and whose link would close no cycle; weight U(-init, init).
fn add_link(
    hidden: &[HiddenNode],
    links: &mut Vec<Link>,
    params: &CppnParams,
    registry: &mut InnovationRegistry,
    rng: &mut impl Rng,
) -> bool {
    let linked: BTreeSet<(u64, u64)> = links.iter().map(|l| (l.from, l.to)).collect();
    let mut successors: BTreeMap<u64, Vec<u64>> = BTreeMap::new();
    for l in links.iter() {
        successors.entry(l.from).or_default().push(l.to);
    }
    let sources = (0..=BIAS).chain(hidden.iter().map(|n| n.id));
    let targets: Vec<u64> = hidden
        .iter()
        .map(|n| n.id)
        .chain(std::iter::once(OUTPUT))
        .collect();
    let mut candidates: Vec<(u64, u64)> = Vec::new();
    for from in sources {
        for &to in &targets {
            if from != to
                && !linked.contains(&(from, to))
                && (is_source_only(from) || !reaches(&successors, to, from))
            {
                candidates.push((from, to));
            }
        }
    }
    if candidates.is_empty() {
        return false;
    }
    let (from, to) = candidates[rng.random_range(0..candidates.len())];
    let init = params.initial_weight.clamp(0.0, super::genes::MAX_WEIGHT);
    let weight = if init > 0.0 {
        rng.random_range(-init..=init)
    } else {
        0.0
    };
    let innovation = registry.link(from, to);
    if links.iter().any(|l| l.innovation == innovation) {
        return false;
    }
    links.push(Link {
        innovation,
        from,
        to,
        weight,
    });
    true
}

/// Whether a path of links leads from `start` to `goal`.
fn reaches(successors: &BTreeMap<u64, Vec<u64>>, start: u64, goal: u64) -> bool {
    let mut seen = BTreeSet::from([start]);
    let mut stack = vec![start];
    while let Some(n) = stack.pop() {
        if n == goal {
            return true;
        }
        for &m in successors.get(&n).into_iter().flatten() {
            if seen.insert(m) {
                stack.push(m);
            }
        }
    }
    false
}
