#!/usr/bin/env python3
"""Replays a run's generations on N identical one-at-a-time workers, with the evaluation times the run
measured, in two dispatch orders: by database id (the master before 2026-12-17) and largest body first
(the master since). Prints the summed generation makespans beside a perfect split of the work.

    python3 master/benches/schedule_replay.py OUT/tree.sqlite [--workers 2 8 16 32]

The database is any run's (`master run` or `master study`; with several runs, every run's generations are
summed); only the evaluated generations' `individuals.size` and `individuals.wall_seconds` are read. Network
latency and unequal workers are not modelled. SQLite puts a `-shm` beside a database opened read-only: copy
one that another program writes, or that must stay untouched, before replaying it.
"""
import argparse
import heapq
import sqlite3


def makespan(durations, workers):
    """Greedy list scheduling: each job goes to the worker that frees up first."""
    free_at = [0.0] * min(workers, max(len(durations), 1))
    for d in durations:
        heapq.heappush(free_at, heapq.heappop(free_at) + d)
    return max(free_at)


def largest_first(jobs):
    """The master's dispatch order: largest body first, ties by database id."""
    return sorted(jobs, key=lambda j: (-j[1], j[0]))


def read_runs(database):
    """A database's runs in run order, each a dict: `run`, `planned` (its generations), `runs` (the runs
    planned beside it), and `generations`, the evaluated ones in order, each `(master_seconds, [(id, size,
    wall_seconds), ...])` by id. A generation is evaluated when `generations.completed_at` is set; `skipped`
    counts its individuals without a `wall_seconds` (left out)."""
    db = sqlite3.connect(f"file:{database}?mode=ro", uri=True)
    runs = {}
    for eid, run, planned, planned_runs in db.execute(
        "SELECT id, run, generations, runs FROM experiments ORDER BY run"
    ):
        runs[eid] = {"run": run, "planned": planned, "runs": planned_runs, "generations": {}, "skipped": 0}
    for eid, g, master in db.execute(
        "SELECT experiment_id, generation, COALESCE(master_seconds, 0) FROM generations "
        "WHERE completed_at IS NOT NULL ORDER BY experiment_id, generation"
    ):
        runs[eid]["generations"][g] = (master, [])
    for eid, g, i, size, wall in db.execute(
        "SELECT experiment_id, generation, id, COALESCE(size, 0), wall_seconds FROM individuals "
        "ORDER BY experiment_id, generation, id"
    ):
        generation = runs[eid]["generations"].get(g)
        if generation is None:
            continue
        if wall is None:
            runs[eid]["skipped"] += 1
        else:
            generation[1].append((i, size, wall))
    for r in runs.values():
        gens, n = r["generations"], 0
        while n in gens:  # a run's generations are evaluated in order: only the unbroken prefix counts
            n += 1
        r["generations"] = [gens[g] for g in range(n)]
    return sorted(runs.values(), key=lambda r: r["run"])


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("database")
    p.add_argument("--workers", type=int, nargs="+", default=[2, 8, 16, 32])
    a = p.parse_args()
    generations = [jobs for r in read_runs(a.database) for _, jobs in r["generations"]]
    print(f"{a.database}: {len(generations)} generations")
    for w in a.workers:
        by_id = sum(makespan([j[2] for j in js], w) for js in generations)
        largest = sum(makespan([j[2] for j in largest_first(js)], w) for js in generations)
        perfect = sum(sum(j[2] for j in js) / w for js in generations)
        print(
            f"  {w:3} workers: by id {by_id:8.0f} s, largest first {largest:8.0f} s "
            f"({100 * (by_id - largest) / by_id:4.1f} % less), perfect split {perfect:8.0f} s"
        )


if __name__ == "__main__":
    main()
