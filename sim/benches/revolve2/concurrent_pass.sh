#!/usr/bin/env bash
# Revolve2 and heredity timed at the same hour under the same sharing of the host: Revolve2's pass over the
# scaling bench's bodies on core 1 while heredity's scaling bench loops on core 0 until it is done.
#
#   cargo bench -p sim --bench scaling --no-run          # prints the bench's executable
#   cargo bench -p sim --bench scaling -- --export-bodies /tmp/rv-bodies
#   sim/benches/revolve2/concurrent_pass.sh target/release/deps/scaling-HASH /tmp/rv-bodies OUT
#   python3 sim/benches/revolve2/concurrent_summary.py OUT
#
# Needs the Revolve2 virtual environment of revolve2_timing.py (REVOLVE2_PYTHON, default
# /work/revolve2-venv/bin/python). Run it from the repository root on an otherwise idle two-core host.
set -euo pipefail
bench=$1 bodies=$2 out=$3
python=${REVOLVE2_PYTHON:-/work/revolve2-venv/bin/python}
mkdir -p "$out"
rm -f "$out"/heredity-*.txt "$out"/revolve2.done
(
  OMP_NUM_THREADS=1 MKL_NUM_THREADS=1 OPENBLAS_NUM_THREADS=1 taskset -c 1 "$python" \
    sim/benches/revolve2/revolve2_timing.py "$bodies" --runs 1 > "$out/revolve2.txt" 2>&1
  touch "$out/revolve2.done"
) &
pass=0
while [ ! -e "$out/revolve2.done" ]; do
  pass=$((pass + 1))
  taskset -c 0 "$bench" --runs 1 > "$out/heredity-$pass.txt" 2>&1
done
wait
echo "$pass heredity passes while Revolve2 ran"
