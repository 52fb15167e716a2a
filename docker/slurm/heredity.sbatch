#!/usr/bin/env bash
# heredity on a Slurm allocation: one worker per node (srun), the master on the first node, the database in
# the directory you submitted from. From the repository root, after `cargo build --release`:
#
#   sbatch --nodes=4 --cpus-per-task=32 docker/slurm/heredity.sbatch
#   sbatch docker/slurm/heredity.sbatch run --config experiments/paper-lsystem.toml
#   sbatch --nodes=16 --cpus-per-task=32 docker/slurm/heredity.sbatch study --config experiments/paper-study.toml \
#     --out study --scale paper --encodings tree,lsystem
#
# A study keeps every run in flight at once: about 25 worker cores per run are worth asking for (512 for the
# paper's tree and L-system, 768 with the hybrid; docker/README.md, "How many workers").
#
# Arguments are the master's (default: run --config experiments/paper-tree.toml); relative paths are relative
# to the submit directory. `run` without --db writes SUBMIT_DIR/<config name>.sqlite. Submitting the same
# command again after a timeout, a scancel or a failure continues the experiment where it stopped. The submit
# directory must be on a file system every node mounts, and the nodes' names must resolve on the first node.
#
# Environment: HEREDITY_BIN (folder of the worker and master binaries, and of analysis for a study's report;
# default target/release),
# HEREDITY_PORT (gRPC port of the workers, default 50051), HEREDITY_METRICS_PORT (serve Prometheus metrics
# on every worker at this port and on the master at the next; off when unset), HEREDITY_STARTUP_SECONDS (how long workers may take to
# listen, default 120).
#
#SBATCH --job-name=heredity
#SBATCH --nodes=2
#SBATCH --ntasks-per-node=1
#SBATCH --cpus-per-task=16
#SBATCH --time=24:00:00
#SBATCH --output=heredity-%j.out

set -euo pipefail

submit=${SLURM_SUBMIT_DIR:-$PWD}
cd "$submit"
job=${SLURM_JOB_ID:?not inside a Slurm job: submit this script with sbatch}
bin=${HEREDITY_BIN:-$submit/target/release}
port=${HEREDITY_PORT:-50051}
startup=${HEREDITY_STARTUP_SECONDS:-120}
cpus=${SLURM_CPUS_PER_TASK:-1}

for b in worker master; do
    [[ -x "$bin/$b" ]] || { echo "heredity: no $bin/$b: run cargo build --release or set HEREDITY_BIN" >&2; exit 1; }
done

mapfile -t nodes < <(scontrol show hostnames "$SLURM_JOB_NODELIST")
(( ${#nodes[@]} > 0 )) || { echo "heredity: the allocation has no nodes" >&2; exit 1; }
first=${nodes[0]}

# A fresh token for this job, readable only by you. It sits in the submit directory because every node must
# read it, so that directory has to be on a file system the nodes share (as sbatch's output is).
token="$submit/.heredity-$job.token"
logs=()
# shellcheck disable=SC2317,SC2329  # called by the EXIT trap
cleanup() {
    rm -f "$token" "${logs[@]}"
}
trap cleanup EXIT
(umask 077 && head -c 32 /dev/urandom | base64 > "$token")

# Metrics: the workers on HEREDITY_METRICS_PORT, the master (on the first node, beside a worker) on the next.
worker_metrics=() master_metrics=()
if [[ -n "${HEREDITY_METRICS_PORT:-}" ]]; then
    worker_metrics=(--metrics "0.0.0.0:$HEREDITY_METRICS_PORT")
    master_metrics=(--metrics "0.0.0.0:$((HEREDITY_METRICS_PORT + 1))")
fi

# One worker per node, as many simulations at once as the task has cores. Each node's stdout goes to its
# own file, where the worker prints "listening on ADDR" once it serves.
# The step is named so that it can be signalled by name at the end.
worker_log="$submit/.heredity-$job-worker-%N.out"
worker_step=heredity-workers
srun --nodes="${#nodes[@]}" --ntasks="${#nodes[@]}" --ntasks-per-node=1 --cpus-per-task="$cpus" \
    --kill-on-bad-exit=0 --job-name="$worker_step" --output="$worker_log" \
    "$bin/worker" serve --listen "0.0.0.0:$port" --concurrency "$cpus" --token-file "$token" \
    --grace-seconds 60 "${worker_metrics[@]}" &
workers=$!

urls=()
for n in "${nodes[@]}"; do
    urls+=(--worker "http://$n:$port")
    logs+=("${worker_log//%N/$n}")
done

# Wait until every worker listens (the master refuses a worker it cannot reach).
deadline=$((SECONDS + startup))
for log in "${logs[@]}"; do
    until grep -q '^listening on ' "$log" 2>/dev/null; do
        if ! kill -0 "$workers" 2>/dev/null; then
            echo "heredity: the workers exited before listening; see ${log}" >&2
            exit 1
        fi
        if (( SECONDS >= deadline )); then
            echo "heredity: no worker listening in $log after ${startup} s" >&2
            kill -TERM "$workers" 2>/dev/null || true
            exit 1
        fi
        sleep 1
    done
done
echo "heredity: ${#nodes[@]} workers listening on port $port: ${nodes[*]}"

args=("$@")
if (( ${#args[@]} == 0 )); then
    args=(run --config experiments/paper-tree.toml)
fi
# `run` writes to the submit directory unless told otherwise (the config's `database` may point elsewhere).
if [[ "${args[0]}" == run ]]; then
    config="" db=""
    for ((i = 1; i < ${#args[@]}; i++)); do
        case "${args[i]}" in
            --config) config=${args[i + 1]:-} ;;
            --config=*) config=${args[i]#--config=} ;;
            --db | --db=*) db=given ;;
        esac
    done
    if [[ -z "$db" ]]; then
        args+=(--db "$submit/$(basename "${config:-heredity}" .toml).sqlite")
    fi
fi

# The master on the first node, beside that node's worker (it needs little CPU: --overlap shares the cores).
status=0
srun --nodes=1 --ntasks=1 --nodelist="$first" --overlap \
    "$bin/master" "${args[@]}" "${urls[@]}" --token-file "$token" "${master_metrics[@]}" || status=$?

# The workers finish what they run and exit 0 on SIGINT as on SIGTERM. The signal goes to the tasks through
# Slurm, not to their srun: srun answers a SIGTERM of its own by killing its tasks with SIGKILL ("forcing job
# termination"). SIGINT rather than SIGTERM because slurmstepd reports a step it sends SIGTERM to as
# cancelled ("*** STEP ... CANCELLED ***" in the job's output).
step=$(squeue --noheader --steps --jobs "$job" --format '%i %j' 2>/dev/null |
    awk -v name="$worker_step" '$2 == name { print $1; exit }') || true
if [[ -n "$step" ]] && scancel --signal=INT "$step"; then
    # Nothing runs on them any more; still, they get their grace period (60 s), then srun kills them.
    stop_deadline=$((SECONDS + 90))
    while kill -0 "$workers" 2>/dev/null && (( SECONDS < stop_deadline )); do
        sleep 0.5
    done
fi
if kill -TERM "$workers" 2>/dev/null; then
    echo "heredity: the workers are still running; srun kills them" >&2
fi
wait "$workers" || echo "heredity: the workers exited with status $?" >&2
echo "heredity: master exited with status $status"
exit "$status"
