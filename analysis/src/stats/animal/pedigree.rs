//! A pedigree: every animal with its two parents, checked, ordered parents first, with the inbreeding
//! coefficients and the inverse of the numerator relationship matrix A that the animal model needs.
//!
//! A is never formed: its inverse is sparse and follows directly from the pedigree by Henderson's rules, once
//! the inbreeding coefficients are known, and those come from Meuwissen & Luo (1992), which walks each
//! animal's ancestors through the factor A = L D L' instead of filling the dense A by the tabular method.

use serde::Serialize;
use std::collections::{BinaryHeap, HashMap};

/// One animal as read: its id and the ids of its parents, either of which may be unknown.
///
/// Which parent is the sire and which the dam does not matter to A; a parent given twice (sire == dam) is
/// selfing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct PedigreeRecord {
    /// The animal.
    pub id: u64,
    /// One parent, if known.
    pub sire: Option<u64>,
    /// The other parent, if known.
    pub dam: Option<u64>,
}

impl PedigreeRecord {
    /// An animal with both parents unknown: a base animal.
    pub fn base(id: u64) -> PedigreeRecord {
        PedigreeRecord {
            id,
            sire: None,
            dam: None,
        }
    }

    /// An animal with two known parents.
    pub fn child(id: u64, sire: u64, dam: u64) -> PedigreeRecord {
        PedigreeRecord {
            id,
            sire: Some(sire),
            dam: Some(dam),
        }
    }
}

/// A pedigree that cannot be used: it names the animals at fault.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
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

    /// Checks the records (duplicates, unknown parents, cycles), orders them and computes F and D.
    pub fn build(
        records: &[PedigreeRecord],
        unknown: UnknownParents,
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
        for r in records {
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
        let (inbreeding, mendelian) = meuwissen_luo(&sorted_parents);
        Ok(Pedigree {
            ids: sorted_ids,
            parents: sorted_parents,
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

    /// Inbreeding coefficients F in the order of [`Pedigree::ids`].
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
    /// 1/2 − (F_s + F_d)/4 with both parents known, 3/4 − F_p/4 with one, 1 with none.
    pub fn mendelian_variances(&self) -> &[f64] {
        &self.mendelian
    }

    /// log |A| = Σ log D_i, since A = L D L' with L unit lower triangular (the REML likelihood needs it).
    pub fn log_det_a(&self) -> f64 {
        self.mendelian.iter().map(|d| d.ln()).sum()
    }

    /// The lower triangle (row ≥ column, positions in the order) of A⁻¹ by Henderson's rules with
    /// inbreeding, entries summed: A⁻¹ = Σ_i d_i k_i k_i' with d_i = 1/D_i and k_i = e_i − ½ e_s − ½ e_d over
    /// the known parents. A selfed animal (s = d) has k_i = e_i − e_s: its two halves are merged before the
    /// outer product, so its four quarter contributions to (s, s) all land there.
    pub fn a_inverse(&self) -> Vec<(usize, usize, f64)> {
        let mut entries: HashMap<(usize, usize), f64> = HashMap::with_capacity(4 * self.len());
        for k in 0..self.len() {
            let d = 1.0 / self.mendelian[k];
            let mut coefficients: Vec<(usize, f64)> = vec![(k, 1.0)];
            for p in self.parents(k).into_iter().flatten() {
                match coefficients.iter_mut().find(|(q, _)| *q == p) {
                    Some((_, c)) => *c -= 0.5,
                    None => coefficients.push((p, -0.5)),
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

/// Inbreeding coefficients and Mendelian sampling variances by Meuwissen & Luo (1992).
///
/// With A = L D L', F_i = Σ_j L_ij² D_j − 1 over the ancestors j of i (and i itself). Row i of L is built by
/// walking the ancestors from the youngest: L_ii = 1, and each ancestor j passes half of L_ij to each of its
/// parents. Since parents precede children, popping the largest position first means every path into j has
/// been added before j is used. Full sibs have the same F (half the parents' relationship), so it is computed
/// once per pair of parents.
fn meuwissen_luo(parents: &[[Option<u32>; 2]]) -> (Vec<f64>, Vec<f64>) {
    let n = parents.len();
    let mut inbreeding = vec![0.0; n];
    let mut mendelian = vec![1.0; n];
    let mut l = vec![0.0f64; n];
    let mut heap: BinaryHeap<u32> = BinaryHeap::new();
    let mut by_parents: HashMap<(u32, u32), f64> = HashMap::new();
    for i in 0..n {
        let [s, d] = parents[i];
        mendelian[i] = match (s, d) {
            (Some(s), Some(d)) => 0.5 - 0.25 * (inbreeding[s as usize] + inbreeding[d as usize]),
            (Some(p), None) | (None, Some(p)) => 0.75 - 0.25 * inbreeding[p as usize],
            (None, None) => 1.0,
        };
        let (Some(s), Some(d)) = (s, d) else {
            // With a parent unknown no ancestor is shared: F = 0.
            continue;
        };
        let pair = (s.min(d), s.max(d));
        if let Some(&f) = by_parents.get(&pair) {
            inbreeding[i] = f;
            continue;
        }
        l[i] = 1.0;
        heap.push(i as u32);
        let mut sum = 0.0;
        while let Some(j) = heap.pop() {
            let j = j as usize;
            let lij = l[j];
            // Reset for the next animal. An ancestor is pushed once, when its entry leaves zero, and cannot
            // be pushed again after it is popped: only its descendants, popped before it, add to it.
            l[j] = 0.0;
            sum += lij * lij * mendelian[j];
            for p in parents[j].into_iter().flatten() {
                let p = p as usize;
                if l[p] == 0.0 {
                    heap.push(p as u32);
                }
                l[p] += 0.5 * lij;
            }
        }
        let f = sum - 1.0;
        // Rounding can leave -1e-16 where F is 0.
        inbreeding[i] = if f.abs() < 1e-12 { 0.0 } else { f };
        by_parents.insert(pair, inbreeding[i]);
    }
    (inbreeding, mendelian)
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
