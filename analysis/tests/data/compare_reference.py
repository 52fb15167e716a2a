#!/usr/bin/env python3
"""Independent reference values for the comparison of heritability between two encodings, with numpy.

Writes compare_pairs.csv (two encodings, three runs each, parent-offspring pairs whose run means differ)
and compare_expected.json: numpy's slopes and their difference, the percentile bootstrap interval of the
difference with pairs resampled within each encoding and run, the run-centred permutation p-value, and the
normal-theory interval from the two slopes' standard errors. The Rust test tests/compare_numpy.rs reads
both. Run from this directory: python3 compare_reference.py
"""
import json

import numpy as np

rng = np.random.default_rng(20261224)
REPLICATES = 20000

# Encoding a: h² 0.58; b: h² 0.45; each run's midparents shifted, its offspring means set apart.
runs = {"a": [], "b": []}
for enc, h2, n in (("a", 0.58, 70), ("b", 0.45, 90)):
    for r in range(3):
        mid = rng.normal(1.0 + 0.4 * r, 0.8, n)
        off = 0.5 + h2 * mid + 0.3 * r + rng.normal(0.0, 0.55, n)
        runs[enc].append(np.column_stack([mid, off]))

with open("compare_pairs.csv", "w") as f:
    f.write("encoding,run,midparent,offspring\n")
    for enc, rs in runs.items():
        for r, pairs in enumerate(rs):
            for x, y in pairs:
                f.write(f"{enc},{r},{float(x)!r},{float(y)!r}\n")


def slope(p):
    x, y = p[:, 0], p[:, 1]
    return float(np.polyfit(x, y, 1)[0])


def slope_se(p):
    x, y = p[:, 0], p[:, 1]
    X = np.column_stack([np.ones(len(x)), x])
    coef, residual, _, _ = np.linalg.lstsq(X, y, rcond=None)
    cov = float(residual[0]) / (len(x) - 2) * np.linalg.inv(X.T @ X)
    return float(np.sqrt(cov[1, 1]))


pooled = {e: np.vstack(rs) for e, rs in runs.items()}
h2 = {e: slope(p) for e, p in pooled.items()}
difference = h2["a"] - h2["b"]

# Bootstrap: every run resampled with replacement from itself, as many pairs as it has.
boot = np.empty(REPLICATES)
for k in range(REPLICATES):
    side = {}
    for e, rs in runs.items():
        side[e] = np.vstack([p[rng.integers(0, len(p), len(p))] for p in rs])
    boot[k] = slope(side["a"]) - slope(side["b"])
lower, upper = (float(v) for v in np.quantile(boot, [0.025, 0.975]))

# Permutation: each run centred on its own means, the pooled pairs shuffled between the encodings.
centred = {e: np.vstack([p - p.mean(axis=0) for p in rs]) for e, rs in runs.items()}
within = slope(centred["a"]) - slope(centred["b"])
pool = np.vstack([centred["a"], centred["b"]])
n_a = len(centred["a"])
extreme = 0
for _ in range(REPLICATES):
    perm = pool[rng.permutation(len(pool))]
    extreme += abs(slope(perm[:n_a]) - slope(perm[n_a:])) >= abs(within)
p_value = (1 + extreme) / (1 + REPLICATES)

se = float(np.hypot(slope_se(pooled["a"]), slope_se(pooled["b"])))
expected = {
    "h2_a": h2["a"],
    "h2_b": h2["b"],
    "difference": difference,
    "ci_low": lower,
    "ci_high": upper,
    "within_run_difference": within,
    "p_value": p_value,
    "replicates": REPLICATES,
    "normal_ci_low": difference - 1.959963984540054 * se,
    "normal_ci_high": difference + 1.959963984540054 * se,
}
with open("compare_expected.json", "w") as f:
    json.dump(expected, f, indent=2)
    f.write("\n")
print(json.dumps(expected, indent=2))
