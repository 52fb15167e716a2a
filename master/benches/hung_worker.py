#!/usr/bin/env python3
"""What a hung worker costs a generation. The master runs a config on two worker processes (one slot each)
three ways: undisturbed; with worker B killed in the middle of generation 1 (its connection breaks, so the
master knows at once); and with B stopped there by SIGSTOP (its connection stays open: a hung node). It
prints generation 1's wall time in each, how long after SIGSTOP the master set B aside, the round trips of
the liveness probes it saw, and what a deadline made from the observed evaluation times would have been
for the evaluation B held.

    cargo build --release -p master -p worker
    python3 master/benches/hung_worker.py [--config experiments/quick.toml] [--generations 3] [--trials 3]

Stopped minus killed is what not answering costs on top of losing the worker; the database of every
scenario must equal the undisturbed one's (checked here on the stored traits). The shipped configs'
deadline (300 s) is kept: before the liveness probes, each call on a stopped worker waited that long.
"""
import argparse
import datetime
import os
import re
import signal
import sqlite3
import statistics
import subprocess
import sys
import tempfile
import threading
import time

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


class Worker:
    """`worker serve` on 127.0.0.1 with trace logging (a "simulating" line per evaluation it starts)."""

    def __init__(self, binary):
        env = dict(os.environ, RUST_LOG="worker=trace")
        env.pop("HEREDITY_TOKEN", None)
        self.proc = subprocess.Popen(
            [binary, "serve", "--listen", "127.0.0.1:0", "--concurrency", "1"],
            stdin=subprocess.DEVNULL, stdout=subprocess.PIPE, stderr=subprocess.PIPE, env=env, text=True)
        self.started = 0
        line = self.proc.stdout.readline()
        if not line.startswith("listening on "):
            raise SystemExit(f"worker did not start: {line!r}")
        self.url = "http://" + line.split()[-1]
        threading.Thread(target=self._drain, daemon=True).start()

    def _drain(self):
        for line in self.proc.stderr:
            if "simulating" in line:
                self.started += 1

    def signal(self, sig):
        if self.proc.poll() is None:
            os.kill(self.proc.pid, sig)

    def stop(self):
        self.signal(signal.SIGCONT)
        self.proc.kill()
        self.proc.wait()


def read(db, query):
    con = sqlite3.connect(f"file:{db}?mode=ro", uri=True)
    try:
        return con.execute(query).fetchall()
    finally:
        con.close()


def evaluated(db):
    if not os.path.exists(db):
        return 0
    try:
        return read(db, "SELECT count(*) FROM individuals WHERE status != 'pending'")[0][0]
    except sqlite3.Error:
        return 0


def results(db):
    """What the determinism contract covers of each individual, enough to tell two runs apart."""
    return read(db, "SELECT id, generation, genotype, eval_seed, status, fitness, size, speed, balance "
                    "FROM individuals ORDER BY id")


def walls(db):
    return [w for (w,) in read(db, "SELECT wall_seconds FROM generations ORDER BY generation")]


def run(args, tmp, scenario, trial, population):
    workers = [Worker(args.worker), Worker(args.worker)]
    b = workers[1]
    db = os.path.join(tmp, f"{scenario}-{trial}.sqlite")
    log = os.path.join(tmp, f"{scenario}-{trial}.log")
    with open(log, "w") as out:
        master = subprocess.Popen(
            [args.master, "run", "--config", args.derived, "--db", db,
             "--worker", workers[0].url, "--worker", b.url],
            stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=out,
            env=dict(os.environ, RUST_LOG="info,master::dispatch::pool=trace"))
    stopped_at = None
    try:
        if scenario != "undisturbed":
            # In the middle of generation 1, right after B starts an evaluation.
            while evaluated(db) < population + population // 2 and master.poll() is None:
                time.sleep(0.05)
            seen = b.started
            while b.started == seen and master.poll() is None:
                time.sleep(0.005)
            stopped_at = time.time()
            b.signal(signal.SIGSTOP if scenario == "stopped" else signal.SIGKILL)
        master.wait()
    finally:
        for w in workers:
            w.stop()
    text = open(log).read()
    if master.returncode != 0:
        raise SystemExit(f"master failed in {scenario}:\n{text}")
    gap = None
    if scenario == "stopped":
        # The log's timestamps are wall-clock time, as `stopped_at` is.
        m = re.search(r"(?m)^(\S+)\s+WARN .*worker set aside", text)
        if m is None:
            raise SystemExit(f"the stopped worker was never set aside:\n{text}")
        gap = datetime.datetime.fromisoformat(m.group(1)).timestamp() - stopped_at
    probes = [float(x) for x in re.findall(r"answered its liveness probe\S*\s+.*?seconds=([0-9.e+-]+)", text)]
    return db, gap, probes


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("--config", default=os.path.join(ROOT, "experiments/quick.toml"))
    p.add_argument("--generations", type=int, default=3)
    p.add_argument("--trials", type=int, default=3)
    p.add_argument("--master", default=os.path.join(ROOT, "target/release/master"))
    p.add_argument("--worker", default=os.path.join(ROOT, "target/release/worker"))
    a = p.parse_args()
    text = open(a.config).read()
    text = re.sub(r"(?m)^generations\s*=.*$", f"generations = {a.generations}", text)
    population = int(re.search(r"(?m)^population_size\s*=\s*(\d+)", text).group(1))
    with tempfile.TemporaryDirectory() as tmp:
        a.derived = os.path.join(tmp, "config.toml")
        open(a.derived, "w").write(text)
        rows = {s: [] for s in ("undisturbed", "killed", "stopped")}
        reference = None
        for trial in range(a.trials):
            for scenario in rows:
                t = time.monotonic()
                db, gap, probes = run(a, tmp, scenario, trial, population)
                total = time.monotonic() - t
                got = results(db)
                if reference is None:
                    reference = got
                if got != reference:
                    raise SystemExit(f"{scenario} trial {trial}: the database differs from the undisturbed one")
                gens = walls(db)
                rows[scenario].append((gens[1], total, gap, probes))
                print(f"trial {trial} {scenario:11}: generation 1 {gens[1]:6.2f} s, run {total:6.1f} s, "
                      f"generations {', '.join(f'{g:.2f}' for g in gens)}", flush=True)
        print()
        print("| scenario | generation 1 wall time, median (range) | whole run, median |")
        print("|---|---:|---:|")
        for s, r in rows.items():
            g = [x[0] for x in r]
            print(f"| {s} | {statistics.median(g):.2f} s ({min(g):.2f}-{max(g):.2f}) | "
                  f"{statistics.median(x[1] for x in r):.1f} s |")
        probes = [x for r in rows.values() for t in r for x in t[3]]
        if probes:
            probes.sort()
            q = lambda f: probes[min(len(probes) - 1, int(f * len(probes)))]
            print(f"\nliveness probes: {len(probes)}, round trip median {q(0.5) * 1e3:.1f} ms, "
                  f"99th percentile {q(0.99) * 1e3:.1f} ms, longest {probes[-1] * 1e3:.1f} ms")
        gaps = sorted(g for _, _, g, _ in rows["stopped"] if g is not None)
        if gaps:
            print(f"set aside after SIGSTOP: median {statistics.median(gaps):.2f} s "
                  f"(range {gaps[0]:.2f}-{gaps[-1]:.2f}) over {len(gaps)} trials")
        # Per-module evaluation times of the undisturbed runs: the deadline a rule made from observed
        # times (k x a high quantile per module x the body's size) would set.
        timed = []
        for trial in range(a.trials):
            db = os.path.join(tmp, f"undisturbed-{trial}.sqlite")
            timed += read(db, "SELECT size, wall_seconds FROM individuals WHERE wall_seconds IS NOT NULL")
        per_module = sorted(w / max(s, 1) for s, w in timed)
        sizes = sorted(s for s, _ in timed)
        walls_all = sorted(w for _, w in timed)
        if per_module:
            p99 = per_module[int(0.99 * (len(per_module) - 1))]
            print(f"evaluations: {len(walls_all)}, median {statistics.median(walls_all):.2f} s, "
                  f"longest {walls_all[-1]:.2f} s; per module: 99th percentile {p99 * 1e3:.1f} ms")
            for k in (3, 5):
                print(f"  a deadline of {k} x that per module: {k * p99 * sizes[len(sizes) // 2]:.1f} s "
                      f"for the median body ({sizes[len(sizes) // 2]} modules), "
                      f"{k * p99 * sizes[-1]:.1f} s for the largest ({sizes[-1]})")


if __name__ == "__main__":
    sys.exit(main())
