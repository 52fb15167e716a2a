//! Henderson's mixed-model equations of the animal model, scaled so that they stay well posed down to
//! h² = 0, factored by a sparse Cholesky decomposition whose symbolic part is computed once.
//!
//! With α = σ²_A / σ²_E = h² / (1 − h²), the usual equations C θ = r,
//!
//! ```text
//! C = [ X'X   X'Z            ]     r = [ X'y ]
//!     [ Z'X   Z'Z + A⁻¹ / α  ]         [ Z'y ]
//! ```
//!
//! are solved as C̃ θ̃ = r̃ with C̃ = S C S, S = diag(I, √α I):
//!
//! ```text
//! C̃ = [ X'X     √α X'Z      ]     r̃ = [ X'y    ]     θ = S θ̃
//!     [ √α Z'X  α Z'Z + A⁻¹ ]          [ √α Z'y ]
//! ```
//!
//! C̃ is C̃₀ + √α C̃₁ + α C̃₂ over one sparsity pattern for every α, and log|C̃| = log|C| − q log(1/α) is the
//! combination the REML likelihood needs, finite at α = 0, where C̃ = diag(X'X, A⁻¹).

use super::fixed::FixedEffects;
use super::pedigree::Pedigree;
use faer::dyn_stack::{MemBuffer, MemStack};
use faer::sparse::linalg::SupernodalThreshold;
use faer::sparse::linalg::cholesky::{
    CholeskySymbolicParams, SymbolicCholesky, SymbolicCholeskyRaw, SymmetricOrdering,
    factorize_symbolic_cholesky, supernodal,
};
use faer::sparse::{SparseColMatRef, SymbolicSparseColMatRef};
use faer::{Conj, MatMut, Par, Side};

/// The most right-hand sides one factorisation is solved for (the two traits of the bivariate model).
pub const MAX_RIGHT_HAND_SIDES: usize = 2;

/// Which kind of sparse Cholesky factorisation to use; `Auto` lets faer choose by the flop count.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Factorisation {
    /// faer's choice.
    #[default]
    Auto,
    /// Column by column (small or very sparse systems).
    Simplicial,
    /// Dense blocks of columns (large systems with fill).
    Supernodal,
}

/// The factorisation failed: C̃ was not numerically positive definite.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct NotPositiveDefinite {
    /// The α at which it failed.
    pub alpha: f64,
}

/// One solution of the equations at one α.
#[derive(Debug, Clone)]
pub struct Solution {
    /// log |C̃(α)|.
    pub log_det: f64,
    /// The fixed effects b.
    pub fixed: Vec<f64>,
    /// The scaled breeding values ã = a / √α, by pedigree position.
    pub scaled_animals: Vec<f64>,
}

/// The equations' structure for one pedigree and design, and the workspace to factor them at any α.
pub struct Equations {
    p: usize,
    q: usize,
    col_ptr: Vec<usize>,
    row_idx: Vec<usize>,
    /// C̃₀ (X'X and A⁻¹), C̃₁ (X'Z) and C̃₂ (Z'Z) over the pattern.
    constant: Vec<f64>,
    root: Vec<f64>,
    linear: Vec<f64>,
    /// The lower triangle of A⁻¹ (animal positions), for ã'A⁻¹ã.
    a_inverse: Vec<(usize, usize, f64)>,
    /// Pedigree position of each record's animal.
    record_animal: Vec<usize>,
    symbolic: SymbolicCholesky<usize>,
    values: Vec<f64>,
    factor: Vec<f64>,
    scratch: MemBuffer,
}

impl Equations {
    /// Lays out C̃ for records on the animals at `record_animal` (pedigree positions) with design `x`, and
    /// computes the fill-reducing (AMD) ordering and symbolic factor once.
    pub fn new(
        pedigree: &Pedigree,
        x: &FixedEffects,
        record_animal: Vec<usize>,
        kind: Factorisation,
    ) -> Equations {
        let (p, q) = (x.columns(), pedigree.len());
        let n = p + q;
        // (row, column, C̃₀, C̃₁, C̃₂) in the lower triangle, duplicates summed below.
        let mut entries: Vec<(usize, usize, f64, f64, f64)> = Vec::new();
        let xtx = x.cross_product();
        for r in 0..p {
            for c in 0..=r {
                if xtx[r * p + c] != 0.0 {
                    entries.push((r, c, xtx[r * p + c], 0.0, 0.0));
                }
            }
        }
        for (k, &animal) in record_animal.iter().enumerate() {
            let row = p + animal;
            for &c in x.row(k) {
                entries.push((row, c, 0.0, 1.0, 0.0));
            }
            entries.push((row, row, 0.0, 0.0, 1.0));
        }
        let a_inverse = pedigree.a_inverse();
        for &(r, c, v) in &a_inverse {
            entries.push((p + r, p + c, v, 0.0, 0.0));
        }
        entries.sort_unstable_by_key(|&(r, c, ..)| (c, r));
        let mut col_ptr = vec![0usize; n + 1];
        let mut row_idx = Vec::with_capacity(entries.len());
        let (mut constant, mut root, mut linear) = (Vec::new(), Vec::new(), Vec::new());
        for (r, c, v0, v1, v2) in entries {
            if row_idx.len() > col_ptr[c] && row_idx.last() == Some(&r) {
                *constant.last_mut().expect("an entry") += v0;
                *root.last_mut().expect("an entry") += v1;
                *linear.last_mut().expect("an entry") += v2;
                continue;
            }
            row_idx.push(r);
            constant.push(v0);
            root.push(v1);
            linear.push(v2);
            col_ptr[c + 1] = row_idx.len();
            // Columns without entries of their own (none here: every diagonal is present) keep the pointer.
        }
        for c in 0..n {
            col_ptr[c + 1] = col_ptr[c + 1].max(col_ptr[c]);
        }
        let pattern = SymbolicSparseColMatRef::new_checked(n, n, &col_ptr, None, &row_idx);
        let params = CholeskySymbolicParams {
            supernodal_flop_ratio_threshold: match kind {
                Factorisation::Auto => SupernodalThreshold::AUTO,
                Factorisation::Simplicial => SupernodalThreshold::FORCE_SIMPLICIAL,
                Factorisation::Supernodal => SupernodalThreshold::FORCE_SUPERNODAL,
            },
            ..Default::default()
        };
        let symbolic =
            factorize_symbolic_cholesky(pattern, Side::Lower, SymmetricOrdering::Amd, params)
                .expect("memory for the symbolic factorisation");
        let scratch = MemBuffer::new(faer::dyn_stack::StackReq::any_of(&[
            symbolic.factorize_numeric_llt_scratch::<f64>(Par::Seq, Default::default()),
            symbolic.solve_in_place_scratch::<f64>(MAX_RIGHT_HAND_SIDES, Par::Seq),
        ]));
        let factor = vec![0.0; symbolic.len_val()];
        Equations {
            p,
            q,
            values: vec![0.0; row_idx.len()],
            col_ptr,
            row_idx,
            constant,
            root,
            linear,
            a_inverse,
            record_animal,
            symbolic,
            factor,
            scratch,
        }
    }

    /// Number of non-zeros in the lower triangle of C̃ and in its Cholesky factor.
    pub fn sizes(&self) -> (usize, usize) {
        (self.row_idx.len(), self.factor.len())
    }

    /// Whether faer chose (or was told to use) the supernodal factorisation.
    pub fn is_supernodal(&self) -> bool {
        matches!(self.symbolic.raw(), SymbolicCholeskyRaw::Supernodal(_))
    }

    /// Factors C̃(α) and solves for the records `y` (in record order).
    pub fn solve(
        &mut self,
        alpha: f64,
        x: &FixedEffects,
        y: &[f64],
    ) -> Result<Solution, NotPositiveDefinite> {
        let mut solutions = self.solve_each(alpha, x, &[y])?;
        Ok(solutions.pop().expect("one solution"))
    }

    /// Factors C̃(α) once and solves for each set of records in `ys` (at most [`MAX_RIGHT_HAND_SIDES`]; the
    /// bivariate model solves for both of its traits with one factorisation).
    pub fn solve_each(
        &mut self,
        alpha: f64,
        x: &FixedEffects,
        ys: &[&[f64]],
    ) -> Result<Vec<Solution>, NotPositiveDefinite> {
        assert!(
            ys.len() <= MAX_RIGHT_HAND_SIDES,
            "at most {MAX_RIGHT_HAND_SIDES} right-hand sides"
        );
        let sqrt_alpha = alpha.sqrt();
        for (k, v) in self.values.iter_mut().enumerate() {
            *v = self.constant[k] + sqrt_alpha * self.root[k] + alpha * self.linear[k];
        }
        let n = self.p + self.q;
        let matrix = SparseColMatRef::new(
            SymbolicSparseColMatRef::new_checked(n, n, &self.col_ptr, None, &self.row_idx),
            &self.values,
        );
        let stack = MemStack::new(&mut self.scratch);
        let llt = self
            .symbolic
            .factorize_numeric_llt(
                &mut self.factor,
                matrix,
                Side::Lower,
                Default::default(),
                Par::Seq,
                stack,
                Default::default(),
            )
            .map_err(|_| NotPositiveDefinite { alpha })?;
        // The right-hand sides side by side, column-major.
        let mut rhs = vec![0.0; n * ys.len()];
        for (column, y) in rhs.chunks_mut(n).zip(ys) {
            column[..self.p].copy_from_slice(&x.transpose_times(y));
            for (&animal, &v) in self.record_animal.iter().zip(y.iter()) {
                column[self.p + animal] += sqrt_alpha * v;
            }
        }
        llt.solve_in_place_with_conj(
            Conj::No,
            MatMut::from_column_major_slice_mut(&mut rhs, n, ys.len()),
            Par::Seq,
            MemStack::new(&mut self.scratch),
        );
        let log_det = 2.0 * log_diagonal(&self.symbolic, &self.factor);
        Ok(rhs
            .chunks(n)
            .map(|column| Solution {
                log_det,
                fixed: column[..self.p].to_vec(),
                scaled_animals: column[self.p..].to_vec(),
            })
            .collect())
    }

    /// The quadratic form Q = ‖y − Xb − √α Z ã‖² + ã'A⁻¹ã = σ²_E y'Py at the solution: a sum of squares,
    /// computed so, without the cancellation of y'y − θ'r.
    pub fn residual_form(&self, alpha: f64, x: &FixedEffects, y: &[f64], s: &Solution) -> f64 {
        self.residual_cross_form(alpha, x, (y, s), (y, s))
    }

    /// The bilinear form of [`Equations::residual_form`] for two sets of records on the same animals, each
    /// with its solution at the same α: y₁'P̃y₂ = ê₁'ê₂ + ã₁'A⁻¹ã₂ (P̃y is the residual ê, and y₁'ê₂ =
    /// θ̂₁'W'ê₂ + ê₁'ê₂ with W'ê₂ = (0, A⁻¹ã₂/√α)).
    pub fn residual_cross_form(
        &self,
        alpha: f64,
        x: &FixedEffects,
        (y1, s1): (&[f64], &Solution),
        (y2, s2): (&[f64], &Solution),
    ) -> f64 {
        let sqrt_alpha = alpha.sqrt();
        let residual = |k: usize, animal: usize, v: f64, s: &Solution| {
            let fitted: f64 = x.row(k).iter().map(|&c| s.fixed[c]).sum::<f64>()
                + sqrt_alpha * s.scaled_animals[animal];
            v - fitted
        };
        let mut sum = 0.0;
        for (k, &animal) in self.record_animal.iter().enumerate() {
            sum += residual(k, animal, y1[k], s1) * residual(k, animal, y2[k], s2);
        }
        let (a1, a2) = (&s1.scaled_animals, &s2.scaled_animals);
        for &(r, c, v) in &self.a_inverse {
            sum += if r == c {
                v * a1[r] * a2[c]
            } else {
                v * (a1[r] * a2[c] + a1[c] * a2[r])
            };
        }
        sum
    }
}

/// Σ log L_jj of the factor's diagonal (the ordering does not change the determinant).
fn log_diagonal(symbolic: &SymbolicCholesky<usize>, values: &[f64]) -> f64 {
    match symbolic.raw() {
        SymbolicCholeskyRaw::Simplicial(s) => {
            // Each column of the simplicial factor starts with its diagonal entry.
            let col_ptr = s.col_ptr();
            (0..s.ncols()).map(|j| values[col_ptr[j]].ln()).sum()
        }
        SymbolicCholeskyRaw::Supernodal(s) => {
            let factor = supernodal::SupernodalLltRef::new(s, values);
            (0..s.n_supernodes())
                .map(|k| {
                    let block = factor.supernode(k).val();
                    (0..block.ncols()).map(|j| block[(j, j)].ln()).sum::<f64>()
                })
                .sum()
        }
    }
}

#[cfg(test)]
// Dense matrix algebra reads best with explicit indices.
#[allow(clippy::needless_range_loop)]
mod tests {
    use super::super::pedigree::PedigreeRecord;
    use super::*;

    /// The dense C̃ from its definition, for checking the sparse one.
    fn dense(p: &Pedigree, x: &FixedEffects, animals: &[usize], alpha: f64) -> Vec<Vec<f64>> {
        let (pc, q) = (x.columns(), p.len());
        let n = pc + q;
        let mut m = vec![vec![0.0; n]; n];
        let s = alpha.sqrt();
        for (k, &a) in animals.iter().enumerate() {
            let row = x.row(k);
            for &i in row {
                for &j in row {
                    m[i][j] += 1.0;
                }
                m[pc + a][i] += s;
                m[i][pc + a] += s;
            }
            m[pc + a][pc + a] += alpha;
        }
        for (r, c, v) in p.a_inverse() {
            m[pc + r][pc + c] += v;
            if r != c {
                m[pc + c][pc + r] += v;
            }
        }
        m
    }

    fn log_det_and_solve(m: &[Vec<f64>], b: &[f64]) -> (f64, Vec<f64>) {
        let n = m.len();
        let mut a = m.to_vec();
        let mut x = b.to_vec();
        let mut log_det = 0.0;
        for k in 0..n {
            log_det += a[k][k].ln();
            for i in k + 1..n {
                let f = a[i][k] / a[k][k];
                for j in k..n {
                    a[i][j] -= f * a[k][j];
                }
                x[i] -= f * x[k];
            }
        }
        for k in (0..n).rev() {
            let s: f64 = (k + 1..n).map(|j| a[k][j] * x[j]).sum();
            x[k] = (x[k] - s) / a[k][k];
        }
        (log_det, x)
    }

    #[test]
    fn the_sparse_factor_gives_the_dense_determinant_and_solution_either_way() {
        let mut records = vec![
            PedigreeRecord::base(1),
            PedigreeRecord::base(2),
            PedigreeRecord::base(3),
        ];
        for id in 4..40u64 {
            records.push(PedigreeRecord::child(
                id,
                (id * 7) % (id - 1) + 1,
                (id * 3) % (id - 1) + 1,
            ));
        }
        records.push(PedigreeRecord::child(40, 39, 39));
        let p = Pedigree::new(&records).unwrap();
        // Records on most animals (not 5 or 17), two factors.
        let recorded: Vec<u64> = (1..=40).filter(|i| *i != 5 && *i != 17).collect();
        let levels: Vec<Vec<u32>> = recorded
            .iter()
            .map(|&i| vec![(i % 3) as u32, (i % 2) as u32])
            .collect();
        let x = FixedEffects::new(&levels, &["g", "r"]);
        let animals: Vec<usize> = recorded.iter().map(|&i| p.position(i).unwrap()).collect();
        let y: Vec<f64> = recorded
            .iter()
            .map(|&i| ((i * 37) % 11) as f64 * 0.3 - 1.0)
            .collect();
        for kind in [Factorisation::Simplicial, Factorisation::Supernodal] {
            let mut eq = Equations::new(&p, &x, animals.clone(), kind);
            assert_eq!(eq.is_supernodal(), kind == Factorisation::Supernodal);
            for alpha in [0.0, 0.3, 1.0, 9.0] {
                let m = dense(&p, &x, &animals, alpha);
                let mut rhs = vec![0.0; m.len()];
                rhs[..x.columns()].copy_from_slice(&x.transpose_times(&y));
                for (&a, &v) in animals.iter().zip(&y) {
                    rhs[x.columns() + a] += alpha.sqrt() * v;
                }
                let (log_det, solution) = log_det_and_solve(&m, &rhs);
                let s = eq.solve(alpha, &x, &y).unwrap();
                assert!(
                    (s.log_det - log_det).abs() < 1e-9,
                    "{kind:?} α={alpha}: {} vs {log_det}",
                    s.log_det
                );
                let ours: Vec<f64> = s.fixed.iter().chain(&s.scaled_animals).copied().collect();
                for (a, b) in ours.iter().zip(&solution) {
                    assert!((a - b).abs() < 1e-9, "{kind:?} α={alpha}: {a} vs {b}");
                }
                // Q as a sum of squares equals y'y − θ̃'r̃.
                let yty: f64 = y.iter().map(|v| v * v).sum();
                let theta_r: f64 = solution.iter().zip(&rhs).map(|(a, b)| a * b).sum();
                let q = eq.residual_form(alpha, &x, &y, &s);
                assert!(
                    (q - (yty - theta_r)).abs() < 1e-9,
                    "{q} vs {}",
                    yty - theta_r
                );
            }
        }
    }
}
