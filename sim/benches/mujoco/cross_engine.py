"""Cross-engine bench: the same robots in MuJoCo as in heredity, read against each engine's own noise.

    sim/benches/mujoco/run.sh OUT        # exports the samples, runs both engines, prints this script's report

or, with the exports already in OUT (`cargo bench -p sim --bench fidelity -- --dump OUT/fidelity.tsv
--export-models OUT/fidelity`, likewise `heritability`), `python cross_engine.py OUT [--processes 2]
[--only agreement|heritability|choices|peer]`, with the python of tests/mujoco/venv.sh.

Sections:

- agreement: the fidelity gate's moving sample (four reference bodies under seven gaits, and the evolved
  fixture), MuJoCo (implicitfast, 1 ms, heredity's exact servo, elliptic friction cone) against heredity's
  default physics and its converged reference: Spearman's rho and the median speed ratio; each engine's own
  one-evaluation noise (rho against a step 0.01 % longer) and MuJoCo against itself at half its step; and the
  agreement corrected for both engines' noise (rho / sqrt(reliability x reliability), Spearman's correction).
- heritability: the heritability bench's first-generation fixture (generations 0 and 1 of 4 runs per
  encoding): h² of speed and balance (offspring on midparent) from MuJoCo's traits beside heredity's, with
  bootstrap intervals of the difference, and the tree - L-system difference under each engine.
- choices: the modelling choices changed one at a time on the moving sample (friction cone, servo, contact
  softness, self-collisions, friction), each as rho against heredity's reference.
- peer: MuJoCo as a MuJoCo user would run it (the model's position actuators, C stepping between control
  ticks) at Euler and implicitfast, 4, 2 and 1 ms, on the evolved robots of 20 modules or more: its rho
  against itself at 0.25 ms and its CPU seconds per 30-s evaluation beside heredity's default.

MuJoCo's results are cached in OUT/mujoco-cache.tsv by robot and configuration.
"""

import argparse
import csv
import math
import multiprocessing
import os
import pathlib
import sys

import numpy as np

sys.path.insert(0, str(pathlib.Path(__file__).parent))
from mujoco_eval import Config, evaluate  # noqa: E402

MOVING = 0.5  # cm/s at the reference, as the fidelity gate's relative error
PRIMARY = Config()
NUDGE = 1.0001
BOOTSTRAP = 2000


def stem(name):
    return name.replace("/", "-")


def ranks(x):
    x = np.asarray(x, dtype=float)
    order = np.argsort(x, kind="mergesort")
    r = np.empty(len(x))
    r[order] = np.arange(len(x))
    # average ties
    for v in np.unique(x):
        idx = np.where(x == v)[0]
        if len(idx) > 1:
            r[idx] = r[idx].mean()
    return r


def spearman(a, b):
    a, b = np.asarray(a, float), np.asarray(b, float)
    ok = np.isfinite(a) & np.isfinite(b)
    if ok.sum() < 3:
        return math.nan
    return float(np.corrcoef(ranks(a[ok]), ranks(b[ok]))[0, 1])


def corrected(rho, reliability_a, reliability_b):
    return rho / math.sqrt(reliability_a * reliability_b)


class Cache:
    def __init__(self, path):
        self.path = path
        self.values = {}
        if path.exists():
            for row in csv.reader(open(path), delimiter="\t"):
                if len(row) == 5:
                    self.values[(row[0], row[1])] = tuple(float(x) for x in row[2:])

    def missing(self, jobs):
        return [(s, c) for s, c in jobs if (s, c.label()) not in self.values]

    def add(self, results):
        with open(self.path, "a") as f:
            for (s, c), r in results:
                self.values[(s, c.label())] = r
                f.write(f"{s}\t{c.label()}\t{r[0]!r}\t{r[1]!r}\t{r[2]!r}\n")

    def get(self, s, c, k=0):
        return self.values[(s, c.label())][k]


def _job(args):
    folder, s, c = args
    try:
        r = evaluate(str(folder / f"{s}.xml"), str(folder / f"{s}.gait.csv"), c)
    except Exception as e:  # a model MuJoCo refuses is a failed evaluation, named
        print(f"  {s}: {e}", file=sys.stderr)
        r = (math.nan, math.nan, math.nan)
    return (s, c), r


def run_all(cache, folder, jobs, processes):
    todo = cache.missing(jobs)
    if not todo:
        return
    print(f"  (MuJoCo: {len(todo)} evaluations on {processes} processes)", flush=True)
    with multiprocessing.Pool(processes) as pool:
        batch = []
        for n, out in enumerate(pool.imap_unordered(_job, [(folder, s, c) for s, c in todo], chunksize=2), 1):
            batch.append(out)
            if len(batch) >= 20 or n == len(todo):
                cache.add(batch)
                batch = []


def nudged(c):
    return Config(**{**c.__dict__, "timestep": c.timestep * NUDGE})


def halved(c):
    return Config(**{**c.__dict__, "timestep": c.timestep / 2})


def read_tsv(path):
    with open(path) as f:
        return list(csv.DictReader(f, delimiter="\t"))


def moving_sample(out):
    rows = [r for r in read_tsv(out / "fidelity.tsv") if r["group"] in ("Gait", "EvolvedTree", "EvolvedLSystem")]
    for r in rows:
        r["stem"] = stem(r["name"])
        ref = [float(r["reference"])] + [float(v) for k, v in r.items() if k.startswith("reference_nudged_")]
        r["reference_mean"] = float(np.mean(ref))
    return rows


def agreement(out, cache, processes, every):
    del every  # the whole sample: the figure the target is on
    rows = moving_sample(out)
    folder = out / "fidelity"
    configs = [PRIMARY, nudged(PRIMARY), halved(PRIMARY)]
    run_all(cache, folder, [(r["stem"], c) for r in rows for c in configs], processes)
    mj = np.array([cache.get(r["stem"], PRIMARY) for r in rows])
    mj_n = np.array([cache.get(r["stem"], configs[1]) for r in rows])
    mj_h = np.array([cache.get(r["stem"], configs[2]) for r in rows])
    ours = np.array([float(r["candidate"]) for r in rows])
    ours_n = np.array([float(r["candidate_nudged"]) for r in rows])
    ref = np.array([float(r["reference"]) for r in rows])
    ref_mean = np.array([r["reference_mean"] for r in rows])
    ref_n = np.array([float(r.get("reference_nudged_1", "nan")) for r in rows])
    print(f"agreement: {len(rows)} robots of the moving sample; MuJoCo {PRIMARY.label()}")
    for label, pick in [("all", slice(None)), ("gaits", np.array([r["group"] == "Gait" for r in rows])),
                        ("evolved", np.array([r["group"] != "Gait" for r in rows]))]:
        m, o, rf, rm = mj[pick], ours[pick], ref[pick], ref_mean[pick]
        rel_mj = spearman(m, mj_n[pick])
        rel_ours = spearman(o, ours_n[pick])
        rel_ref = spearman(rf, ref_n[pick])
        # The mean of two reference evaluations is more reliable than one (Spearman-Brown).
        rel_ref_mean = 2 * rel_ref / (1 + rel_ref)
        rho_ours = spearman(m, o)
        rho_ref = spearman(m, rm)
        moving = np.isfinite(m) & (rm > MOVING)
        print(f"  {label} ({int(np.sum(np.ones(len(m))))} robots):")
        print(f"    rho MuJoCo vs heredity default {rho_ours:.3f}, vs heredity's reference (mean of 2) {rho_ref:.3f}; "
              f"heredity default vs its reference {spearman(o, rm):.3f}")
        print(f"    median speed ratio MuJoCo / heredity reference {np.median(m[moving] / rm[moving]):.3f}, "
              f"/ heredity default {np.median(m[moving] / o[moving]):.3f} ({int(moving.sum())} robots faster than {MOVING} cm/s)")
        print(f"    own noise (rho against a step 0.01 % longer): MuJoCo {rel_mj:.3f}, heredity default {rel_ours:.3f}, "
              f"heredity reference {rel_ref:.3f} (mean of 2: {rel_ref_mean:.3f}); MuJoCo vs itself at half its step "
              f"{spearman(m, mj_h[pick]):.3f}")
        print(f"    noise-corrected: MuJoCo vs heredity reference {corrected(rho_ref, rel_mj, rel_ref_mean):.3f}, "
              f"vs heredity default {corrected(rho_ours, rel_mj, rel_ours):.3f}")


def slope(mid, child):
    mx, my = mid.mean(), child.mean()
    return float(((mid - mx) * (child - my)).sum() / ((mid - mx) ** 2).sum())


def pairs_of(rows, values):
    index = {(r["run"], r["id"]): i for i, r in enumerate(rows)}
    out = []
    for i, r in enumerate(rows):
        parents = [p for p in r["parents"].split(",") if p]
        if not parents:
            continue
        idx = [index.get((r["run"], p)) for p in parents]
        if any(j is None for j in idx):
            continue
        if all(all(np.isfinite(v[k]) for v in values) for k in [i] + idx):
            out.append((i, idx))
    return out


def h2(pairs, v, sample):
    mid = np.array([np.mean([v[p] for p in pairs[k][1]]) for k in sample])
    child = np.array([v[pairs[k][0]] for k in sample])
    return slope(mid, child)


def heritability(out, cache, processes, every):
    del every  # every pair: h² needs them all
    rows = read_tsv(out / "heritability.tsv")
    for r in rows:
        r["stem"] = stem(f"{r['encoding']}/{r['run']}/{r['id']}")
    folder = out / "heritability"
    run_all(cache, folder, [(r["stem"], c) for r in rows for c in (PRIMARY, nudged(PRIMARY))], processes)
    rng = np.random.default_rng(1)
    print(f"heritability: first generation, MuJoCo {PRIMARY.label()}")
    by_encoding = {}
    for encoding in ("tree", "lsystem"):
        sub = [r for r in rows if r["encoding"] == encoding]
        if not sub:
            continue
        for trait, k in (("speed", 0), ("balance", 1)):
            mj = np.array([cache.get(r["stem"], PRIMARY, k) for r in sub])
            mj_n = np.array([cache.get(r["stem"], nudged(PRIMARY), k) for r in sub])
            ours = np.array([float(r[f"candidate_{trait}"]) for r in sub])
            ref = np.array([float(r[f"reference_{trait}"]) for r in sub])
            pairs = pairs_of(sub, [mj, ours, ref])
            all_ = np.arange(len(pairs))
            boot = [rng.integers(0, len(pairs), len(pairs)) for _ in range(BOOTSTRAP)]
            est = {name: h2(pairs, v, all_) for name, v in (("mujoco", mj), ("default", ours), ("reference", ref))}
            diff = [h2(pairs, mj, b) - h2(pairs, ours, b) for b in boot]
            diff_ref = [h2(pairs, mj, b) - h2(pairs, ref, b) for b in boot]
            lo, hi = np.percentile(diff, [2.5, 97.5])
            lo_r, hi_r = np.percentile(diff_ref, [2.5, 97.5])
            print(f"  {encoding:<8} {trait:<8} h² MuJoCo {est['mujoco']:.3f}, heredity default {est['default']:.3f}, "
                  f"reference {est['reference']:.3f}; MuJoCo - default {est['mujoco'] - est['default']:+.3f} "
                  f"(95 % {lo:+.3f} to {hi:+.3f}), MuJoCo - reference {est['mujoco'] - est['reference']:+.3f} "
                  f"({lo_r:+.3f} to {hi_r:+.3f}); {len(pairs)} pairs; rho MuJoCo vs default {spearman(mj, ours):.3f}, "
                  f"MuJoCo vs itself nudged {spearman(mj, mj_n):.3f}")
            if trait == "speed":
                # Speed is strongly right-skewed (most random robots barely move), so the slope on the raw
                # scale rests on a few fast robots; on log(speed + 0.01 cm/s) every pair weighs alike.
                log = {name: h2(pairs, np.log(v + 0.01), all_) for name, v in (("mujoco", mj), ("default", ours), ("reference", ref))}
                print(f"  {encoding:<8} log speed h² MuJoCo {log['mujoco']:.3f}, heredity default {log['default']:.3f}, "
                      f"reference {log['reference']:.3f}; slow robots (under 0.1 cm/s under heredity) go "
                      f"{np.median(mj[ours < 0.1] / ours[ours < 0.1]):.2f}x as fast under MuJoCo, the others "
                      f"{np.median(mj[ours >= 0.1] / ours[ours >= 0.1]):.2f}x")
            by_encoding[(encoding, trait)] = (pairs, {"mujoco": mj, "default": ours, "reference": ref})
    for trait in ("speed", "balance"):
        if ("tree", trait) not in by_encoding or ("lsystem", trait) not in by_encoding:
            continue
        (pt, vt), (pl, vl) = by_encoding[("tree", trait)], by_encoding[("lsystem", trait)]
        for engine in ("mujoco", "default", "reference"):
            d = h2(pt, vt[engine], np.arange(len(pt))) - h2(pl, vl[engine], np.arange(len(pl)))
            boot = [h2(pt, vt[engine], rng.integers(0, len(pt), len(pt))) - h2(pl, vl[engine], rng.integers(0, len(pl), len(pl)))
                    for _ in range(BOOTSTRAP)]
            lo, hi = np.percentile(boot, [2.5, 97.5])
            share = float(np.mean(np.array(boot) > 0))
            print(f"  tree - L-system h² of {trait} under {engine:<9} {d:+.3f} (95 % {lo:+.3f} to {hi:+.3f}; "
                  f"above 0 in {100 * share:.0f} % of resamples)")


def choices(out, cache, processes, every):
    rows = moving_sample(out)
    rows = [r for r in rows if r["group"] == "Gait"] + [r for r in rows if r["group"] != "Gait"][::every]
    folder = out / "fidelity"
    variants = [
        ("as exported", PRIMARY),
        ("pyramidal friction cone (MuJoCo's default)", Config(cone="pyramidal")),
        ("position actuator (no torque-speed line)", Config(servo="position")),
        ("softer contacts (solref 0.04 1)", Config(solref=(0.04, 1.0))),
        ("no self-collisions", Config(self_collisions=False)),
        ("friction 0.8", Config(friction=0.8)),
    ]
    run_all(cache, folder, [(r["stem"], c) for r in rows for _, c in variants], processes)
    ref = np.array([r["reference_mean"] for r in rows])
    print(f"choices: one modelling choice of MuJoCo changed at a time, on {len(rows)} robots of the moving sample")
    for label, c in variants:
        m = np.array([cache.get(r["stem"], c) for r in rows])
        moving = np.isfinite(m) & (ref > MOVING)
        print(f"  {label:<46} rho vs heredity reference {spearman(m, ref):.3f}, median ratio "
              f"{np.median(m[moving] / ref[moving]):.3f}, failed {int(np.sum(~np.isfinite(m)))}")


def peer(out, cache, processes, every):
    rows = [r for r in read_tsv(out / "fidelity.tsv") if r["group"] in ("EvolvedTree", "EvolvedLSystem")]
    modules = {}
    for r in rows:
        r["stem"] = stem(r["name"])
        xml = (out / "fidelity" / f"{r['stem']}.xml").read_text()
        modules[r["stem"]] = xml.count("<geom name=\"m") - xml.count("_servo\"")
    big = [r for r in rows if modules[r["stem"]] >= 20][:: every]
    fine = Config(servo="position", timestep=0.00025)
    # 4 ms too: the coarsest step that still resolves a 60-Hz control tick, to find where MuJoCo stops converging.
    settings = [Config(servo="position", integrator=i, timestep=t) for i in ("euler", "implicitfast") for t in (0.004, 0.002, 0.001)]
    # One process: CPU seconds per evaluation on one core, as heredity's are measured.
    run_all(cache, out / "fidelity", [(r["stem"], c) for r in big for c in [fine] + settings], 1)
    f = np.array([cache.get(r["stem"], fine) for r in big])
    ours = np.array([float(r["candidate"]) for r in big])
    ref = np.array([r["reference_mean"] for r in moving_sample(out) if r["stem"] in {b["stem"] for b in big}])
    ours_cpu = np.array([float(r.get("candidate_cpu_s", "nan")) for r in big])
    print(f"peer: {len(big)} evolved robots of 20 modules or more (median {np.median([modules[r['stem']] for r in big]):.0f}); "
          f"MuJoCo with position actuators, C stepping between control ticks, one process")
    # Convergence two ways, each with the sampling error over these robots (95 % bootstrap intervals over
    # robots, and of each setting's figure minus heredity's on the same resamples): rho of speed against a
    # fine step (chaos caps it for both engines), and the median relative speed error of robots faster than
    # 0.5 cm/s there (heredity's against one reference evaluation, as MuJoCo's is against one fine run).
    rng = np.random.default_rng(3)
    boot = [rng.integers(0, len(big), len(big)) for _ in range(BOOTSTRAP)]
    ref_one = np.array([float(r["reference"]) for r in big])

    def error(v, r):
        ok = (r > MOVING) & np.isfinite(v)
        return float(np.median(np.abs(v[ok] - r[ok]) / r[ok]))

    def convergence(v, r):
        return (spearman(v, r), error(v, r)), np.array([(spearman(v[b], r[b]), error(v[b], r[b])) for b in boot])

    def interval(x):
        lo, hi = np.nanpercentile(x, [2.5, 97.5])
        return f"{lo:.3f} to {hi:.3f}"

    (ours_rho, ours_err), ours_boot = convergence(ours, ref)
    ours_err = error(ours, ref_one)
    ours_boot[:, 1] = [error(ours[b], ref_one[b]) for b in boot]
    print(f"  heredity default: rho vs its reference {ours_rho:.3f} ({interval(ours_boot[:, 0])}), speed error "
          f"{ours_err:.3f} ({interval(ours_boot[:, 1])}), {np.nanmedian(ours_cpu):.3f} CPU s per evaluation (median)")
    for c in settings:
        m = np.array([cache.get(r["stem"], c) for r in big])
        cpu = np.array([cache.get(r["stem"], c, 2) for r in big])
        (rho, err), theirs = convergence(m, f)
        d = theirs - ours_boot
        print(f"  MuJoCo {c.label():<36} vs itself at 0.25 ms: rho {rho:.3f} ({interval(theirs[:, 0])}; minus heredity's "
              f"{rho - ours_rho:+.3f}, {interval(d[:, 0])}), speed error {err:.3f} ({interval(theirs[:, 1])}; minus "
              f"heredity's {err - ours_err:+.3f}, {interval(d[:, 1])}); {np.nanmedian(cpu):.3f} CPU s per evaluation "
              f"(median), {np.nanmedian(cpu / ours_cpu):.2f}x heredity's, failed {int(np.isnan(m).sum())}")


def main():
    p = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    p.add_argument("out", type=pathlib.Path)
    p.add_argument("--processes", type=int, default=os.cpu_count() or 1)
    p.add_argument("--only", choices=["agreement", "heritability", "choices", "peer"], action="append")
    p.add_argument("--every", type=int, default=1, help="choices and peer: every K-th evolved robot only")
    a = p.parse_args()
    cache = Cache(a.out / "mujoco-cache.tsv")
    sections = a.only or ["agreement", "heritability", "choices", "peer"]
    for name in sections:
        {"agreement": agreement, "heritability": heritability, "choices": choices, "peer": peer}[name](a.out, cache, a.processes, a.every)


if __name__ == "__main__":
    main()
