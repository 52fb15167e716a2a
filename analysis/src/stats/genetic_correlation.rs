//! Genetic correlations between traits from parent-offspring cross-covariances (Falconer & Mackay 1996,
//! ch. 19): r_A = cov(X_p, Y_o) / √(cov(X_p, X_o) cov(Y_p, Y_o)), with the cross-covariance symmetrised as
//! ½ [cov(X_p, Y_o) + cov(Y_p, X_o)], p the midparent value and o the offspring's. Under the additive model
//! cov(midparent X, offspring Y) = ½ σ_A(X, Y), so the halves cancel.
//!
//! Covariances are pooled within groups (a run's offspring generation): each value is centred on its group's
//! mean first, so that differences between generations (the response to selection) and between runs do not
//! enter as covariance. The interval is a percentile bootstrap over families (offspring of the same two
//! parents), so full sibs stay together.

use super::bootstrap::{self, BootstrapConfig, Interval, NoInterval};
use super::seed::StatsRng;
use serde::Serialize;

/// The fewest records an estimate takes.
pub const MIN_RECORDS: usize = 3;

/// Offspring with their midparent values of `traits` traits, in groups and families.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Records {
    /// Number of traits.
    pub traits: usize,
    /// Group of each record (centred separately).
    pub group: Vec<usize>,
    /// Family of each record (resampled together).
    pub family: Vec<usize>,
    /// Midparent values, `traits` per record.
    pub midparent: Vec<f64>,
    /// Offspring values, `traits` per record.
    pub offspring: Vec<f64>,
}

impl Records {
    /// Records of `traits` traits.
    pub fn new(traits: usize) -> Records {
        Records {
            traits,
            ..Records::default()
        }
    }

    /// Adds one offspring's record.
    pub fn push(&mut self, group: usize, family: usize, midparent: &[f64], offspring: &[f64]) {
        debug_assert_eq!(
            (midparent.len(), offspring.len()),
            (self.traits, self.traits)
        );
        self.group.push(group);
        self.family.push(family);
        self.midparent.extend_from_slice(midparent);
        self.offspring.extend_from_slice(offspring);
    }

    /// Number of records.
    pub fn len(&self) -> usize {
        self.group.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.group.is_empty()
    }

    /// Number of distinct families.
    pub fn families(&self) -> usize {
        let mut f = self.family.clone();
        f.sort_unstable();
        f.dedup();
        f.len()
    }
}

/// Why a genetic correlation is not estimable.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub enum NotEstimable {
    /// Too few records.
    TooFewRecords {
        /// Records available.
        n: usize,
        /// Records needed.
        needed: usize,
    },
    /// A trait's parent-offspring covariance is at or below zero: no additive variance detected, so the
    /// correlation's denominator is not a standard deviation.
    CovarianceNotPositive {
        /// The trait (its index among the traits).
        trait_index: usize,
        /// Its midparent-offspring covariance.
        covariance: f64,
    },
}

/// A genetic correlation with its interval.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Estimate {
    /// r_A; sampling error can put it outside [−1, 1], and it is then given as it is.
    pub r: f64,
    /// Its bootstrap interval, or why there is none.
    pub ci: Result<Interval, NoInterval>,
}

/// The genetic correlation of one pair of traits.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Pair {
    /// The first trait's index.
    pub x: usize,
    /// The second trait's index.
    pub y: usize,
    /// cov(X midparent, Y offspring).
    pub cov_xy: f64,
    /// cov(Y midparent, X offspring).
    pub cov_yx: f64,
    /// The estimate or why there is none.
    pub value: Result<Estimate, NotEstimable>,
}

/// Every pair's genetic correlation, and each trait's midparent-offspring covariance and heritability.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Matrix {
    /// Records used.
    pub records: usize,
    /// Families among them.
    pub families: usize,
    /// cov(X midparent, X offspring) per trait.
    pub covariance: Vec<f64>,
    /// The offspring-on-midparent slope per trait (none when the midparent values do not vary).
    pub heritability: Vec<Option<f64>>,
    /// Every pair x < y.
    pub pairs: Vec<Pair>,
}

/// Sums of one set of records: count, Σ midparent, Σ offspring, Σ midparent_i offspring_j, Σ midparent².
#[derive(Debug, Clone)]
struct Sums {
    n: f64,
    mp: Vec<f64>,
    o: Vec<f64>,
    cross: Vec<f64>,
    mp_sq: Vec<f64>,
}

impl Sums {
    fn new(k: usize) -> Sums {
        Sums {
            n: 0.0,
            mp: vec![0.0; k],
            o: vec![0.0; k],
            cross: vec![0.0; k * k],
            mp_sq: vec![0.0; k],
        }
    }

    fn add_record(&mut self, mp: &[f64], o: &[f64]) {
        let k = mp.len();
        self.n += 1.0;
        for i in 0..k {
            self.mp[i] += mp[i];
            self.o[i] += o[i];
            self.mp_sq[i] += mp[i] * mp[i];
            for (c, oj) in self.cross[i * k..(i + 1) * k].iter_mut().zip(o) {
                *c += mp[i] * oj;
            }
        }
    }

    fn add(&mut self, other: &Sums) {
        self.n += other.n;
        let pairs = [
            (&mut self.mp, &other.mp),
            (&mut self.o, &other.o),
            (&mut self.cross, &other.cross),
            (&mut self.mp_sq, &other.mp_sq),
        ];
        for (a, b) in pairs {
            a.iter_mut().zip(b).for_each(|(a, b)| *a += b);
        }
    }

    /// cov(midparent i, offspring j).
    fn cov(&self, i: usize, j: usize) -> f64 {
        let k = self.mp.len();
        self.cross[i * k + j] / self.n - self.mp[i] / self.n * (self.o[j] / self.n)
    }

    fn midparent_variance(&self, i: usize) -> f64 {
        self.mp_sq[i] / self.n - (self.mp[i] / self.n).powi(2)
    }
}

/// r_A of traits x and y from the covariances, or why there is none.
fn correlation(s: &Sums, x: usize, y: usize) -> Result<f64, NotEstimable> {
    for t in [x, y] {
        let c = s.cov(t, t);
        if c.is_nan() || c <= 0.0 {
            return Err(NotEstimable::CovarianceNotPositive {
                trait_index: t,
                covariance: c,
            });
        }
    }
    Ok(0.5 * (s.cov(x, y) + s.cov(y, x)) / (s.cov(x, x) * s.cov(y, y)).sqrt())
}

/// The records with each value centred on its group's mean.
fn centred(records: &Records) -> (Vec<f64>, Vec<f64>) {
    let k = records.traits;
    let groups = records.group.iter().max().map_or(0, |g| g + 1);
    let mut means = vec![Sums::new(k); groups];
    for r in 0..records.len() {
        let (mp, o) = (
            &records.midparent[r * k..(r + 1) * k],
            &records.offspring[r * k..(r + 1) * k],
        );
        let m = &mut means[records.group[r]];
        m.n += 1.0;
        for i in 0..k {
            m.mp[i] += mp[i];
            m.o[i] += o[i];
        }
    }
    let mut mp = records.midparent.clone();
    let mut o = records.offspring.clone();
    for r in 0..records.len() {
        let m = &means[records.group[r]];
        for i in 0..k {
            mp[r * k + i] -= m.mp[i] / m.n;
            o[r * k + i] -= m.o[i] / m.n;
        }
    }
    (mp, o)
}

/// Every pair's genetic correlation, with a bootstrap interval over families when `bootstrap` is given.
///
/// A resample in which either trait's covariance is at or below zero has no correlation; when more of them
/// than a tail of the interval holds are like that the pair has no interval (the ends would depend on which
/// side those resamples would have fallen), and the reason says how many.
pub fn estimate(records: &Records, bootstrap: Option<(&BootstrapConfig, &mut StatsRng)>) -> Matrix {
    let k = records.traits;
    let n = records.len();
    let (mp, o) = centred(records);
    let mut all = Sums::new(k);
    // Families renumbered densely, each with its records' sums, so a resample adds a family at a time.
    let mut index = std::collections::HashMap::new();
    let mut families: Vec<Sums> = Vec::new();
    for r in 0..n {
        let (m, c) = (&mp[r * k..(r + 1) * k], &o[r * k..(r + 1) * k]);
        all.add_record(m, c);
        let f = *index.entry(records.family[r]).or_insert_with(|| {
            families.push(Sums::new(k));
            families.len() - 1
        });
        families[f].add_record(m, c);
    }
    let covariance: Vec<f64> = (0..k)
        .map(|t| if n > 0 { all.cov(t, t) } else { 0.0 })
        .collect();
    let heritability = (0..k)
        .map(|t| {
            let v = all.midparent_variance(t);
            (n >= MIN_RECORDS && v > 0.0).then(|| all.cov(t, t) / v)
        })
        .collect();
    let mut pairs: Vec<Pair> = Vec::new();
    for x in 0..k {
        for y in x + 1..k {
            let value = if n < MIN_RECORDS {
                Err(NotEstimable::TooFewRecords {
                    n,
                    needed: MIN_RECORDS,
                })
            } else {
                correlation(&all, x, y).map(|r| Estimate {
                    r,
                    ci: Err(NoInterval::NoReplicates),
                })
            };
            pairs.push(Pair {
                x,
                y,
                cov_xy: if n > 0 { all.cov(x, y) } else { 0.0 },
                cov_yx: if n > 0 { all.cov(y, x) } else { 0.0 },
                value,
            });
        }
    }
    if let Some((config, rng)) = bootstrap
        && pairs.iter().any(|p| p.value.is_ok())
    {
        let intervals = intervals(&families, &pairs, config, rng);
        for (p, ci) in pairs.iter_mut().zip(intervals) {
            if let Ok(e) = &mut p.value {
                e.ci = ci;
            }
        }
    }
    Matrix {
        records: n,
        families: families.len(),
        covariance,
        heritability,
        pairs,
    }
}

/// The percentile interval of every pair's r_A over resamples of the families.
fn intervals(
    families: &[Sums],
    pairs: &[Pair],
    config: &BootstrapConfig,
    rng: &mut StatsRng,
) -> Vec<Result<Interval, NoInterval>> {
    if config.replicates == 0 {
        return vec![Err(NoInterval::NoReplicates); pairs.len()];
    }
    let k = families[0].mp.len();
    let mut draws: Vec<Vec<f64>> = vec![Vec::with_capacity(config.replicates); pairs.len()];
    let mut undefined = vec![0usize; pairs.len()];
    for _ in 0..config.replicates {
        let mut s = Sums::new(k);
        for _ in 0..families.len() {
            s.add(&families[bootstrap::index(rng, families.len())]);
        }
        for (p, pair) in pairs.iter().enumerate() {
            match correlation(&s, pair.x, pair.y) {
                Ok(r) => draws[p].push(r),
                Err(_) => undefined[p] += 1,
            }
        }
    }
    let allowed = (bootstrap::tail(config.level) * config.replicates as f64).floor() as usize;
    draws
        .into_iter()
        .zip(undefined)
        .map(|(d, u)| {
            if u > allowed || d.is_empty() {
                Err(NoInterval::CovarianceNotPositive {
                    used: d.len(),
                    drawn: config.replicates,
                })
            } else {
                Ok(bootstrap::percentile(d, u, config.level))
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::super::seed::stream;
    use super::*;

    #[test]
    fn the_correlation_by_hand() {
        // One group, two traits, four offspring each its own family:
        // midparent X 1, 2, 3, 4 and offspring X 1, 3, 2, 4; midparent Y 0, 0, 2, 2 and offspring Y 1, 0, 1, 2.
        // Centred: mpX -1.5, -0.5, 0.5, 1.5; oX -1.5, 0.5, -0.5, 1.5; mpY -1, -1, 1, 1; oY 0, -1, 0, 1.
        // cov(mpX, oX) = (2.25 - 0.25 - 0.25 + 2.25) / 4 = 1; cov(mpY, oY) = (0 + 1 + 0 + 1) / 4 = 0.5;
        // cov(mpX, oY) = (0 + 0.5 + 0 + 1.5) / 4 = 0.5; cov(mpY, oX) = (1.5 - 0.5 - 0.5 + 1.5) / 4 = 0.5.
        // r = 0.5 / sqrt(1 * 0.5) = 0.7071.
        let mut r = Records::new(2);
        for (k, (mx, ox, my, oy)) in [
            (1.0, 1.0, 0.0, 1.0),
            (2.0, 3.0, 0.0, 0.0),
            (3.0, 2.0, 2.0, 1.0),
            (4.0, 4.0, 2.0, 2.0),
        ]
        .into_iter()
        .enumerate()
        {
            r.push(0, k, &[mx, my], &[ox, oy]);
        }
        let m = estimate(&r, None);
        assert_eq!((m.records, m.families, m.pairs.len()), (4, 4, 1));
        assert_eq!(m.covariance, vec![1.0, 0.5]);
        // h² of X: cov 1 over var(mpX) = (2.25 + 0.25 + 0.25 + 2.25) / 4 = 1.25.
        assert_eq!(m.heritability[0], Some(0.8));
        let p = m.pairs[0];
        assert_eq!((p.cov_xy, p.cov_yx), (0.5, 0.5));
        let e = p.value.unwrap();
        assert!((e.r - 0.5f64.sqrt()).abs() < 1e-12, "{e:?}");
        // Shifting one group leaves the pooled within-group covariances alone.
        let mut shifted = r.clone();
        for (k, (mx, ox, my, oy)) in [
            (1.0, 1.0, 0.0, 1.0),
            (2.0, 3.0, 0.0, 0.0),
            (3.0, 2.0, 2.0, 1.0),
            (4.0, 4.0, 2.0, 2.0),
        ]
        .into_iter()
        .enumerate()
        {
            shifted.push(1, 10 + k, &[mx + 50.0, my - 7.0], &[ox + 80.0, oy]);
        }
        let s = estimate(&shifted, None);
        assert!((s.pairs[0].value.unwrap().r - e.r).abs() < 1e-12);
        assert_eq!(s.covariance, vec![1.0, 0.5]);
    }

    #[test]
    fn a_trait_without_heritable_variance_is_not_estimable() {
        // Y's offspring vary against its midparents: cov(mpY, oY) = -0.25 < 0.
        let mut r = Records::new(2);
        r.push(0, 0, &[1.0, 1.0], &[1.0, 2.0]);
        r.push(0, 1, &[2.0, 2.0], &[2.0, 1.0]);
        r.push(0, 2, &[3.0, 1.0], &[3.0, 2.0]);
        r.push(0, 3, &[4.0, 2.0], &[4.0, 1.0]);
        let m = estimate(&r, None);
        assert_eq!(
            m.pairs[0].value,
            Err(NotEstimable::CovarianceNotPositive {
                trait_index: 1,
                covariance: -0.25
            })
        );
        let few = estimate(&Records::new(3), None);
        assert_eq!(few.pairs.len(), 3);
        assert!(
            few.pairs
                .iter()
                .all(|p| p.value == Err(NotEstimable::TooFewRecords { n: 0, needed: 3 }))
        );
    }

    #[test]
    fn intervals_are_reproducible() {
        let mut r = Records::new(2);
        let mut rng = stream(3, &["data"]);
        for k in 0..60 {
            let a = (bootstrap::index(&mut rng, 1000) as f64) / 100.0;
            let b = (bootstrap::index(&mut rng, 1000) as f64) / 100.0;
            r.push(0, k / 2, &[a, a + b], &[a + b / 2.0, a]);
        }
        let c = BootstrapConfig::default();
        let a = estimate(&r, Some((&c, &mut stream(3, &["ci"]))));
        let b = estimate(&r, Some((&c, &mut stream(3, &["ci"]))));
        assert_eq!(a, b);
        let e = a.pairs[0].value.unwrap();
        let ci = e.ci.unwrap();
        assert!(ci.lower <= e.r && e.r <= ci.upper, "{e:?}");
        assert_eq!(a.families, 30);
    }
}
