//! The fixed effects of the animal model: an intercept and factors (generation, run), each factor coded as
//! indicators of its levels but the first, with any column that is a combination of earlier ones dropped so
//! that X has full column rank (REML needs rank(X) and a non-singular X'X).

/// The design matrix X of the fixed effects, stored by record as the columns that hold a 1.
#[derive(Debug, Clone, PartialEq)]
pub struct FixedEffects {
    /// For each record, the columns in which its row of X is 1 (every other entry is 0).
    rows: Vec<Vec<usize>>,
    /// Names of the kept columns.
    names: Vec<String>,
}

impl FixedEffects {
    /// X for records whose levels of factor `f` are `levels[r][f]`, named `factors[f]`.
    ///
    /// A level that no record has gets no column; a column that the others already span (a factor
    /// confounded with another, or a level of two factors that always coincide) is dropped.
    pub fn new(levels: &[Vec<u32>], factors: &[&str]) -> FixedEffects {
        let mut names = vec!["intercept".to_string()];
        // Column of each (factor, level), or None for the first level of a factor.
        let mut column_of: Vec<Vec<(u32, Option<usize>)>> = Vec::with_capacity(factors.len());
        for (f, name) in factors.iter().enumerate() {
            let mut distinct: Vec<u32> = levels.iter().map(|r| r[f]).collect();
            distinct.sort_unstable();
            distinct.dedup();
            let mut map = Vec::with_capacity(distinct.len());
            for (k, &level) in distinct.iter().enumerate() {
                if k == 0 {
                    map.push((level, None));
                } else {
                    map.push((level, Some(names.len())));
                    names.push(format!("{name} {level}"));
                }
            }
            column_of.push(map);
        }
        let rows: Vec<Vec<usize>> = levels
            .iter()
            .map(|r| {
                let mut cols = vec![0];
                for (f, map) in column_of.iter().enumerate() {
                    let k = map
                        .binary_search_by_key(&r[f], |&(l, _)| l)
                        .expect("a level seen");
                    cols.extend(map[k].1);
                }
                cols
            })
            .collect();
        let kept = independent_columns(&rows, names.len());
        let renumber: Vec<Option<usize>> = {
            let mut next = 0;
            (0..names.len())
                .map(|c| {
                    kept.contains(&c).then(|| {
                        next += 1;
                        next - 1
                    })
                })
                .collect()
        };
        FixedEffects {
            rows: rows
                .into_iter()
                .map(|r| r.into_iter().filter_map(|c| renumber[c]).collect())
                .collect(),
            names: kept.iter().map(|&c| names[c].clone()).collect(),
        }
    }

    /// Number of columns p = rank(X).
    pub fn columns(&self) -> usize {
        self.names.len()
    }

    /// Number of records (rows of X).
    pub fn records(&self) -> usize {
        self.rows.len()
    }

    /// The columns in which record `r` has a 1.
    pub fn row(&self, r: usize) -> &[usize] {
        &self.rows[r]
    }

    /// Names of the columns: "intercept", then "FACTOR LEVEL" for each level but a factor's first.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// X'X as a dense p × p matrix (row-major).
    pub fn cross_product(&self) -> Vec<f64> {
        cross_product(&self.rows, self.columns())
    }

    /// X'v for a vector over the records.
    pub fn transpose_times(&self, v: &[f64]) -> Vec<f64> {
        let mut out = vec![0.0; self.columns()];
        for (row, x) in self.rows.iter().zip(v) {
            for &c in row {
                out[c] += x;
            }
        }
        out
    }
}

impl FixedEffects {
    /// The residual sum of squares of `y` on X by ordinary least squares (X has full column rank, so X'X is
    /// positive definite and a dense Cholesky solves it): what is left for the variances to explain.
    pub fn residual_sum_of_squares(&self, y: &[f64]) -> f64 {
        let p = self.columns();
        let mut l = self.cross_product();
        // In-place Cholesky, lower triangle.
        for j in 0..p {
            let mut d = l[j * p + j];
            for k in 0..j {
                d -= l[j * p + k] * l[j * p + k];
            }
            let d = d.max(f64::MIN_POSITIVE).sqrt();
            l[j * p + j] = d;
            for i in j + 1..p {
                let mut v = l[i * p + j];
                for k in 0..j {
                    v -= l[i * p + k] * l[j * p + k];
                }
                l[i * p + j] = v / d;
            }
        }
        let mut b = self.transpose_times(y);
        for i in 0..p {
            for k in 0..i {
                b[i] -= l[i * p + k] * b[k];
            }
            b[i] /= l[i * p + i];
        }
        for i in (0..p).rev() {
            for k in i + 1..p {
                b[i] -= l[k * p + i] * b[k];
            }
            b[i] /= l[i * p + i];
        }
        self.rows
            .iter()
            .zip(y)
            .map(|(row, v)| (v - row.iter().map(|&c| b[c]).sum::<f64>()).powi(2))
            .sum()
    }
}

fn cross_product(rows: &[Vec<usize>], p: usize) -> Vec<f64> {
    let mut xtx = vec![0.0; p * p];
    for row in rows {
        for &a in row {
            for &b in row {
                xtx[a * p + b] += 1.0;
            }
        }
    }
    xtx
}

/// The columns kept by a Cholesky factorisation of X'X that skips every column whose pivot, relative to its
/// diagonal, falls below 1e-9: those are (numerically) combinations of the columns before them. Columns with
/// no record at all are skipped too.
fn independent_columns(rows: &[Vec<usize>], p: usize) -> Vec<usize> {
    let xtx = cross_product(rows, p);
    let mut kept: Vec<usize> = Vec::new();
    // Rows of the Cholesky factor of the kept columns: l[k][m] for kept k, m.
    let mut l: Vec<Vec<f64>> = Vec::new();
    for c in 0..p {
        let diagonal = xtx[c * p + c];
        if diagonal <= 0.0 {
            continue;
        }
        let mut row = Vec::with_capacity(kept.len() + 1);
        for (m, &k) in kept.iter().enumerate() {
            let dot: f64 = (0..m).map(|j| row[j] * l[m][j]).sum();
            row.push((xtx[c * p + k] - dot) / l[m][m]);
        }
        let pivot = diagonal - row.iter().map(|v| v * v).sum::<f64>();
        if pivot <= 1e-9 * diagonal {
            continue;
        }
        row.push(pivot.sqrt());
        l.push(row);
        kept.push(c);
    }
    kept
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn factors_are_coded_against_their_first_level() {
        let levels = vec![vec![0, 3], vec![1, 3], vec![2, 5], vec![2, 3]];
        let x = FixedEffects::new(&levels, &["generation", "run"]);
        assert_eq!(
            x.names(),
            ["intercept", "generation 1", "generation 2", "run 5"]
        );
        assert_eq!(x.row(0), [0]);
        assert_eq!(x.row(2), [0, 2, 3]);
        assert_eq!(
            x.transpose_times(&[1.0, 2.0, 3.0, 4.0]),
            [10.0, 2.0, 7.0, 3.0]
        );
        // Four records, four columns: an exact fit.
        assert!(x.residual_sum_of_squares(&[1.0, 2.0, 3.0, 4.0]) < 1e-20);
        let levels = vec![vec![0], vec![0], vec![1], vec![1], vec![1]];
        let x = FixedEffects::new(&levels, &["generation"]);
        // Means 2 and 5: residuals -1, 1, -1, 0, 1.
        let rss = x.residual_sum_of_squares(&[1.0, 3.0, 4.0, 5.0, 6.0]);
        assert!((rss - 4.0).abs() < 1e-12, "{rss}");
    }

    #[test]
    fn a_confounded_factor_loses_its_columns() {
        // Run 7 is exactly generation 1: one of the two columns is redundant.
        let levels = vec![vec![0, 6], vec![0, 6], vec![1, 7], vec![1, 7]];
        let x = FixedEffects::new(&levels, &["generation", "run"]);
        assert_eq!(x.names(), ["intercept", "generation 1"]);
        assert_eq!(x.row(3), [0, 1]);
        // A single level adds nothing.
        let x = FixedEffects::new(&[vec![4], vec![4]], &["generation"]);
        assert_eq!(x.columns(), 1);
        // No records: not even the intercept.
        assert_eq!(FixedEffects::new(&[], &["generation"]).columns(), 0);
    }
}
