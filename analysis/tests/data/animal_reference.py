#!/usr/bin/env python3
"""Independent reference answers for the animal model (analysis/src/stats/animal), by dense REML in numpy.

Nothing here shares code or method with the Rust implementation: A is filled densely by the tabular method
(A_ii = 1 + A_sd / 2, A_ij = (A_js + A_jd) / 2), never inverted by Henderson's rules; the likelihood is written
on V = σ²_A Z A Z' + σ²_E I, not on the mixed-model equations:

    ℓ = −½ (log|V| + log|X'V⁻¹X| + y'Py + (N − p) log 2π),   P = V⁻¹ − V⁻¹X (X'V⁻¹X)⁻¹ X'V⁻¹,

and it is maximised over (σ²_A, σ²_E) by scipy's L-BFGS-B, then over h² with σ²_P profiled out by scipy's
bounded Brent, and the two are checked against each other.

For each case it writes animal_<case>_pedigree.csv (id,sire,dam; empty = unknown), animal_<case>_records.csv
(id,generation,run,value: animals of the pedigree without a row have no record) and, for all cases,
animal_expected.json, which analysis/tests/animal_numpy.rs reads (so the Rust test needs no Python).

Reproduce (from this directory, in a venv with numpy and scipy):

    python3 -m venv /root/.cache/heredity/reml-venv
    /root/.cache/heredity/reml-venv/bin/pip install numpy scipy
    /root/.cache/heredity/reml-venv/bin/python animal_reference.py
"""
import json

import numpy as np
import scipy
from scipy import linalg, optimize

CHI2_1_95 = 3.841458820694124
GRID = [0.0, 0.05, 0.2, 0.35, 0.5, 0.65, 0.8, 0.95]


def tournament_pedigree(rng, generations, size, runs, first_id, fitness_sd=1.0):
    """Our structure: generation 0 has no parents, each later child has two distinct parents, each the winner
    of a size-2 tournament on a random fitness of the previous generation (the master's selection)."""
    rows = []  # (id, sire, dam, generation, run)
    next_id = first_id
    for run in range(runs):
        previous = []
        for g in range(generations):
            current = []
            fitness = rng.normal(0.0, fitness_sd, len(previous)) if previous else None
            for _ in range(size):
                if g == 0:
                    sire = dam = None
                else:
                    def winner(exclude):
                        pool = [k for k in range(len(previous)) if k != exclude]
                        a, b = rng.choice(pool, 2, replace=False)
                        return a if fitness[a] >= fitness[b] else b

                    s = winner(None)
                    d = winner(s)
                    sire, dam = previous[s], previous[d]
                rows.append((next_id, sire, dam, g, run))
                current.append(next_id)
                next_id += 1
            previous = current
    return rows


def inbred_pedigree(rng):
    """A small, deeply inbred pedigree: selfing, full-sib and parent-offspring matings, one-parent animals."""
    rows = [(1, None, None, 0, 0), (2, None, None, 0, 0), (3, None, None, 0, 0), (4, None, None, 0, 0)]
    next_id = 5
    previous = [1, 2, 3, 4]
    for g in range(1, 9):
        current = []
        for k in range(18):
            u = rng.random()
            if u < 0.15:
                p = int(rng.choice(previous))
                sire, dam = p, p  # selfing
            elif u < 0.25:
                sire, dam = int(rng.choice(previous)), None  # one parent known
            elif u < 0.35 and g >= 2:
                sire = int(rng.choice(previous))
                dam = int(rng.choice(older))  # across generations
            else:
                sire, dam = (int(v) for v in rng.choice(previous[:6], 2, replace=False))
            rows.append((next_id, sire, dam, g, 0))
            current.append(next_id)
            next_id += 1
        older = previous
        previous = current
    return rows


def tabular_a(order, sire, dam):
    """Dense A by the tabular method, animals in `order` (parents first)."""
    n = len(order)
    index = {a: k for k, a in enumerate(order)}
    A = np.zeros((n, n))
    for i, a in enumerate(order):
        s = index.get(sire[a]) if sire[a] is not None else None
        d = index.get(dam[a]) if dam[a] is not None else None
        row = np.zeros(i)
        if s is not None:
            row += 0.5 * A[s, :i]
        if d is not None:
            row += 0.5 * A[d, :i]
        A[i, :i] = row
        A[:i, i] = row
        A[i, i] = 1.0 + (0.5 * A[s, d] if s is not None and d is not None else 0.0)
    return A


def design(generation, run, pooled):
    """Intercept and indicators of every level but the first of generation (and run), as the Rust side."""
    cols = [np.ones(len(generation))]
    for factor in [generation] + ([run] if pooled else []):
        for level in sorted(set(factor))[1:]:
            cols.append((factor == level).astype(float))
    X = np.column_stack(cols)
    assert np.linalg.matrix_rank(X) == X.shape[1]
    return X


class Reml:
    def __init__(self, K, X, y):
        self.K, self.X, self.y = K, X, y
        self.n, self.p = X.shape

    def loglik(self, s2a, s2e):
        V = s2a * self.K + s2e * np.eye(self.n)
        c = linalg.cho_factor(V, lower=True)
        logdet_v = 2.0 * np.log(np.diag(c[0])).sum()
        vix = linalg.cho_solve(c, self.X)
        viy = linalg.cho_solve(c, self.y)
        xvx = self.X.T @ vix
        logdet_xvx = np.linalg.slogdet(xvx)[1]
        b = np.linalg.solve(xvx, self.X.T @ viy)
        ypy = self.y @ viy - (self.X.T @ viy) @ b
        return -0.5 * (logdet_v + logdet_xvx + ypy + (self.n - self.p) * np.log(2 * np.pi))

    def profile(self, h2):
        """ℓ(h²) with σ²_P at its maximum: V = σ²_P H, σ̂²_P = y'P_H y / (N − p)."""
        H = h2 * self.K + (1.0 - h2) * np.eye(self.n)
        c = linalg.cho_factor(H, lower=True)
        logdet_h = 2.0 * np.log(np.diag(c[0])).sum()
        hix = linalg.cho_solve(c, self.X)
        hiy = linalg.cho_solve(c, self.y)
        xhx = self.X.T @ hix
        ypy = self.y @ hiy - (self.X.T @ hiy) @ np.linalg.solve(xhx, self.X.T @ hiy)
        df = self.n - self.p
        s2p = ypy / df
        l = -0.5 * (df * np.log(s2p) + logdet_h + np.linalg.slogdet(xhx)[1] + df + df * np.log(2 * np.pi))
        return l, s2p


def fit(reml):
    var = reml.y.var()
    # Two parameters, nothing profiled.
    two = optimize.minimize(
        lambda t: -reml.loglik(t[0], t[1]),
        x0=[0.5 * var, 0.5 * var],
        method="L-BFGS-B",
        bounds=[(0.0, None), (1e-8 * var, None)],
        options={"ftol": 1e-15, "gtol": 1e-10, "maxiter": 500},
    )
    s2a2, s2e2 = two.x
    # One parameter, σ²_P profiled out.
    one = optimize.minimize_scalar(
        lambda h: -reml.profile(h)[0], bounds=(0.0, 0.999), method="bounded", options={"xatol": 1e-9}
    )
    h2 = one.x
    lmax, s2p = reml.profile(h2)
    for end in (0.0, 0.999):
        if reml.profile(end)[0] >= lmax:
            h2, (lmax, s2p) = end, reml.profile(end)
    assert abs(h2 - s2a2 / (s2a2 + s2e2)) < 2e-3, (h2, s2a2 / (s2a2 + s2e2))
    assert abs(lmax - reml.loglik(h2 * s2p, (1 - h2) * s2p)) < 1e-8
    assert lmax >= -two.fun - 1e-7, (lmax, -two.fun)
    cutoff = lmax - 0.5 * CHI2_1_95
    g = lambda h: reml.profile(h)[0] - cutoff
    lower = optimize.brentq(g, 0.0, h2, xtol=1e-10) if h2 > 0 and g(0.0) < 0 else 0.0
    upper = optimize.brentq(g, h2, 0.999, xtol=1e-10) if g(0.999) < 0 else 1.0
    # SE two ways: the profile's curvature, and the 2x2 observed information of (σ²_A, σ²_E) by the delta
    # method; they agree in theory (the inverse of the profile information is the h² element of the inverse
    # full information).
    step = 1e-3
    curvature = (reml.profile(h2 + step)[0] - 2 * lmax + reml.profile(h2 - step)[0]) / step**2
    se_profile = float(np.sqrt(-1.0 / curvature))
    s2a, s2e = h2 * s2p, (1 - h2) * s2p
    e = 1e-4 * s2p
    f = lambda a, b: reml.loglik(a, b)
    haa = (f(s2a + e, s2e) - 2 * lmax + f(s2a - e, s2e)) / e**2
    hee = (f(s2a, s2e + e) - 2 * lmax + f(s2a, s2e - e)) / e**2
    hae = (f(s2a + e, s2e + e) - f(s2a + e, s2e - e) - f(s2a - e, s2e + e) + f(s2a - e, s2e - e)) / (4 * e**2)
    cov = np.linalg.inv(-np.array([[haa, hae], [hae, hee]]))
    grad = np.array([s2e, -s2a]) / (s2a + s2e) ** 2
    se_delta = float(np.sqrt(grad @ cov @ grad))
    assert abs(se_profile / se_delta - 1) < 0.01, (se_profile, se_delta)
    return {
        "h2": float(h2),
        "sigma2_a": float(s2a),
        "sigma2_e": float(s2e),
        "log_likelihood": float(lmax),
        "se_profile_curvature": se_profile,
        "se_delta_method": se_delta,
        "interval": [float(lower), float(upper)],
        "two_parameter_h2": float(s2a2 / (s2a2 + s2e2)),
        "two_parameter_sigma2_a": float(s2a2),
        "profile_at": [[h, float(reml.profile(h)[0])] for h in GRID],
    }


def write_case(name, rows, h2_true, generation_effect, missing, rng, pooled, shuffle):
    ids = [r[0] for r in rows]
    sire = {r[0]: r[1] for r in rows}
    dam = {r[0]: r[2] for r in rows}
    gen = {r[0]: r[3] for r in rows}
    run = {r[0]: r[4] for r in rows}
    A = tabular_a(ids, sire, dam)
    F = np.diag(A) - 1.0
    # Breeding values with covariance A (by its Cholesky factor, not by the pedigree), y = a + generation
    # effect + run effect + e.
    s2a, s2e = h2_true, 1.0 - h2_true
    a = np.linalg.cholesky(A) @ rng.normal(0.0, np.sqrt(s2a), len(ids))
    recorded = [k for k in range(len(ids)) if rng.random() >= missing]
    y = np.array(
        [10.0 + a[k] + generation_effect * gen[ids[k]] + 0.5 * run[ids[k]] + rng.normal(0.0, np.sqrt(s2e))
         for k in recorded]
    )
    g = np.array([gen[ids[k]] for k in recorded])
    r = np.array([run[ids[k]] for k in recorded])
    X = design(g, r, pooled)
    K = A[np.ix_(recorded, recorded)]
    result = fit(Reml(K, X, y))
    order = list(range(len(ids)))
    if shuffle:
        rng.shuffle(order)
    with open(f"animal_{name}_pedigree.csv", "w") as f:
        f.write("id,sire,dam\n")
        for k in order:
            i = ids[k]
            f.write(f"{i},{'' if sire[i] is None else sire[i]},{'' if dam[i] is None else dam[i]}\n")
    with open(f"animal_{name}_records.csv", "w") as f:
        f.write("id,generation,run,value\n")
        for k, v in zip(recorded, y):
            f.write(f"{ids[k]},{gen[ids[k]]},{run[ids[k]]},{float(v)!r}\n")
    sign, logdet_a = np.linalg.slogdet(A)
    assert sign > 0
    result.update(
        {
            "animals": len(ids),
            "records": len(recorded),
            "base_animals": sum(1 for i in ids if sire[i] is None and dam[i] is None),
            "fixed_effects": X.shape[1],
            "pooled": pooled,
            "log_det_a": float(logdet_a),
            "inbreeding_sum": float(F.sum()),
            "inbreeding_max": float(F.max()),
            "inbreeding": {str(i): float(F[k]) for k, i in enumerate(ids) if F[k] > 0} if len(ids) <= 200 else {},
        }
    )
    print(name, json.dumps({k: v for k, v in result.items() if k not in ("inbreeding", "profile_at")}))
    return result


def main():
    rng = np.random.default_rng(20270130)
    cases = {
        "inbred": write_case("inbred", inbred_pedigree(rng), 0.6, 0.3, 0.1, rng, pooled=False, shuffle=True),
        "runs": write_case(
            "runs", tournament_pedigree(rng, 6, 80, 2, 1), 0.35, -0.2, 0.04, rng, pooled=True, shuffle=False
        ),
        "large": write_case(
            "large", tournament_pedigree(rng, 20, 100, 1, 500_001), 0.5, 0.1, 0.03, rng, pooled=False, shuffle=False
        ),
    }
    cases["numpy_version"] = np.__version__
    cases["scipy_version"] = scipy.__version__
    with open("animal_expected.json", "w") as f:
        json.dump(cases, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
