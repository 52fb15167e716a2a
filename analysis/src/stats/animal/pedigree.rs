//! A pedigree: every animal with its two parents, checked, ordered parents first, with the inbreeding
//! coefficients and the inverse of the numerator relationship matrix A that the animal model needs.
//!
//! A is never formed: its inverse is sparse and follows directly from the pedigree by Henderson's rules, once
//! the inbreeding coefficients are known, and those come from Meuwissen & Luo (1992), which walks each
//! animal's ancestors through the factor A = L D L' instead of filling the dense A by the tabular method.

use serde::Serialize;
use std::collections::{BinaryHeap, HashMap};

/// One animal as read: its id, the ids of its parents (either of which may be unknown) and the sire's share
/// of it.
///
/// Which parent is the sire and which the dam does not matter to the Mendelian A; a parent given twice
/// (sire == dam) is selfing.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct PedigreeRecord {
    /// The animal.
    pub id: u64,
    /// One parent, if known.
    pub sire: Option<u64>,
    /// The other parent, if known.
    pub dam: Option<u64>,
    /// The sire's share of the animal's genes, in [0, 1]; the dam gave the rest. Only
    /// [`Inheritance::Mosaic`] reads it (Mendelian inheritance gives each parent half).
    pub sire_share: f64,
}

impl PedigreeRecord {
    /// An animal with both parents unknown: a base animal.
    pub fn base(id: u64) -> PedigreeRecord {
        PedigreeRecord {
            id,
            sire: None,
            dam: None,
            sire_share: 0.5,
        }
    }

    /// An animal with two known parents, each giving half.
    pub fn child(id: u64, sire: u64, dam: u64) -> PedigreeRecord {
        PedigreeRecord {
            id,
            sire: Some(sire),
            dam: Some(dam),
            sire_share: 0.5,
        }
    }

    /// The same animal with the sire giving `share` of it.
    pub fn with_sire_share(self, share: f64) -> PedigreeRecord {
        PedigreeRecord {
            sire_share: share,
            ..self
        }
    }
}

/// How a child's breeding value follows from its parents': what the relationship matrix A assumes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Serialize, clap::ValueEnum)]
#[serde(rename_all = "snake_case")]
pub enum Inheritance {
    /// Diploid Mendelian inheritance, the standard A: each parent gives half, a = ½ a_s + ½ a_d + m with
    /// Var(m) = (½ − ¼ (F_s + F_d)) σ²_A, and inbreeding raises A_ii to 1 + F.
    Mendelian,
    /// Each child a mosaic of its parents' genes in the shares crossover gave them (one copy of every gene,
    /// as these genotypes have): a = w a_s + (1 − w) a_d + m, with A_ii = 1 for every animal, so
    /// Var(m) = (1 − Var(w a_s + (1 − w) a_d)/σ²_A) σ²_A. With w = ½ and unrelated parents this is the
    /// Mendelian A; related parents leave less to sample instead of inbreeding the child.
    Mosaic,
}

impl Inheritance {
    /// Its name in tables and JSON.
    pub fn name(self) -> &'static str {
        match self {
            Inheritance::Mendelian => "mendelian",
            Inheritance::Mosaic => "mosaic",
        }
    }
}

/// The smallest Mendelian sampling variance a mosaic child gets, in units of σ²_A. A child that copies one
/// parent whole (a crossover that found no graft) is that parent's clone, which would make A singular; this
/// ties its breeding value to the parent's within 0.1 % of σ_A.
pub const CLONE_VARIANCE: f64 = 1e-6;

/// A pedigree that cannot be used: it names the animals at fault.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PedigreeError {
    /// The same id on two records.
    #[error("animal {id} appears twice in the pedigree")]
    DuplicateId {
        /// The repeated id.
        id: u64,
    },
    /// A parent that has no record of its own and was not declared a base animal.
    #[error(
        "animal {child} has parent {parent}, which is not in the pedigree (a record with unknown parents would make it a base animal)"
    )]
    UnknownParent {
        /// The child naming it.
        child: u64,
        /// The missing parent.
        parent: u64,
    },
    /// A share outside [0, 1].
    #[error("animal {id} has a sire's share of {share}; a share must be in [0, 1]")]
    BadShare {
        /// The animal.
        id: u64,
        /// Its share.
        share: f64,
    },
    /// An animal that is its own ancestor (directly or through others).
    #[error("the pedigree has a cycle: animal {id} is its own ancestor")]
    Cycle {
        /// An animal on the cycle.
        id: u64,
    },
}

/// What to do with a parent id that has no record.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum UnknownParents {
    /// Refuse the pedigree ([`PedigreeError::UnknownParent`]): in a complete pedigree a missing parent is a
    /// mistake.
    Refuse,
    /// Add each such parent once, as a base animal without a record, so that its offspring stay related
    /// through it (setting the parent to unknown instead would make half-sibs unrelated).
    AsBase,
}

/// A checked pedigree with animals ordered so that parents precede their children.
#[derive(Debug, Clone)]
pub struct Pedigree {
    /// Ids in order.
    ids: Vec<u64>,
    /// Parents of each animal by position in the order (parents always have a smaller position).
    parents: Vec<[Option<u32>; 2]>,
    /// Position of each id.
    position: HashMap<u64, usize>,
    /// Each parent slot's share of the animal (½ each under Mendelian inheritance).
    weights: Vec<[f64; 2]>,
    /// What A assumes.
    inheritance: Inheritance,
    /// Inbreeding coefficient F of each animal.
    inbreeding: Vec<f64>,
    /// Mendelian sampling variance of each animal in units of σ²_A: the D of A = L D L'.
    mendelian: Vec<f64>,
    /// Parents that had no record and were added as base animals.
    added: usize,
}

impl Pedigree {
    /// A pedigree in which every parent has a record of its own; any other parent is an error.
    pub fn new(records: &[PedigreeRecord]) -> Result<Pedigree, PedigreeError> {
        Pedigree::build(records, UnknownParents::Refuse)
    }

    /// A pedigree in which a parent without a record becomes a base animal.
    pub fn with_unknown_parents_as_base(
        records: &[PedigreeRecord],
    ) -> Result<Pedigree, PedigreeError> {
        Pedigree::build(records, UnknownParents::AsBase)
    }

    /// Checks the records (duplicates, unknown parents, cycles), orders them and computes F and D for
    /// Mendelian inheritance.
    pub fn build(
        records: &[PedigreeRecord],
        unknown: UnknownParents,
    ) -> Result<Pedigree, PedigreeError> {
        Pedigree::build_with(records, unknown, Inheritance::Mendelian)
    }

    /// [`Pedigree::build`] for the given inheritance.
    pub fn build_with(
        records: &[PedigreeRecord],
        unknown: UnknownParents,
        inheritance: Inheritance,
    ) -> Result<Pedigree, PedigreeError> {
        let mut index: HashMap<u64, usize> = HashMap::with_capacity(records.len());
        let mut ids: Vec<u64> = Vec::with_capacity(records.len());
        for r in records {
            if index.insert(r.id, ids.len()).is_some() {
                return Err(PedigreeError::DuplicateId { id: r.id });
            }
            ids.push(r.id);
        }
        let mut added = 0;
        let mut parents: Vec<[Option<usize>; 2]> = Vec::with_capacity(records.len());
        let mut weights: Vec<[f64; 2]> = Vec::with_capacity(records.len());
        for r in records {
            if !(0.0..=1.0).contains(&r.sire_share) {
                return Err(PedigreeError::BadShare {
                    id: r.id,
                    share: r.sire_share,
                });
            }
            weights.push(match inheritance {
                Inheritance::Mendelian => [0.5, 0.5],
                Inheritance::Mosaic => [r.sire_share, 1.0 - r.sire_share],
            });
            let mut pair = [None, None];
            for (slot, parent) in pair.iter_mut().zip([r.sire, r.dam]) {
                let Some(p) = parent else { continue };
                let k = match index.get(&p) {
                    Some(&k) => k,
                    None if unknown == UnknownParents::AsBase => {
                        index.insert(p, ids.len());
                        ids.push(p);
                        added += 1;
                        ids.len() - 1
                    }
                    None => {
                        return Err(PedigreeError::UnknownParent {
                            child: r.id,
                            parent: p,
                        });
                    }
                };
                *slot = Some(k);
            }
            parents.push(pair);
        }
        parents.resize(ids.len(), [None, None]);
        weights.resize(ids.len(), [0.5, 0.5]);

        let depth = depths(&parents).map_err(|k| PedigreeError::Cycle { id: ids[k] })?;
        // Parents have a smaller depth than their children; among equals the input order is kept, so the
        // order (and every figure computed from it) is reproducible.
        let mut order: Vec<usize> = (0..ids.len()).collect();
        order.sort_by_key(|&k| depth[k]);
        let mut new_position = vec![0usize; ids.len()];
        for (new, &old) in order.iter().enumerate() {
            new_position[old] = new;
        }
        let sorted_ids: Vec<u64> = order.iter().map(|&k| ids[k]).collect();
        let sorted_parents: Vec<[Option<u32>; 2]> = order
            .iter()
            .map(|&k| parents[k].map(|p| p.map(|p| new_position[p] as u32)))
            .collect();
        let position = sorted_ids
            .iter()
            .enumerate()
            .map(|(k, &id)| (id, k))
            .collect();
        let sorted_weights: Vec<[f64; 2]> = order.iter().map(|&k| weights[k]).collect();
        let (inbreeding, mendelian) = meuwissen_luo(&sorted_parents, &sorted_weights, inheritance);
        Ok(Pedigree {
            ids: sorted_ids,
            parents: sorted_parents,
            weights: sorted_weights,
            inheritance,
            position,
            inbreeding,
            mendelian,
            added,
        })
    }

    /// Number of animals (with the parents added as base animals).
    pub fn len(&self) -> usize {
        self.ids.len()
    }

    /// Whether there are no animals.
    pub fn is_empty(&self) -> bool {
        self.ids.is_empty()
    }

    /// Ids in order: parents before children.
    pub fn ids(&self) -> &[u64] {
        &self.ids
    }

    /// Position of an animal in the order.
    pub fn position(&self, id: u64) -> Option<usize> {
        self.position.get(&id).copied()
    }

    /// Positions of the known parents of the animal at `k` (a selfed animal has the same parent twice).
    pub fn parents(&self, k: usize) -> [Option<usize>; 2] {
        self.parents[k].map(|p| p.map(|p| p as usize))
    }

    /// What A assumes.
    pub fn inheritance(&self) -> Inheritance {
        self.inheritance
    }

    /// Inbreeding coefficients F in the order of [`Pedigree::ids`] (0 under mosaic inheritance, where
    /// A_ii = 1).
    pub fn inbreeding(&self) -> &[f64] {
        &self.inbreeding
    }

    /// Animals with neither parent known (including parents added by [`UnknownParents::AsBase`]).
    pub fn base_animals(&self) -> usize {
        self.parents
            .iter()
            .filter(|p| p.iter().all(Option::is_none))
            .count()
    }

    /// Parents that had no record and were added as base animals.
    pub fn added_base_animals(&self) -> usize {
        self.added
    }

    /// The Mendelian sampling variance of each animal in units of σ²_A (the diagonal D of A = L D L'):
    /// Mendelian, 1/2 − (F_s + F_d)/4 with both parents known, 3/4 − F_p/4 with one, 1 with none; mosaic,
    /// 1 − Var(w_s a_s + w_d a_d)/σ²_A, at least [`CLONE_VARIANCE`].
    pub fn mendelian_variances(&self) -> &[f64] {
        &self.mendelian
    }

    /// log |A| = Σ log D_i, since A = L D L' with L unit lower triangular (the REML likelihood needs it).
    pub fn log_det_a(&self) -> f64 {
        self.mendelian.iter().map(|d| d.ln()).sum()
    }

    /// The lower triangle (row ≥ column, positions in the order) of A⁻¹ by Henderson's rules with
    /// inbreeding, entries summed: A⁻¹ = Σ_i d_i k_i k_i' with d_i = 1/D_i and k_i = e_i − w_s e_s − w_d e_d
    /// over the known parents (w = ½ under Mendelian inheritance). A selfed animal (s = d) has
    /// k_i = e_i − (w_s + w_d) e_s: its two parts are merged before the outer product, so all their
    /// contributions to (s, s) land there.
    pub fn a_inverse(&self) -> Vec<(usize, usize, f64)> {
        let mut entries: HashMap<(usize, usize), f64> = HashMap::with_capacity(4 * self.len());
        for k in 0..self.len() {
            let d = 1.0 / self.mendelian[k];
            let mut coefficients: Vec<(usize, f64)> = vec![(k, 1.0)];
            for (p, w) in self.parents(k).into_iter().zip(self.weights[k]) {
                let Some(p) = p else { continue };
                match coefficients.iter_mut().find(|(q, _)| *q == p) {
                    Some((_, c)) => *c -= w,
                    None => coefficients.push((p, -w)),
                }
            }
            for &(a, ca) in &coefficients {
                for &(b, cb) in &coefficients {
                    if a >= b {
                        *entries.entry((a, b)).or_insert(0.0) += d * ca * cb;
                    }
                }
            }
        }
        let mut out: Vec<(usize, usize, f64)> =
            entries.into_iter().map(|((r, c), v)| (r, c, v)).collect();
        out.sort_by_key(|&(r, c, _)| (c, r));
        out
    }

    /// Whether any two animals among those marked `recorded` are related (share an ancestor, or one descends
    /// from the other): without such a pair the records carry no information that separates σ²_A from σ²_E.
    ///
    /// Each animal carries up to two distinct recorded animals among itself and its descendants, merged from
    /// the children upwards; an animal that collects two is a common ancestor (or one of the pair).
    pub fn any_related(&self, recorded: &[bool]) -> bool {
        debug_assert_eq!(recorded.len(), self.len());
        let mut below: Vec<[Option<u32>; 2]> = vec![[None, None]; self.len()];
        let add = |set: &mut [Option<u32>; 2], x: u32| -> bool {
            match *set {
                [None, _] => set[0] = Some(x),
                [Some(a), None] if a != x => set[1] = Some(x),
                _ => {}
            }
            set[1].is_some()
        };
        for k in (0..self.len()).rev() {
            if recorded[k] && add(&mut below[k], k as u32) {
                return true;
            }
            let set = below[k];
            for p in self.parents(k).into_iter().flatten() {
                for x in set.into_iter().flatten() {
                    if add(&mut below[p], x) {
                        return true;
                    }
                }
            }
        }
        false
    }
}

/// The depth of each animal (0 without known parents, else one more than its deepest parent), or the position
/// of an animal on a cycle. Iterative, so a long chain cannot overflow the stack.
fn depths(parents: &[[Option<usize>; 2]]) -> Result<Vec<u32>, usize> {
    const UNSEEN: u8 = 0;
    const OPEN: u8 = 1;
    const DONE: u8 = 2;
    let mut state = vec![UNSEEN; parents.len()];
    let mut depth = vec![0u32; parents.len()];
    let mut stack: Vec<usize> = Vec::new();
    for root in 0..parents.len() {
        if state[root] != UNSEEN {
            continue;
        }
        stack.push(root);
        while let Some(&k) = stack.last() {
            match state[k] {
                UNSEEN => state[k] = OPEN,
                // Pushed twice (by two children, or twice by a selfed one) and finished by then.
                DONE => {
                    stack.pop();
                    continue;
                }
                _ => {}
            }
            let mut pending = false;
            for p in parents[k].into_iter().flatten() {
                match state[p] {
                    UNSEEN => {
                        stack.push(p);
                        pending = true;
                    }
                    // The open animals are the path being walked, each a parent of the one before it: an
                    // open parent of k is a descendant of k.
                    OPEN => return Err(p),
                    _ => {}
                }
            }
            if pending {
                continue;
            }
            depth[k] = parents[k]
                .into_iter()
                .flatten()
                .map(|p| depth[p] + 1)
                .max()
                .unwrap_or(0);
            state[k] = DONE;
            stack.pop();
        }
    }
    Ok(depth)
}

/// Inbreeding and Mendelian sampling variances by Meuwissen & Luo (1992): A_ii = D_i + q_i, where
/// q_i = Var(w_s a_s + w_d a_d)/σ²_A is the part of the animal's variance its parents explain, and
/// q_i = Σ_j L_ij² D_j over its ancestors j, with L_ij (row i of A = L D L') found by walking the ancestors
/// from the youngest: each parent starts with its weight, and each ancestor passes its weight times its entry
/// on to its own parents. Since parents precede children, popping the largest position first means every
/// path into j has been added before j is used. Full sibs have the same q, so it is computed once per pair
/// of parents (and weights).
///
/// Mendelian: D_i from the parents' F, then F_i = D_i + q_i − 1. Mosaic: A_ii = 1, so D_i = 1 − q_i.
fn meuwissen_luo(
    parents: &[[Option<u32>; 2]],
    weights: &[[f64; 2]],
    inheritance: Inheritance,
) -> (Vec<f64>, Vec<f64>) {
    let n = parents.len();
    let mut inbreeding = vec![0.0; n];
    let mut mendelian = vec![1.0; n];
    let mut l = vec![0.0f64; n];
    let mut heap: BinaryHeap<u32> = BinaryHeap::new();
    let mut by_parents: HashMap<[u64; 4], f64> = HashMap::new();
    for i in 0..n {
        let [s, d] = parents[i];
        let [ws, wd] = weights[i];
        // Under Mendelian inheritance an animal with a parent unknown shares no ancestor through it: F = 0,
        // and q is not needed.
        let needs_q = match inheritance {
            Inheritance::Mendelian => s.is_some() && d.is_some(),
            Inheritance::Mosaic => s.is_some() || d.is_some(),
        };
        let q = if needs_q {
            let key = [
                s.map_or(u64::MAX, u64::from),
                d.map_or(u64::MAX, u64::from),
                ws.to_bits(),
                wd.to_bits(),
            ];
            *by_parents.entry(key).or_insert_with(|| {
                explained_variance(
                    [(s, ws), (d, wd)],
                    parents,
                    weights,
                    &mendelian,
                    &mut l,
                    &mut heap,
                )
            })
        } else {
            0.0
        };
        match inheritance {
            Inheritance::Mendelian => {
                mendelian[i] = match (s, d) {
                    (Some(s), Some(d)) => {
                        0.5 - 0.25 * (inbreeding[s as usize] + inbreeding[d as usize])
                    }
                    (Some(p), None) | (None, Some(p)) => 0.75 - 0.25 * inbreeding[p as usize],
                    (None, None) => 1.0,
                };
                if needs_q {
                    let f = mendelian[i] + q - 1.0;
                    // Rounding can leave -1e-16 where F is 0.
                    inbreeding[i] = if f.abs() < 1e-12 { 0.0 } else { f };
                }
            }
            Inheritance::Mosaic => mendelian[i] = (1.0 - q).max(CLONE_VARIANCE),
        }
    }
    (inbreeding, mendelian)
}

/// Var(Σ w_p a_p)/σ²_A over the known parents p: Σ_j L_j² D_j over their ancestors (themselves included),
/// with `l` all zero on entry and left so.
fn explained_variance(
    start: [(Option<u32>, f64); 2],
    parents: &[[Option<u32>; 2]],
    weights: &[[f64; 2]],
    mendelian: &[f64],
    l: &mut [f64],
    heap: &mut BinaryHeap<u32>,
) -> f64 {
    // A zero weight passes nothing on; skipping it keeps every entry in the heap non-zero, so an ancestor is
    // pushed once, when its entry leaves zero, and cannot be pushed again after it is popped: only its
    // descendants, popped before it, add to it.
    let add = |p: u32, x: f64, l: &mut [f64], heap: &mut BinaryHeap<u32>| {
        if x == 0.0 {
            return;
        }
        if l[p as usize] == 0.0 {
            heap.push(p);
        }
        l[p as usize] += x;
    };
    for (p, w) in start {
        if let Some(p) = p {
            add(p, w, l, heap);
        }
    }
    let mut sum = 0.0;
    while let Some(j) = heap.pop() {
        let j = j as usize;
        let lj = l[j];
        l[j] = 0.0;
        sum += lj * lj * mendelian[j];
        for (p, w) in parents[j].into_iter().zip(weights[j]) {
            if let Some(p) = p {
                add(p, w * lj, l, heap);
            }
        }
    }
    sum
}

#[cfg(test)]
// Dense matrix algebra reads best with explicit indices.
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::*;

    /// The dense A by the tabular method (Emik & Terrill; Henderson 1976), from the pedigree's order:
    /// A_ii = 1 + ½ A_sd, A_ij = ½ (A_js + A_jd) for j before i. Independent of L D L' and of A⁻¹.
    fn tabular(p: &Pedigree) -> Vec<Vec<f64>> {
        let n = p.len();
        let mut a = vec![vec![0.0; n]; n];
        for i in 0..n {
            let [s, d] = p.parents(i);
            for j in 0..i {
                let v = 0.5 * (s.map_or(0.0, |s| a[j][s]) + d.map_or(0.0, |d| a[j][d]));
                a[i][j] = v;
                a[j][i] = v;
            }
            a[i][i] = 1.0
                + match (s, d) {
                    (Some(s), Some(d)) => 0.5 * a[s][d],
                    _ => 0.0,
                };
        }
        a
    }

    fn dense_inverse_from_henderson(p: &Pedigree) -> Vec<Vec<f64>> {
        let n = p.len();
        let mut m = vec![vec![0.0; n]; n];
        for (r, c, v) in p.a_inverse() {
            assert!(r >= c, "lower triangle only");
            m[r][c] += v;
            if r != c {
                m[c][r] += v;
            }
        }
        m
    }

    /// A small pedigree with everything Henderson's rules must get right: full-sib mating, selfing (twice in
    /// a line), a parent-offspring mating, an animal with one parent known, and records out of order.
    fn tricky() -> Vec<PedigreeRecord> {
        vec![
            PedigreeRecord::child(5, 3, 4), // full sibs mated
            PedigreeRecord::child(6, 5, 5), // selfed
            PedigreeRecord::child(7, 6, 6), // selfed again: F compounds
            PedigreeRecord::base(1),
            PedigreeRecord::base(2),
            PedigreeRecord::child(3, 1, 2),
            PedigreeRecord::child(4, 1, 2),
            PedigreeRecord::child(8, 7, 3), // an inbred parent with an ancestor of its own
            PedigreeRecord::child(9, 8, 1), // parent-offspring line
            PedigreeRecord {
                id: 10,
                sire: Some(9),
                dam: None,
                sire_share: 0.5,
            },
            PedigreeRecord::child(11, 10, 6),
        ]
    }

    #[test]
    fn henderson_with_meuwissen_luo_inverts_the_tabular_a_with_selfing_and_inbreeding() {
        let p = Pedigree::new(&tricky()).unwrap();
        let a = tabular(&p);
        let inverse = dense_inverse_from_henderson(&p);
        let n = p.len();
        for i in 0..n {
            assert!(
                (p.inbreeding()[i] - (a[i][i] - 1.0)).abs() < 1e-12,
                "F of {}: {} vs tabular {}",
                p.ids()[i],
                p.inbreeding()[i],
                a[i][i] - 1.0
            );
            for j in 0..n {
                let product: f64 = (0..n).map(|k| inverse[i][k] * a[k][j]).sum();
                let identity = if i == j { 1.0 } else { 0.0 };
                assert!(
                    (product - identity).abs() < 1e-10,
                    "(A⁻¹ A)[{i}][{j}] = {product}"
                );
            }
        }
        // Known values: 5 (full sibs) F = 1/4; 6 = selfed 5: F = ½(1 + 1/4) = 5/8; 7 = selfed 6: 13/16.
        let f = |id| p.inbreeding()[p.position(id).unwrap()];
        assert!((f(5) - 0.25).abs() < 1e-15);
        assert!((f(6) - 0.625).abs() < 1e-15);
        assert!((f(7) - 0.8125).abs() < 1e-15);
        assert_eq!(f(10), 0.0, "one parent unknown: not inbred");
        // log|A| from D against a dense determinant by elimination.
        assert!((p.log_det_a() - log_det(&a)).abs() < 1e-10);
        assert_eq!(p.base_animals(), 2);
    }

    /// The dense mosaic A by the tabular method: A_ij = w_s A_js + w_d A_jd for j before i, and A_ii = 1,
    /// or a clone's floor above what its parents explain, q_i + [`CLONE_VARIANCE`], when that is more.
    fn tabular_mosaic(p: &Pedigree) -> Vec<Vec<f64>> {
        let n = p.len();
        let mut a = vec![vec![0.0; n]; n];
        for i in 0..n {
            let [s, d] = p.parents(i);
            let [ws, wd] = p.weights[i];
            for j in 0..i {
                let v = ws * s.map_or(0.0, |s| a[j][s]) + wd * d.map_or(0.0, |d| a[j][d]);
                a[i][j] = v;
                a[j][i] = v;
            }
            let mut q = 0.0;
            for (x, wx) in [(s, ws), (d, wd)] {
                for (y, wy) in [(s, ws), (d, wd)] {
                    if let (Some(x), Some(y)) = (x, y) {
                        q += wx * wy * a[x][y];
                    }
                }
            }
            a[i][i] = f64::max(1.0, q + CLONE_VARIANCE);
        }
        a
    }

    #[test]
    fn mosaic_shares_give_the_inverse_of_the_tabular_mosaic_a() {
        // Unequal shares everywhere, a share of exactly 1 (a clone, floored) and the selfing of tricky().
        let shares = [0.9, 0.3, 0.7, 0.5, 0.5, 0.85, 0.6, 0.95, 0.2, 0.75, 1.0];
        let mut records: Vec<PedigreeRecord> = tricky()
            .into_iter()
            .zip(shares)
            .map(|(r, w)| r.with_sire_share(w))
            .collect();
        records.push(PedigreeRecord::child(12, 11, 4).with_sire_share(1.0));
        let p =
            Pedigree::build_with(&records, UnknownParents::Refuse, Inheritance::Mosaic).unwrap();
        assert_eq!(p.inheritance(), Inheritance::Mosaic);
        let a = tabular_mosaic(&p);
        let inverse = dense_inverse_from_henderson(&p);
        let n = p.len();
        // 11 copies its sire whole, and 12 copies 11: two clones, each with the floored D.
        for id in [11, 12] {
            assert_eq!(
                p.mendelian_variances()[p.position(id).unwrap()],
                CLONE_VARIANCE
            );
        }
        for i in 0..n {
            for j in 0..n {
                let product: f64 = (0..n).map(|k| inverse[i][k] * a[k][j]).sum();
                let identity = if i == j { 1.0 } else { 0.0 };
                // A⁻¹ holds entries of 1/CLONE_VARIANCE, so rounding is amplified by as much.
                assert!(
                    (product - identity).abs() < 1e-8,
                    "(A⁻¹ A)[{i}][{j}] = {product}"
                );
            }
        }
        // Away from the clone, D is A_ii less what the parents explain, exactly.
        let d = p.mendelian_variances();
        let k = p.position(8).unwrap();
        let [s, dm] = p.parents(k).map(Option::unwrap);
        let [ws, wd] = p.weights[k];
        let explained = ws * ws * a[s][s] + wd * wd * a[dm][dm] + 2.0 * ws * wd * a[s][dm];
        assert!((d[k] - (1.0 - explained)).abs() < 1e-12);
        assert!(p.inbreeding().iter().all(|&f| f == 0.0));
        assert!((p.log_det_a() - log_det(&a)).abs() < 1e-6);
    }

    #[test]
    fn mosaic_halves_of_unrelated_parents_are_mendelian() {
        let records = [
            PedigreeRecord::base(1),
            PedigreeRecord::base(2),
            PedigreeRecord::child(3, 1, 2),
        ];
        let mendelian = Pedigree::new(&records).unwrap();
        let mosaic =
            Pedigree::build_with(&records, UnknownParents::Refuse, Inheritance::Mosaic).unwrap();
        assert_eq!(
            mendelian.mendelian_variances(),
            mosaic.mendelian_variances()
        );
        assert_eq!(mendelian.a_inverse(), mosaic.a_inverse());
        let bad = [
            PedigreeRecord::base(1),
            PedigreeRecord::child(2, 1, 1).with_sire_share(1.5),
        ];
        assert_eq!(
            Pedigree::new(&bad).unwrap_err().to_string(),
            "animal 2 has a sire's share of 1.5; a share must be in [0, 1]"
        );
    }

    fn log_det(m: &[Vec<f64>]) -> f64 {
        let mut a = m.to_vec();
        let n = a.len();
        let mut sum = 0.0;
        for k in 0..n {
            let pivot = a[k][k];
            assert!(pivot > 0.0);
            sum += pivot.ln();
            for i in k + 1..n {
                let f = a[i][k] / pivot;
                for j in k..n {
                    a[i][j] -= f * a[k][j];
                }
            }
        }
        sum
    }

    #[test]
    fn parents_precede_children_whatever_the_input_order() {
        let p = Pedigree::new(&tricky()).unwrap();
        for k in 0..p.len() {
            for q in p.parents(k).into_iter().flatten() {
                assert!(q < k, "parent {} after child {}", p.ids()[q], p.ids()[k]);
            }
        }
        assert_eq!(p.len(), 11);
    }

    #[test]
    fn a_missing_parent_is_an_error_naming_both_or_a_base_animal_when_asked() {
        let records = [PedigreeRecord::base(1), PedigreeRecord::child(2, 1, 99)];
        let e = Pedigree::new(&records).unwrap_err();
        assert_eq!(
            e,
            PedigreeError::UnknownParent {
                child: 2,
                parent: 99
            }
        );
        let message = e.to_string();
        assert!(
            message.contains("animal 2") && message.contains("parent 99"),
            "{message}"
        );

        // Two half-sibs through a parent without a record stay half-sibs.
        let records = [
            PedigreeRecord::base(1),
            PedigreeRecord::child(2, 1, 99),
            PedigreeRecord::child(3, 99, 1),
            PedigreeRecord::child(4, 2, 3),
        ];
        let p = Pedigree::with_unknown_parents_as_base(&records).unwrap();
        assert_eq!(
            (p.len(), p.added_base_animals(), p.base_animals()),
            (5, 1, 2)
        );
        // 2 and 3 are full sibs (parents 1 and 99): their child has F = 1/4.
        assert!((p.inbreeding()[p.position(4).unwrap()] - 0.25).abs() < 1e-15);
    }

    #[test]
    fn cycles_and_duplicates_are_errors() {
        let own_parent = [PedigreeRecord::child(1, 1, 2), PedigreeRecord::base(2)];
        assert_eq!(
            Pedigree::new(&own_parent).unwrap_err(),
            PedigreeError::Cycle { id: 1 }
        );
        let cycle = [
            PedigreeRecord::base(1),
            PedigreeRecord::child(2, 1, 4),
            PedigreeRecord::child(3, 2, 1),
            PedigreeRecord::child(4, 3, 1),
        ];
        let e = Pedigree::new(&cycle).unwrap_err();
        let PedigreeError::Cycle { id } = e else {
            panic!("{e:?}")
        };
        assert!([2, 3, 4].contains(&id), "{id} is not on the cycle");
        assert!(e.to_string().contains("its own ancestor"));
        let twice = [PedigreeRecord::base(1), PedigreeRecord::base(1)];
        assert_eq!(
            Pedigree::new(&twice).unwrap_err(),
            PedigreeError::DuplicateId { id: 1 }
        );
    }

    #[test]
    fn relatives_among_recorded_animals_are_found() {
        let records = [
            PedigreeRecord::base(1),
            PedigreeRecord::base(2),
            PedigreeRecord::base(3),
            PedigreeRecord::child(4, 1, 2),
            PedigreeRecord::child(5, 1, 3),
        ];
        let p = Pedigree::new(&records).unwrap();
        let mark = |ids: &[u64]| -> Vec<bool> { p.ids().iter().map(|i| ids.contains(i)).collect() };
        assert!(
            !p.any_related(&mark(&[1, 2, 3])),
            "base animals are unrelated"
        );
        assert!(!p.any_related(&mark(&[2, 5])));
        assert!(
            p.any_related(&mark(&[4, 5])),
            "half sibs through an unrecorded parent"
        );
        assert!(p.any_related(&mark(&[3, 5])), "parent and child");
        assert!(!p.any_related(&mark(&[4])));
    }
}
