#!/usr/bin/env python3
"""Independent reference values for the analysis statistics, computed with numpy.

Writes pairs.csv and population.csv (the inputs) and expected.json (numpy's answers); the Rust test
tests/numpy_reference.rs reads all three. Run from this directory: python3 reference.py
"""
import json

import numpy as np

rng = np.random.default_rng(20261213)

# Parent-offspring pairs: two parents per child, offspring = 0.45 * midparent + noise.
n = 60
p1 = rng.normal(5.0, 1.5, n)
p2 = rng.normal(5.0, 1.5, n)
mid = (p1 + p2) / 2.0
off = 1.2 + 0.45 * mid + rng.normal(0.0, 0.7, n)
with open("pairs.csv", "w") as f:
    f.write("midparent,offspring\n")
    for x, y in zip(mid, off):
        f.write(f"{float(x)!r},{float(y)!r}\n")

# Least squares by numpy's SVD-based solver, the slope's standard error from s^2 (X'X)^-1.
X = np.column_stack([np.ones(n), mid])
coef, residual, _, _ = np.linalg.lstsq(X, off, rcond=None)
sse = float(residual[0])
cov = sse / (n - 2) * np.linalg.inv(X.T @ X)
r2 = float(np.corrcoef(mid, off)[0, 1] ** 2)

# Quantiles (numpy's default linear interpolation) of the offspring values.
q = np.quantile(off, [0.25, 0.5, 0.75])

# Per-trait diversity: each value's mean absolute difference to the others, then the median.
d = np.abs(off[:, None] - off[None, :]).sum(axis=1) / (n - 1)
trait_diversity = float(np.median(d))

# A population of 40 individuals with three traits, one of them an integer.
m = 40
pop = np.column_stack([
    rng.normal(0.5, 0.2, m),
    rng.integers(1, 20, m).astype(float),
    rng.uniform(0.0, 3.0, m),
])
with open("population.csv", "w") as f:
    f.write("a,b,c\n")
    for row in pop:
        f.write(",".join(repr(float(v)) for v in row) + "\n")
lo, hi = pop.min(axis=0), pop.max(axis=0)
z = (pop - lo) / (hi - lo)
dist = np.sqrt(((z[:, None, :] - z[None, :, :]) ** 2).sum(axis=2))
space_diversity = float(np.median(dist.sum(axis=1) / (m - 1)))

expected = {
    "slope": float(coef[1]),
    "intercept": float(coef[0]),
    "slope_se": float(np.sqrt(cov[1, 1])),
    "r_squared": r2,
    "n": n,
    "offspring_q1": float(q[0]),
    "offspring_median": float(q[1]),
    "offspring_q3": float(q[2]),
    "offspring_diversity": trait_diversity,
    "population_space_diversity": space_diversity,
    "numpy_version": np.__version__,
}
with open("expected.json", "w") as f:
    json.dump(expected, f, indent=2)
    f.write("\n")
print(json.dumps(expected, indent=2))
