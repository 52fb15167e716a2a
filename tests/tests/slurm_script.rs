//! docker/slurm/heredity.sbatch without Slurm: fake `srun`, `scontrol`, `squeue` and `scancel` on PATH
//! record the commands the script runs on a three-node allocation, and the fake worker step prints
//! "listening on" as a worker does. `slurm_e2e.rs` runs the script under a real Slurm.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

/// Records each call (arguments separated by tabs) and, for the worker step, the token file's mode, then
/// plays the worker step (writes each node's "listening on" line, runs until the fake scancel signals the
/// step) or the master step. A real srun kills its tasks on a SIGTERM of its own, so the fake records one.
const SRUN: &str = r#"#!/usr/bin/env bash
set -u
printf '%s\t' "$@" >> "$FAKE_LOG"; printf '\n' >> "$FAKE_LOG"
token="" output=""
prev=""
for a in "$@"; do
    [[ "$prev" == --token-file ]] && token=$a
    [[ "$a" == --output=* ]] && output=${a#--output=}
    prev=$a
done
printf 'token %s %s\n' "$(stat -c %a "$token")" "$(wc -c < "$token")" >> "$FAKE_LOG"
if [[ " $* " == *" serve "* ]]; then
    [[ -n "${FAKE_WORKERS_EXIT:-}" ]] && exit 1
    trap 'echo "srun got TERM" >> "$FAKE_LOG"; exit 137' TERM
    if [[ -z "${FAKE_NO_LISTEN:-}" ]]; then
        for n in $FAKE_NODES; do echo "listening on 0.0.0.0:50051" > "${output//%N/$n}"; done
    fi
    until [[ -e "$FAKE_STOP" ]]; do sleep 0.05; done
    exit 0
fi
exit "${FAKE_MASTER_STATUS:-0}"
"#;

/// Expands the job's node list as `scontrol show hostnames` does, for the one list the test sets.
const SCONTROL: &str = r#"#!/usr/bin/env bash
[[ "$1 $2 $3" == "show hostnames node[1-3]" ]] || { echo "unexpected: scontrol $*" >&2; exit 2; }
printf '%s\n' $FAKE_NODES
"#;

/// Lists the job's steps as `squeue --steps --format '%i %j'` does: the workers' step, named by the script,
/// and the batch step; none with FAKE_NO_STEP (the workers' step is gone).
const SQUEUE: &str = r#"#!/usr/bin/env bash
printf '%s\t' squeue "$@" >> "$FAKE_LOG"; printf '\n' >> "$FAKE_LOG"
[[ -n "${FAKE_NO_STEP:-}" ]] || printf '4242.0 heredity-workers\n4242.batch batch\n'
"#;

/// Records the call and, as slurmstepd signals the step's tasks, ends the fake worker step.
const SCANCEL: &str = r#"#!/usr/bin/env bash
printf '%s\t' scancel "$@" >> "$FAKE_LOG"; printf '\n' >> "$FAKE_LOG"
touch "$FAKE_STOP"
"#;

struct Job {
    dir: tempfile::TempDir,
}

impl Job {
    fn new() -> Job {
        let dir = tempfile::tempdir().unwrap();
        for sub in ["submit", "bin", "shims"] {
            std::fs::create_dir(dir.path().join(sub)).unwrap();
        }
        let exe = |p: PathBuf, text: &str| {
            std::fs::write(&p, text).unwrap();
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(&p, std::fs::Permissions::from_mode(0o755)).unwrap();
        };
        exe(dir.path().join("shims/srun"), SRUN);
        exe(dir.path().join("shims/scontrol"), SCONTROL);
        exe(dir.path().join("shims/squeue"), SQUEUE);
        exe(dir.path().join("shims/scancel"), SCANCEL);
        // The script only checks that the binaries exist; srun is fake, so they never run.
        exe(dir.path().join("bin/worker"), "#!/bin/sh\nexit 9\n");
        exe(dir.path().join("bin/master"), "#!/bin/sh\nexit 9\n");
        Job { dir }
    }

    fn path(&self, p: &str) -> PathBuf {
        self.dir.path().join(p)
    }

    fn submit(&self) -> String {
        self.path("submit").display().to_string()
    }

    fn run(&self, args: &[&str], env: &[(&str, &str)]) -> Output {
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docker/slurm/heredity.sbatch");
        let path = format!(
            "{}:{}",
            self.path("shims").display(),
            std::env::var("PATH").unwrap_or_default()
        );
        let mut cmd = Command::new("bash");
        cmd.arg(script)
            .args(args)
            .current_dir(self.path("submit"))
            .env("PATH", path)
            .env("SLURM_JOB_ID", "4242")
            .env("SLURM_JOB_NODELIST", "node[1-3]")
            .env("SLURM_SUBMIT_DIR", self.path("submit"))
            .env("SLURM_CPUS_PER_TASK", "8")
            .env("HEREDITY_BIN", self.path("bin"))
            .env("FAKE_NODES", "node1 node2 node3")
            .env("FAKE_LOG", self.path("calls.log"))
            .env("FAKE_STOP", self.path("stop"));
        for (k, v) in env {
            cmd.env(k, v);
        }
        cmd.output().unwrap()
    }

    /// The recorded lines: each srun call as its arguments, a "token MODE BYTES" line after each, and the
    /// squeue and scancel calls after their names.
    fn calls(&self) -> Vec<String> {
        std::fs::read_to_string(self.path("calls.log"))
            .unwrap_or_default()
            .lines()
            .map(|l| l.trim_end_matches('\t').replace('\t', " "))
            .collect()
    }

    /// What the submit directory holds after the job.
    fn left_behind(&self) -> Vec<String> {
        let mut names: Vec<String> = std::fs::read_dir(self.path("submit"))
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        names.sort();
        names
    }
}

fn text(o: &Output) -> String {
    format!(
        "status {:?}\nstdout:\n{}\nstderr:\n{}",
        o.status,
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    )
}

#[test]
fn a_run_starts_one_worker_per_node_then_the_master_on_the_first_and_writes_to_the_submit_dir() {
    let job = Job::new();
    let out = job.run(&[], &[]);
    assert!(out.status.success(), "{}", text(&out));
    let (s, b) = (job.submit(), job.path("bin").display().to_string());
    let token = format!("{s}/.heredity-4242.token");
    assert_eq!(
        job.calls(),
        [
            format!(
                "--nodes=3 --ntasks=3 --ntasks-per-node=1 --cpus-per-task=8 --kill-on-bad-exit=0 \
                 --job-name=heredity-workers \
                 --output={s}/.heredity-4242-worker-%N.out {b}/worker serve --listen 0.0.0.0:50051 \
                 --concurrency 8 --token-file {token} --grace-seconds 60"
            ),
            // Readable only by the user, and not empty (32 random bytes in base64 and a newline).
            "token 600 45".to_string(),
            format!(
                "--nodes=1 --ntasks=1 --nodelist=node1 --overlap {b}/master run --config \
                 experiments/paper-tree.toml --db {s}/paper-tree.sqlite --worker http://node1:50051 \
                 --worker http://node2:50051 --worker http://node3:50051 --token-file {token}"
            ),
            "token 600 45".to_string(),
            // The workers are stopped once the master is done: SIGINT to the step's tasks, through Slurm.
            "squeue --noheader --steps --jobs 4242 --format %i %j".to_string(),
            "scancel --signal=INT 4242.0".to_string(),
        ],
        "{}",
        text(&out)
    );
    let stdout = String::from_utf8_lossy(&out.stdout);
    assert!(
        stdout.contains("3 workers listening on port 50051: node1 node2 node3"),
        "{stdout}"
    );
    // The token and the workers' address files are gone; the log of sbatch itself is not ours to remove.
    assert_eq!(job.left_behind(), Vec::<String>::new());
}

#[test]
fn master_arguments_pass_through_with_metrics_and_the_masters_status_is_the_jobs() {
    let job = Job::new();
    let out = job.run(
        &[
            "study",
            "--config",
            "experiments/paper-study.toml",
            "--out",
            "study",
        ],
        &[
            ("HEREDITY_METRICS_PORT", "9100"),
            ("HEREDITY_PORT", "6000"),
            ("FAKE_MASTER_STATUS", "3"),
        ],
    );
    assert_eq!(out.status.code(), Some(3), "{}", text(&out));
    let calls = job.calls();
    assert_eq!(calls.len(), 6, "{calls:?}");
    assert!(
        calls[0].contains("serve --listen 0.0.0.0:6000 ")
            && calls[0].ends_with("--metrics 0.0.0.0:9100"),
        "{calls:?}"
    );
    // No --db for a study (its --out says where), the master's metrics beside the first node's worker's.
    assert!(
        calls[2].contains(
            "master study --config experiments/paper-study.toml --out study --worker http://node1:6000"
        ) && calls[2].ends_with("--metrics 0.0.0.0:9101")
            && !calls[2].contains("--db"),
        "{calls:?}"
    );
    assert_eq!(calls[5], "scancel --signal=INT 4242.0");
    assert_eq!(job.left_behind(), Vec::<String>::new());

    // With the workers' step gone already there is nothing to signal; what is left of it is ended, and the
    // status is still the master's.
    let job = Job::new();
    let out = job.run(&[], &[("FAKE_NO_STEP", "1"), ("FAKE_MASTER_STATUS", "4")]);
    assert_eq!(out.status.code(), Some(4), "{}", text(&out));
    let calls = job.calls();
    assert!(
        !calls.iter().any(|c| c.starts_with("scancel")) && calls.last().unwrap() == "srun got TERM",
        "{calls:?}"
    );

    // A run given its --db keeps it.
    let job = Job::new();
    let out = job.run(&["run", "--config=x.toml", "--db", "mine.sqlite"], &[]);
    assert!(out.status.success(), "{}", text(&out));
    assert!(
        job.calls()[2].contains("master run --config=x.toml --db mine.sqlite --worker"),
        "{:?}",
        job.calls()
    );
}

#[test]
fn workers_that_never_listen_or_exit_stop_the_job_before_the_master_starts() {
    let job = Job::new();
    let out = job.run(
        &[],
        &[("FAKE_NO_LISTEN", "1"), ("HEREDITY_STARTUP_SECONDS", "2")],
    );
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("no worker listening") && stderr.contains("after 2 s"),
        "{stderr}"
    );
    assert!(
        !job.calls().iter().any(|c| c.contains("/master ")),
        "{:?}",
        job.calls()
    );
    assert_eq!(job.left_behind(), Vec::<String>::new());

    let job = Job::new();
    let out = job.run(&[], &[("FAKE_WORKERS_EXIT", "1")]);
    assert_eq!(out.status.code(), Some(1), "{}", text(&out));
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(
        stderr.contains("the workers exited before listening"),
        "{stderr}"
    );

    // Outside a job the script says so instead of starting anything.
    let job = Job::new();
    let out = job.run(&[], &[("SLURM_JOB_ID", "")]);
    assert!(!out.status.success(), "{}", text(&out));
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("submit this script with sbatch"),
        "{}",
        text(&out)
    );
    assert!(job.calls().is_empty());
}
