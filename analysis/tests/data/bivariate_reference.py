#!/usr/bin/env python3
"""Independent reference answers for the bivariate animal model (analysis/src/stats/animal/bivariate), by
dense REML in numpy.

Nothing here shares method with the Rust implementation, which goes through the canonical transformation
and the sparse mixed-model equations of one trait at a time. Here A is filled densely by the tabular method
(animal_reference.py's), and the likelihood is written on the full covariance of both traits' records,

    V = G₀ ⊗ Z A Z' + R₀ ⊗ I,   X̃ = I₂ ⊗ X,
    ℓ = −½ (log|V| + log|X̃'V⁻¹X̃| + y'Py + 2(N − p) log 2π),

evaluated by rotating V with the eigenvectors of Z A Z' (one 2 × 2 block per eigenvalue; checked against
the Cholesky factor of the whole V at the points written) and maximised over the six covariance parameters (Cholesky factors of G₀ and R₀, G₀'s allowed to be singular)
by scipy's L-BFGS-B from several starts and polished by Nelder–Mead. The profile likelihood of r_G holds
G₀ = [[g₁², r g₁g₂], [r g₁g₂, g₂²]] and maximises over the other five parameters; the interval's ends are
scipy's brentq roots of 2 (ℓ̂ − ℓ_P(r)) = χ²₁(0.95), or ±1 when ℓ_P(±1) (G₀ of rank one) is within it.

For each case it writes bivariate_<case>_pedigree.csv (id,sire,dam; empty = unknown),
bivariate_<case>_records.csv (id,generation,run,y1,y2: animals of the pedigree without a row have no
records) and, for all cases, bivariate_expected.json, which analysis/tests/bivariate_numpy.rs reads (so the
Rust test needs no Python).

Reproduce (from this directory, in the venv of animal_reference.py):

    /root/.cache/heredity/reml-venv/bin/python bivariate_reference.py
"""
import json

import numpy as np
import scipy
from scipy import linalg, optimize

from animal_reference import CHI2_1_95, design, tabular_a, tournament_pedigree


def covariance(l):
    """A 2 × 2 covariance from the three entries of its lower Cholesky factor."""
    L = np.array([[l[0], 0.0], [l[1], l[2]]])
    return L @ L.T


class Bivariate:
    def __init__(self, K, X, y1, y2):
        self.n = len(y1)
        self.K = K
        self.Xt = np.kron(np.eye(2), X)
        self.y = np.concatenate([y1, y2])
        self.p = X.shape[1]
        self.eye = np.eye(self.n)
        # For the fast form: K = U diag(d) U', and the records and design rotated by U'.
        self.d, U = np.linalg.eigh(K)
        self.Y = np.column_stack([U.T @ y1, U.T @ y2])  # n × 2
        self.UX = U.T @ X  # n × p

    def loglik_direct(self, G, R):
        """ℓ on the full 2N × 2N V, by its Cholesky factor."""
        V = np.kron(G, self.K) + np.kron(R, self.eye)
        try:
            c = linalg.cho_factor(V, lower=True)
        except linalg.LinAlgError:
            return -np.inf
        logdet_v = 2.0 * np.log(np.diag(c[0])).sum()
        vix = linalg.cho_solve(c, self.Xt)
        viy = linalg.cho_solve(c, self.y)
        xvx = self.Xt.T @ vix
        sign, logdet_xvx = np.linalg.slogdet(xvx)
        b = np.linalg.solve(xvx, self.Xt.T @ viy)
        ypy = self.y @ viy - (self.Xt.T @ viy) @ b
        df = 2 * (self.n - self.p)
        return -0.5 * (logdet_v + logdet_xvx + ypy + df * np.log(2 * np.pi))

    def loglik(self, G, R):
        """The same ℓ with V rotated by I₂ ⊗ U': one 2 × 2 block G d_i + R per eigenvalue of K."""
        B = self.d[:, None, None] * G[None, :, :] + R[None, :, :]  # n × 2 × 2
        det = B[:, 0, 0] * B[:, 1, 1] - B[:, 0, 1] * B[:, 1, 0]
        if np.any(det <= 0) or np.any(B[:, 0, 0] <= 0):
            return -np.inf
        inv = np.empty_like(B)
        inv[:, 0, 0] = B[:, 1, 1] / det
        inv[:, 1, 1] = B[:, 0, 0] / det
        inv[:, 0, 1] = inv[:, 1, 0] = -B[:, 0, 1] / det
        logdet_v = np.log(det).sum()
        p = self.p
        # X̃'V⁻¹X̃ (2p × 2p, trait-major) and X̃'V⁻¹y, y'V⁻¹y.
        xvx = np.empty((2 * p, 2 * p))
        xvy = np.empty(2 * p)
        for a in range(2):
            for b in range(2):
                xvx[a * p:(a + 1) * p, b * p:(b + 1) * p] = self.UX.T @ (inv[:, a, b][:, None] * self.UX)
            xvy[a * p:(a + 1) * p] = self.UX.T @ (inv[:, a, 0] * self.Y[:, 0] + inv[:, a, 1] * self.Y[:, 1])
        yvy = np.einsum("i,ij,ij->", np.ones(self.n), self.Y, np.einsum("ijk,ik->ij", inv, self.Y))
        sign, logdet_xvx = np.linalg.slogdet(xvx)
        ypy = yvy - xvy @ np.linalg.solve(xvx, xvy)
        df = 2 * (self.n - self.p)
        return -0.5 * (logdet_v + logdet_xvx + ypy + df * np.log(2 * np.pi))

    def of_theta(self, t):
        """θ = (G₀'s Cholesky, R₀'s Cholesky with log diagonal)."""
        G = covariance(t[0:3])
        R = covariance([np.exp(t[3]), t[4], np.exp(t[5])])
        return G, R

    def fit(self, starts):
        best = None
        for s in starts:
            r = optimize.minimize(
                lambda t: -self.loglik(*self.of_theta(t)),
                s,
                method="L-BFGS-B",
                options={"ftol": 1e-15, "gtol": 1e-9, "maxiter": 2000},
            )
            if best is None or r.fun < best.fun:
                best = r
        polish = optimize.minimize(
            lambda t: -self.loglik(*self.of_theta(t)),
            best.x,
            method="Nelder-Mead",
            options={"xatol": 1e-10, "fatol": 1e-12, "maxiter": 20000, "maxfev": 40000},
        )
        t = polish.x if polish.fun <= best.fun else best.x
        return self.of_theta(t), -min(polish.fun, best.fun), [r.fun for r in [best, polish]]

    def profile(self, r, start):
        """ℓ_P(r): G₀ = D C(r) D, maximised over log g₁, log g₂ and R₀ (five parameters)."""
        def unpack(t):
            g = np.exp(t[0:2])
            G = np.array([[g[0] ** 2, r * g[0] * g[1]], [r * g[0] * g[1], g[1] ** 2]])
            R = covariance([np.exp(t[2]), t[3], np.exp(t[4])])
            return G, R

        f = lambda t: -self.loglik(*unpack(t))
        best = None
        for s in start:
            res = optimize.minimize(f, s, method="L-BFGS-B", options={"ftol": 1e-15, "gtol": 1e-9, "maxiter": 2000})
            res2 = optimize.minimize(
                f, res.x, method="Nelder-Mead", options={"xatol": 1e-9, "fatol": 1e-11, "maxiter": 20000}
            )
            for cand in (res, res2):
                if best is None or cand.fun < best.fun:
                    best = cand
        return -best.fun, best.x


def theta_from(G, R):
    """The five profile parameters of a (G₀, R₀) (G₀ with positive variances)."""
    L = np.linalg.cholesky(R)
    return np.array([0.5 * np.log(G[0, 0]), 0.5 * np.log(G[1, 1]), np.log(L[0, 0]), L[1, 0], np.log(L[1, 1])])


def write_case(name, rows, G_true, R_true, missing, rng, pooled):
    ids = [r[0] for r in rows]
    sire = {r[0]: r[1] for r in rows}
    dam = {r[0]: r[2] for r in rows}
    gen = {r[0]: r[3] for r in rows}
    run = {r[0]: r[4] for r in rows}
    A = tabular_a(ids, sire, dam)
    # Breeding values with covariance G₀ ⊗ A by Cholesky factors, residuals with R₀ ⊗ I.
    n_all = len(ids)
    LA = np.linalg.cholesky(A)
    LG = np.linalg.cholesky(G_true)
    LR = np.linalg.cholesky(R_true)
    a = LA @ rng.normal(size=(n_all, 2)) @ LG.T
    e = rng.normal(size=(n_all, 2)) @ LR.T
    recorded = [k for k in range(n_all) if rng.random() >= missing]
    g = np.array([gen[ids[k]] for k in recorded])
    rr = np.array([run[ids[k]] for k in recorded])
    fixed = np.column_stack([10.0 + 0.3 * g + 0.5 * rr, -4.0 + 0.1 * g * g - 0.2 * rr])
    Y = fixed + a[recorded] + e[recorded]
    X = design(g, rr, pooled)
    K = A[np.ix_(recorded, recorded)]
    model = Bivariate(K, X, Y[:, 0], Y[:, 1])
    v = Y.var(axis=0)
    starts = [
        [np.sqrt(0.5 * v[0]), 0.0, np.sqrt(0.5 * v[1]), np.log(np.sqrt(0.5 * v[0])), 0.0, np.log(np.sqrt(0.5 * v[1]))],
        [np.sqrt(0.3 * v[0]), 0.2 * np.sqrt(v[1]), np.sqrt(0.2 * v[1]), np.log(np.sqrt(0.7 * v[0])), 0.1, np.log(np.sqrt(0.6 * v[1]))],
        [np.sqrt(0.7 * v[0]), -0.2 * np.sqrt(v[1]), np.sqrt(0.4 * v[1]), np.log(np.sqrt(0.3 * v[0])), -0.1, np.log(np.sqrt(0.4 * v[1]))],
    ]
    (G, R), lmax, _ = model.fit(starts)
    r_hat = G[0, 1] / np.sqrt(G[0, 0] * G[1, 1])
    cutoff = lmax - 0.5 * CHI2_1_95
    t_hat = theta_from(G, R)
    cache = {}

    def lp(r):
        if r not in cache:
            near = sorted(cache.items(), key=lambda kv: abs(kv[0] - r))[:1]
            starts = [t_hat] + [kv[1][1] for kv in near]
            cache[r] = model.profile(r, starts)
        return cache[r][0]

    def end_value(sign):
        """ℓ_P(±1): G₀ = g g' with g = (e^{u₁}, ±e^{u₂})."""
        def unpack(t):
            gv = np.array([np.exp(t[0]), sign * np.exp(t[1])])
            return np.outer(gv, gv), covariance([np.exp(t[2]), t[3], np.exp(t[4])])

        f = lambda t: -model.loglik(*unpack(t))
        best = None
        for s in [t_hat, t_hat + np.array([0.3, -0.3, 0, 0, 0]), t_hat + np.array([-0.5, 0.2, 0.1, 0, -0.1])]:
            res = optimize.minimize(f, s, method="L-BFGS-B", options={"ftol": 1e-15, "gtol": 1e-9, "maxiter": 2000})
            res = optimize.minimize(f, res.x, method="Nelder-Mead", options={"xatol": 1e-9, "fatol": 1e-11, "maxiter": 20000})
            if best is None or res.fun < best.fun:
                best = res
        return -best.fun

    ends = {}
    for sign in (-1.0, 1.0):
        l_end = end_value(sign)
        if l_end >= cutoff:
            ends[sign] = (sign, True, l_end)
        else:
            root = optimize.brentq(lambda r: lp(r) - cutoff, r_hat, sign * (1 - 1e-9), xtol=1e-7)
            ends[sign] = (root, False, l_end)
    for r in (ends[-1.0][0], ends[1.0][0]):
        if abs(r) < 1:
            assert abs(lp(r) - cutoff) < 1e-5, (r, lp(r), cutoff)
    # The likelihood point by point, at the truth and at two other pairs.
    sd = np.sqrt(v)
    points = [
        (G_true, R_true),
        (np.array([[0.4, 0.1], [0.1, 0.3]]) * np.outer(sd, sd), np.array([[0.6, -0.2], [-0.2, 0.7]]) * np.outer(sd, sd)),
        (G, R),
    ]
    for Gp, Rp in points:
        direct, fast = model.loglik_direct(Gp, Rp), model.loglik(Gp, Rp)
        assert abs(direct - fast) < 1e-8 * abs(direct), (direct, fast)
    with open(f"bivariate_{name}_pedigree.csv", "w") as f:
        f.write("id,sire,dam\n")
        for i in ids:
            f.write(f"{i},{'' if sire[i] is None else sire[i]},{'' if dam[i] is None else dam[i]}\n")
    with open(f"bivariate_{name}_records.csv", "w") as f:
        f.write("id,generation,run,y1,y2\n")
        for k, (y1, y2) in zip(recorded, Y):
            f.write(f"{ids[k]},{gen[ids[k]]},{run[ids[k]]},{float(y1)!r},{float(y2)!r}\n")
    result = {
        "animals": n_all,
        "records": len(recorded),
        "fixed_effects": X.shape[1],
        "pooled": pooled,
        "genetic": G.tolist(),
        "residual": R.tolist(),
        "r_g": float(r_hat),
        "log_likelihood": float(lmax),
        "interval": [float(ends[-1.0][0]), float(ends[1.0][0])],
        "reaches_minus_one": ends[-1.0][1],
        "reaches_one": ends[1.0][1],
        "log_likelihood_at_one": float(ends[1.0][2]),
        "log_likelihood_at": [[np.asarray(Gp).tolist(), np.asarray(Rp).tolist(), float(model.loglik(Gp, Rp))] for Gp, Rp in points],
        "true_genetic": G_true.tolist(),
        "true_residual": R_true.tolist(),
    }
    print(name, json.dumps({k: v for k, v in result.items() if k != "log_likelihood_at"}))
    return result


def main():
    rng = np.random.default_rng(20270207)
    cases = {
        "moderate": write_case(
            "moderate",
            tournament_pedigree(rng, 4, 60, 2, 1),
            np.array([[0.5, 0.5 * np.sqrt(0.5 * 0.35)], [0.5 * np.sqrt(0.5 * 0.35), 0.35]]),
            np.array([[0.5, 0.3 * np.sqrt(0.5 * 0.65)], [0.3 * np.sqrt(0.5 * 0.65), 0.65]]),
            0.05,
            rng,
            pooled=True,
        ),
        "high": write_case(
            "high",
            tournament_pedigree(rng, 5, 80, 1, 1001),
            np.array([[0.6, 0.95 * np.sqrt(0.6 * 2.0)], [0.95 * np.sqrt(0.6 * 2.0), 2.0]]),
            np.array([[0.4, -0.2 * np.sqrt(0.4 * 2.0)], [-0.2 * np.sqrt(0.4 * 2.0), 2.0]]),
            0.03,
            rng,
            pooled=False,
        ),
    }
    cases["numpy_version"] = np.__version__
    cases["scipy_version"] = scipy.__version__
    with open("bivariate_expected.json", "w") as f:
        json.dump(cases, f, indent=1)
        f.write("\n")


if __name__ == "__main__":
    main()
