"""Reads a concurrent pass (concurrent_pass.sh): per size, heredity's cost per evaluation (each body's median
over the passes that ran while Revolve2 did, then the median over the size's bodies), Revolve2's (the median
over the same bodies) and their ratio."""

import glob
import re
import statistics
import sys


def main(out: str) -> None:
    passes = []
    for path in glob.glob(f"{out}/heredity-*.txt"):
        rows = {}
        for line in open(path):
            m = re.match(r"\s+(\d+)\s+[\d.]+\s+[\d.]+ \(([\d. ]+)\)", line)
            if m:
                rows[int(m.group(1))] = [float(x) for x in m.group(2).split()]
        # The last pass may have been cut short when Revolve2 finished; it has no full table.
        if len(rows) == 6:
            passes.append(rows)
    revolve2 = {}
    for line in open(f"{out}/revolve2.txt"):
        cells = line.split("\t")
        # Per-body rows only (name, modules, joints, runs, cpu_s, ...), not the per-size summary.
        if len(cells) > 10 and cells[1].isdigit():
            revolve2.setdefault(int(cells[1]), []).append(float(cells[4]))
    print(f"{len(passes)} complete heredity passes")
    print("modules  heredity s (range of the passes' medians)  Revolve2 s  ratio")
    for size in sorted(revolve2):
        bodies = len(passes[0][size])
        per_body = [statistics.median(p[size][b] for p in passes) for b in range(bodies)]
        heredity = statistics.median(per_body)
        medians = [statistics.median(p[size]) for p in passes]
        rv = statistics.median(revolve2[size])
        print(
            f"{size:7d}  {heredity:.3f} ({min(medians):.3f}-{max(medians):.3f})"
            f"  {rv:10.2f}  {rv / heredity:5.1f}x"
        )


if __name__ == "__main__":
    main(sys.argv[1])
