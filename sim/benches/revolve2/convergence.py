"""Rank agreement between two sets of 30-s speeds of the same robots (Spearman's rho, and the median
relative change of the robots faster than 0.5 cm/s in the second set).

Each input is ``FILE`` or ``FILE:COLUMN``: a TSV with a ``name`` column, either a result file of
``revolve2_timing.py`` (its ``displacement_m`` over 30 s, the default column) or the per-robot file of the
fidelity bench's ``--dump`` (a speed column in cm/s: ``reference``, ``reference_halved``, ``candidate`` or
``candidate_nudged``). Robots missing or not finite in either input are left out. For example, MuJoCo's
step halving and one evaluation's own noise on the evolved tree bodies (docs/fidelity.md, "Why ranks are
judged against the engine's own repeatability")::

    python3 sim/benches/revolve2/convergence.py ms1.tsv half.tsv
    python3 sim/benches/revolve2/convergence.py dump.tsv:candidate dump.tsv:candidate_nudged --only ms1.tsv
"""

import argparse
import csv
import math
import statistics

DURATION_S = 30.0
MOVING_CM_S = 0.5


def speeds(spec: str) -> dict[str, float]:
    """Speed (cm/s) per robot name from ``FILE`` or ``FILE:COLUMN``."""
    path, _, column = spec.partition(":")
    out = {}
    with open(path, newline="") as f:
        for row in csv.DictReader(f, delimiter="\t"):
            if column:
                value = float(row[column])
            else:
                value = float(row["displacement_m"]) / DURATION_S * 100.0
            if math.isfinite(value):
                out[row["name"]] = value
    return out


def ranks(values: list[float]) -> list[float]:
    """Ranks from 0, ties sharing their mean rank."""
    order = sorted(range(len(values)), key=values.__getitem__)
    result = [0.0] * len(values)
    i = 0
    while i < len(order):
        j = i
        while j + 1 < len(order) and values[order[j + 1]] == values[order[i]]:
            j += 1
        for k in range(i, j + 1):
            result[order[k]] = (i + j) / 2
        i = j + 1
    return result


def spearman(a: list[float], b: list[float]) -> float:
    ra, rb = ranks(a), ranks(b)
    ma, mb = statistics.fmean(ra), statistics.fmean(rb)
    num = sum((x - ma) * (y - mb) for x, y in zip(ra, rb))
    den = math.sqrt(sum((x - ma) ** 2 for x in ra) * sum((y - mb) ** 2 for y in rb))
    return num / den


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("first", help="FILE or FILE:COLUMN")
    parser.add_argument("second", help="FILE or FILE:COLUMN")
    parser.add_argument("--only", default=None, help="keep only the robots named in this TSV's name column")
    parser.add_argument("--prefix", default="", help="keep only the robots whose name starts with this")
    args = parser.parse_args()
    a, b = speeds(args.first), speeds(args.second)
    names = sorted(n for n in a if n in b and n.startswith(args.prefix))
    if args.only:
        with open(args.only, newline="") as f:
            keep = {row["name"] for row in csv.DictReader(f, delimiter="\t")}
        names = [n for n in names if n in keep]
    if len(names) < 3:
        raise SystemExit(f"only {len(names)} robots in both inputs")
    x, y = [a[n] for n in names], [b[n] for n in names]
    changes = [abs(p - q) / q for p, q in zip(x, y) if q > MOVING_CM_S]
    change = f"{100 * statistics.median(changes):.1f} %" if changes else "n/a"
    print(f"{len(names)} robots: rho {spearman(x, y):.3f}; median speed {statistics.median(x):.3f} and "
          f"{statistics.median(y):.3f} cm/s; median relative change {change} over the {len(changes)} robots "
          f"faster than {MOVING_CM_S} cm/s in the second")


if __name__ == "__main__":
    main()
