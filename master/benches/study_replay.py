#!/usr/bin/env python3
"""Replays a whole study on C cores (one evaluation per core at a time) with the evaluation times its
databases measured: one run after another, as `master study` runs it, against every run in flight at once
over one shared pool. Prints the makespans beside what bounds them, as a Markdown table.

    python3 master/benches/study_replay.py STUDY/tree.sqlite STUDY/lsystem.sqlite [STUDY/hybrid.sqlite]
        [--cores 64 128 256 512 1024] [--concurrent-runs N ...]

Every database is an arm, in the order given; its runs run in run order. A run's generation g+1 starts when
the last evaluation of generation g has finished and the master has spent generation g+1's
`generations.master_seconds` (breeding and writing it, counted as serial although its result writes partly
overlap the evaluations; the master takes no core). An evaluation takes its `individuals.wall_seconds`.

- one after another: each generation alone on the C cores, largest body first (`schedule_replay.py`).
- all in flight: every run starts at once; a free core takes the largest body among the pending evaluations
  of all ready generations, ties by when their generation became ready, then arm, run and id (the order a
  shared id sequence would give). `--concurrent-runs N` adds columns where at most N runs are in flight, the
  next in study order starting when one finishes.

An arm with fewer finished runs (all `experiments.generations` evaluated) than it planned
(`experiments.runs`) is modelled by reusing its finished runs in turn (0, 1, 0, 1, ...); the script says
so.
The lower bound is the larger of a perfect split (evaluation seconds / C) and the longest run's critical path
(the sum over its generations of the slowest evaluation plus the master's time), which no schedule beats.
"""
import argparse
import heapq
import os

from schedule_replay import largest_first, makespan, read_runs


def read_arm(index, database):
    """The arm's runs as lists of generations `(master_seconds, [(key, size, seconds), ...])`, with its
    unfinished runs replaced by finished ones in turn."""
    runs = read_runs(database)
    finished = [r for r in runs if len(r["generations"]) >= r["planned"]]
    planned = max([len(runs)] + [r["runs"] for r in runs])
    skipped = sum(r["skipped"] for r in finished)
    note = f"{database}: {len(finished)} of {planned} runs finished"
    if skipped:
        note += f", {skipped} evaluations without wall_seconds left out"
    if not finished:
        raise SystemExit(f"{note}: nothing to replay")
    if len(finished) < planned:
        partial = [f"run {r['run']} has {len(r['generations'])} of {r['planned']} generations evaluated"
                   for r in runs if r not in finished]
        if len(runs) < planned:
            partial.append(f"{planned - len(runs)} never started")
        reused = ", ".join(str(r["run"]) for r in finished)
        note += f" ({'; '.join(partial)}): its {planned} runs are runs {reused} in turn"
    model = []
    for k in range(planned):
        r = finished[k % len(finished)]
        model.append(
            [
                (master, [((index, k, i), size, wall) for i, size, wall in jobs])
                for master, jobs in r["generations"]
            ]
        )
    return model, note


def one_after_another(runs, cores):
    """`master study` today: each generation of each run alone on the cores, largest body first."""
    return sum(
        master + makespan([j[2] for j in largest_first(jobs)], cores) for run in runs for master, jobs in run
    )


def in_flight(runs, cores, cap=None):
    """Event-driven: generations become ready, free cores take the largest pending body."""
    cap = len(runs) if cap is None else cap
    pending, running, ready = [], [], []  # heaps: (-size, ready at, key, run, seconds); (end, run); (at, run)
    generation, left = [0] * len(runs), [0] * len(runs)
    waiting = list(range(len(runs)))[::-1]
    for _ in range(min(cap, len(runs))):
        r = waiting.pop()
        heapq.heappush(ready, (runs[r][0][0], r))
    t, free = 0.0, cores
    while ready or running:
        if ready and (not running or ready[0][0] <= running[0][0]):
            t, r = heapq.heappop(ready)
            jobs = runs[r][generation[r]][1]
            left[r] = len(jobs)
            for key, size, seconds in jobs:
                heapq.heappush(pending, (-size, t, key, r, seconds))
        else:
            t, r = heapq.heappop(running)
            free += 1
            left[r] -= 1
            if left[r] == 0:
                generation[r] += 1
                if generation[r] < len(runs[r]):
                    heapq.heappush(ready, (t + runs[r][generation[r]][0], r))
                elif waiting:
                    n = waiting.pop()
                    heapq.heappush(ready, (t + runs[n][0][0], n))
        if ready and ready[0][0] <= t or running and running[0][0] <= t:
            continue  # everything that happens at t, before a core takes anything
        while free and pending:
            _, _, _, r, seconds = heapq.heappop(pending)
            free -= 1
            heapq.heappush(running, (t + seconds, r))
    return t


def critical_path(run):
    """What a run takes on unlimited cores: each generation's slowest evaluation plus the master's time."""
    return sum(master + max(j[2] for j in jobs) for master, jobs in run)


def minutes(s):
    return f"{s / 60:.1f} min" if s < 600 else f"{s / 60:.0f} min"


def main():
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("databases", nargs="+")
    p.add_argument("--cores", type=int, nargs="+", default=[64, 128, 256, 512, 1024])
    p.add_argument("--concurrent-runs", type=int, nargs="*", default=[])
    a = p.parse_args()
    if min(a.cores + a.concurrent_runs, default=1) < 1:
        p.error("--cores and --concurrent-runs take counts of at least 1")
    arms, names = [], []
    for index, database in enumerate(a.databases):
        runs, note = read_arm(index, database)
        print(note)
        arms.append(runs)
        names.append(os.path.basename(database).removesuffix(".sqlite"))
    # The study of the first two arms, then with each further arm added.
    studies = [(names[:n], sum(arms[:n], [])) for n in range(min(2, len(arms)), len(arms) + 1)]
    header = "| arms | cores | one after another | all in flight |"
    rule = "|---|---:|---:|---:|"
    for n in a.concurrent_runs:
        header += f" at most {n} in flight |"
        rule += "---:|"
    rows = [header + " lower bound |", rule + "---:|"]
    for study, runs in studies:
        cpu = sum(j[2] for run in runs for _, jobs in run for j in jobs)
        paths = [critical_path(run) for run in runs]
        evaluations = sum(len(jobs) for run in runs for _, jobs in run)
        master = sum(m for run in runs for m, _ in run)
        print(
            f"{' + '.join(study)}: {len(runs)} runs, {evaluations:,} evaluations, {cpu / 3600:.1f} h of "
            f"evaluation, {master:.0f} s of the master's; critical path of the longest run "
            f"{minutes(max(paths))}, summed over the runs {minutes(sum(paths))}"
        )
        for cores in a.cores:
            makespans = [one_after_another(runs, cores), in_flight(runs, cores)]
            makespans += [in_flight(runs, cores, n) for n in a.concurrent_runs]
            split, path = cpu / cores, max(paths)
            bound = f"{minutes(max(split, path))} ({'perfect split' if split > path else 'longest run'})"
            cells = [" + ".join(study), f"{cores:,}"]
            cells += [f"{minutes(m)} ({100 * cpu / (cores * m):.0f} %)" for m in makespans]
            rows.append("| " + " | ".join(cells + [bound]) + " |")
    print("\nMakespans (utilisation: evaluation seconds / (cores x makespan)):\n\n" + "\n".join(rows))


if __name__ == "__main__":
    main()
