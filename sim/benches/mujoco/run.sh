#!/usr/bin/env bash
# The cross-engine bench in one command: exports the fidelity gate's sample and the heritability bench's
# first-generation fixture with heredity's traits, then simulates them in MuJoCo (cross_engine.py).
#
#   sim/benches/mujoco/run.sh OUT [cross_engine.py options, e.g. --only agreement]
#
# Run from the repository root. The heredity side reuses the committed reference traits; MuJoCo's results are
# cached in OUT/mujoco-cache.tsv, so a second run only prints.
set -euo pipefail
out=$1
shift
mkdir -p "$out"
python=$(tests/mujoco/venv.sh)
if [[ ! -f "$out/fidelity.tsv" ]]; then
    cargo bench -p sim --bench fidelity -- --threads 2 --dump "$out/fidelity.tsv" --export-models "$out/fidelity"
fi
if [[ ! -f "$out/heritability.tsv" ]]; then
    cargo bench -p sim --bench heritability -- --threads 2 --dump "$out/heritability.tsv" \
        --export-models "$out/heritability"
fi
exec "$python" sim/benches/mujoco/cross_engine.py "$out" "$@"
