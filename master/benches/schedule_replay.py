#!/usr/bin/env python3
"""Replays a run's generations on N identical one-at-a-time workers, with the evaluation times the run
measured, in two dispatch orders: by database id (the master before 2026-12-17) and largest body first
(the master since). Prints the summed generation makespans beside a perfect split of the work.

    python3 master/benches/schedule_replay.py OUT/tree.sqlite [--workers 2 8 16 32]

The database is any run's (`master run` or `master study`); only `individuals.size` and
`individuals.wall_seconds` are read. Network latency and unequal workers are not modelled.
"""
import argparse
import heapq
import sqlite3


def makespan(durations, workers):
    """Greedy list scheduling: each job goes to the worker that frees up first."""
    free_at = [0.0] * workers
    for d in durations:
        heapq.heappush(free_at, heapq.heappop(free_at) + d)
    return max(free_at)


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("database")
    p.add_argument("--workers", type=int, nargs="+", default=[2, 8, 16, 32])
    a = p.parse_args()
    db = sqlite3.connect(f"file:{a.database}?mode=ro", uri=True)
    generations = {}
    for g, i, size, wall in db.execute(
        "SELECT generation, id, size, wall_seconds FROM individuals "
        "WHERE wall_seconds IS NOT NULL ORDER BY generation, id"
    ):
        generations.setdefault(g, []).append((i, size or 0, wall))
    print(f"{a.database}: {len(generations)} generations")
    for w in a.workers:
        by_id = sum(makespan([j[2] for j in sorted(js)], w) for js in generations.values())
        largest = sum(
            makespan([j[2] for j in sorted(js, key=lambda j: (-j[1], j[0]))], w)
            for js in generations.values()
        )
        perfect = sum(sum(j[2] for j in js) / w for js in generations.values())
        print(
            f"  {w:3} workers: by id {by_id:8.0f} s, largest first {largest:8.0f} s "
            f"({100 * (by_id - largest) / by_id:4.1f} % less), perfect split {perfect:8.0f} s"
        )


if __name__ == "__main__":
    main()
