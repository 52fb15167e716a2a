//! docker/slurm/heredity.sbatch under a real Slurm. The test makes a private cluster: its own munged (key
//! and socket in a temporary folder), a slurmctld and two slurmd nodes, each daemon in its own network
//! namespace with its own address and host name (joined by a bridge, as in multihost_e2e.rs), the config,
//! state, spool, pid and log files in the temporary folder. It submits the project's script with
//! `study --config experiments/paper-study.toml --scale smoke` as a user would, and checks that
//! - the job ends COMPLETED with exit code 0 and no task is killed on the way out (the workers' step ends
//!   on the script's signal, without srun's "forcing job termination");
//! - its databases (every run in flight) equal those of `master study --local-workers` on the same study,
//!   bit for bit;
//! - a job with three runs in flight (`--concurrent-runs 3`) cancelled with scancel once a generation is
//!   stored, then submitted again, ends with the same databases, and the cancelled job leaves no token
//!   behind.
//!
//! Needs root, iproute2, util-linux and Debian's `slurm-wlm` and `munge`; anywhere else it says why and
//! skips, unless `HEREDITY_REQUIRE_SLURM` is set, as `.ci/run` does: there a missing Slurm is a failure.
//! Every process it starts (the daemons, and through them the jobs) runs in its namespaces, and all of them
//! are killed by pid when the test ends, passed or failed.

mod support;

use std::ffi::OsStr;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};
use support::db::{contents, evaluated, read};
use support::{Proc, binary};

/// Set by `.ci/run`: a machine that cannot run the cluster fails the test instead of skipping it.
const REQUIRE: &str = "HEREDITY_REQUIRE_SLURM";
/// The cluster's private subnet; it exists only inside the test's namespaces.
const SUBNET: &str = "10.214.0";
const CONTROLLER: (&str, u8) = ("controller", 1);
const NODES: [(&str, u8); 2] = [("node1", 11), ("node2", 12)];
/// The whole test once the binaries are built, cluster start to the last comparison; a job or daemon not
/// done by then fails it.
const BUDGET: Duration = Duration::from_secs(600);
const ARMS: [&str; 3] = ["tree", "lsystem", "hybrid"];
/// What srun prints when it kills a step instead of letting it end.
const FORCED: [&str; 4] = [
    "forcing job termination",
    "Job step aborted",
    "Killed",
    "CANCELLED",
];

/// The programs the cluster is made of, found on the PATH or in the system folders.
struct Tools {
    munged: PathBuf,
    slurmctld: PathBuf,
    slurmd: PathBuf,
    sbatch: PathBuf,
    scontrol: PathBuf,
    scancel: PathBuf,
    sinfo: PathBuf,
    ip: PathBuf,
    nsenter: PathBuf,
    unshare: PathBuf,
}

fn find(program: &str) -> Option<PathBuf> {
    let path = std::env::var_os("PATH").unwrap_or_default();
    std::env::split_paths(&path)
        .chain(["/usr/sbin", "/usr/bin", "/sbin", "/bin"].map(PathBuf::from))
        .map(|d| d.join(program))
        .find(|p| p.is_file())
}

impl Tools {
    /// The tools, or why the cluster cannot be made here.
    fn find() -> Result<Tools, String> {
        if !rustix::process::geteuid().is_root() {
            return Err("not running as root (the nodes are network namespaces)".into());
        }
        let need = |program: &str, package: &str| {
            find(program).ok_or_else(|| format!("no {program} (apt-get install {package})"))
        };
        Ok(Tools {
            munged: need("munged", "munge")?,
            slurmctld: need("slurmctld", "slurm-wlm")?,
            slurmd: need("slurmd", "slurm-wlm")?,
            sbatch: need("sbatch", "slurm-wlm")?,
            scontrol: need("scontrol", "slurm-wlm")?,
            scancel: need("scancel", "slurm-wlm")?,
            sinfo: need("sinfo", "slurm-wlm")?,
            ip: need("ip", "iproute2")?,
            nsenter: need("nsenter", "util-linux")?,
            unshare: need("unshare", "util-linux")?,
        })
    }
}

fn run(cmd: &mut Command) -> Output {
    cmd.stdin(Stdio::null())
        .output()
        .unwrap_or_else(|e| panic!("cannot run {cmd:?}: {e}"))
}

fn ok(cmd: &mut Command) -> String {
    let out = run(cmd);
    assert!(
        out.status.success(),
        "{cmd:?} failed ({}):\n{}{}",
        out.status,
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// Polls `f` every 200 ms until it gives a value or `end` passes.
fn poll<T>(end: Instant, mut f: impl FnMut() -> Option<T>) -> Option<T> {
    loop {
        if let Some(v) = f() {
            return Some(v);
        }
        if Instant::now() >= end {
            return None;
        }
        std::thread::sleep(Duration::from_millis(200));
    }
}

/// The last lines of a log file, for a failure message.
fn tail(path: &Path) -> String {
    let text = std::fs::read_to_string(path).unwrap_or_default();
    let lines: Vec<&str> = text.lines().collect();
    let from = lines.len().saturating_sub(40);
    format!("--- {}:\n{}", path.display(), lines[from..].join("\n"))
}

/// A Slurm job's state as scontrol reports it.
struct JobState {
    state: String,
    exit_code: String,
}

impl JobState {
    fn done(&self) -> bool {
        !matches!(
            self.state.as_str(),
            "PENDING" | "CONFIGURING" | "RUNNING" | "COMPLETING" | "SUSPENDED" | "REQUEUED"
        )
    }
}

/// munged, slurmctld and the slurmd of each node; killed, with everything the jobs started, when dropped.
struct Cluster {
    tools: Tools,
    dir: PathBuf,
    prefix: String,
    munged: Option<Child>,
    daemons: Vec<Child>,
}

impl Cluster {
    fn ns(&self, role: &str) -> String {
        format!("{}-{role}", self.prefix)
    }

    fn roles() -> impl Iterator<Item = (&'static str, u8)> {
        std::iter::once(CONTROLLER).chain(NODES)
    }

    fn conf(&self) -> PathBuf {
        self.dir.join("slurm.conf")
    }

    fn munge_socket(&self) -> PathBuf {
        self.dir.join("munge/socket")
    }

    fn ip(&self, args: &[&str]) {
        ok(Command::new(&self.tools.ip).args(args));
    }

    /// Starts the cluster in `dir` (a folder every user may search: munged refuses a socket below one that
    /// is not) and waits until both nodes are idle.
    fn start(tools: Tools, dir: &Path, end: Instant) -> Cluster {
        for sub in ["munge", "munge-key", "state", "run", "log"] {
            std::fs::create_dir_all(dir.join(sub)).unwrap();
        }
        for (node, _) in NODES {
            std::fs::create_dir_all(dir.join("spool").join(node)).unwrap();
        }
        let mut cluster = Cluster {
            tools,
            dir: dir.to_path_buf(),
            prefix: format!("hsl{}", std::process::id()),
            munged: None,
            daemons: Vec::new(),
        };
        cluster.network();
        cluster.munge(end);
        std::fs::write(cluster.conf(), cluster.slurm_conf()).unwrap();
        let hosts: String = Cluster::roles()
            .map(|(role, octet)| format!("{SUBNET}.{octet} {role}\n"))
            .collect();
        std::fs::write(dir.join("hosts"), format!("127.0.0.1 localhost\n{hosts}")).unwrap();

        let slurmctld = cluster.tools.slurmctld.clone();
        cluster.daemon(CONTROLLER.0, &slurmctld, "slurmctld.out");
        let up = poll(end.min(Instant::now() + Duration::from_secs(60)), || {
            run(cluster.client(&cluster.tools.scontrol).arg("ping"))
                .status
                .success()
                .then_some(())
        });
        assert!(
            up.is_some(),
            "slurmctld did not answer in 60 s\n{}",
            tail(&dir.join("log/slurmctld.out"))
        );
        let slurmd = cluster.tools.slurmd.clone();
        for (node, _) in NODES {
            cluster.daemon(node, &slurmd, &format!("slurmd-{node}.out"));
        }
        let mut states = String::new();
        let idle = poll(end.min(Instant::now() + Duration::from_secs(60)), || {
            let out = run(cluster.client(&cluster.tools.sinfo).args([
                "--noheader",
                "--Node",
                "--format=%N %t",
            ]));
            states = String::from_utf8_lossy(&out.stdout).into_owned();
            let idle = states.lines().filter(|l| l.ends_with(" idle")).count();
            (idle == NODES.len()).then_some(())
        });
        assert!(
            idle.is_some(),
            "the nodes did not come up idle in 60 s: {states}\n{}\n{}",
            tail(&dir.join("log/slurmd-node1.out")),
            tail(&dir.join("log/slurmctld.log"))
        );
        cluster
    }

    /// A bridge in a switch namespace, and a namespace with an address on it for each daemon.
    fn network(&mut self) {
        let sw = self.ns("sw");
        self.ip(&["netns", "add", &sw]);
        self.ip(&["-n", &sw, "link", "add", "br0", "type", "bridge"]);
        self.ip(&["-n", &sw, "link", "set", "br0", "up"]);
        for (role, octet) in Cluster::roles() {
            let ns = self.ns(role);
            let port = format!("p-{role}");
            self.ip(&["netns", "add", &ns]);
            self.ip(&[
                "-n", &sw, "link", "add", &port, "type", "veth", "peer", "name", "eth0", "netns",
                &ns,
            ]);
            self.ip(&["-n", &sw, "link", "set", &port, "master", "br0", "up"]);
            let addr = format!("{SUBNET}.{octet}/24");
            self.ip(&["-n", &ns, "addr", "add", &addr, "dev", "eth0"]);
            self.ip(&["-n", &ns, "link", "set", "eth0", "up"]);
            self.ip(&["-n", &ns, "link", "set", "lo", "up"]);
        }
    }

    /// munged with a key of its own, on a socket of its own (slurm.conf's AuthInfo points there). A path
    /// socket: the daemons reach it from their namespaces.
    fn munge(&mut self, end: Instant) {
        use std::os::unix::fs::PermissionsExt;
        let key = self.dir.join("munge-key/munge.key");
        let mut bytes = vec![0u8; 1024];
        std::io::Read::read_exact(
            &mut std::fs::File::open("/dev/urandom").unwrap(),
            &mut bytes,
        )
        .unwrap();
        std::fs::write(&key, bytes).unwrap();
        std::fs::set_permissions(&key, std::fs::Permissions::from_mode(0o600)).unwrap();
        std::fs::set_permissions(
            self.dir.join("munge-key"),
            std::fs::Permissions::from_mode(0o700),
        )
        .unwrap();
        let m = self.dir.join("munge");
        let child = Command::new(&self.tools.munged)
            .arg("--foreground")
            .arg(format!("--socket={}", self.munge_socket().display()))
            .arg(format!("--key-file={}", key.display()))
            .arg(format!("--log-file={}", m.join("munged.log").display()))
            .arg(format!("--pid-file={}", m.join("munged.pid").display()))
            .arg(format!("--seed-file={}", m.join("munged.seed").display()))
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(m.join("munged.err")).unwrap())
            .spawn()
            .expect("start munged");
        self.munged = Some(child);
        let up = poll(end.min(Instant::now() + Duration::from_secs(30)), || {
            self.munge_socket().exists().then_some(())
        });
        assert!(
            up.is_some(),
            "munged made no socket in 30 s\n{}\n{}",
            tail(&m.join("munged.err")),
            tail(&m.join("munged.log"))
        );
    }

    fn slurm_conf(&self) -> String {
        let d = self.dir.display();
        let nodes: String = NODES
            .iter()
            .map(|(n, octet)| {
                format!("NodeName={n} NodeAddr={SUBNET}.{octet} CPUs=2 State=UNKNOWN\n")
            })
            .collect();
        format!(
            "ClusterName=heredity-test\n\
             SlurmctldHost={ctl}({SUBNET}.{octet})\n\
             SlurmUser=root\n\
             SlurmdUser=root\n\
             AuthType=auth/munge\n\
             CredType=cred/munge\n\
             AuthInfo=socket={socket}\n\
             StateSaveLocation={d}/state\n\
             SlurmdSpoolDir={d}/spool/%n\n\
             SlurmctldPidFile={d}/run/slurmctld.pid\n\
             SlurmdPidFile={d}/run/slurmd-%n.pid\n\
             SlurmctldLogFile={d}/log/slurmctld.log\n\
             SlurmdLogFile={d}/log/slurmd-%n.log\n\
             # Nothing that needs cgroups, which a container may not have to give: tasks are found by\n\
             # their parent process ids.\n\
             ProctrackType=proctrack/linuxproc\n\
             TaskPlugin=task/none\n\
             JobAcctGatherType=jobacct_gather/none\n\
             AccountingStorageType=accounting_storage/none\n\
             JobCompType=jobcomp/none\n\
             MpiDefault=none\n\
             SwitchType=switch/none\n\
             MailProg=/bin/true\n\
             SchedulerType=sched/builtin\n\
             SelectType=select/cons_tres\n\
             SelectTypeParameters=CR_CPU\n\
             # Two CPUs a node whatever the machine has, so that two jobs of one CPU a node run at once.\n\
             SlurmdParameters=config_overrides\n\
             ReturnToService=2\n\
             # Finished jobs stay in scontrol for the test to read.\n\
             MinJobAge=3600\n\
             # A cancelled job's tasks get 5 s from SIGTERM to SIGKILL, not 30.\n\
             KillWait=5\n\
             {nodes}\
             PartitionName=test Nodes=ALL Default=YES MaxTime=INFINITE State=UP\n",
            ctl = CONTROLLER.0,
            octet = CONTROLLER.1,
            socket = self.munge_socket().display(),
        )
    }

    /// `program` in `role`'s namespaces: its network namespace, and a host name and /etc/hosts of its own
    /// (a mount namespace of its own; nothing outside sees the mount). Every step exec()s the next, so
    /// the child's pid is the program's.
    fn in_namespace(&self, role: &str, program: &Path) -> Command {
        let mut c = Command::new(&self.tools.nsenter);
        c.arg(format!("--net=/run/netns/{}", self.ns(role)))
            .arg(&self.tools.unshare)
            .args(["--uts", "--mount", "--", "sh", "-c"])
            .arg(r#"hostname "$0" && mount --bind "$1" /etc/hosts && shift && exec "$@""#)
            .arg(role)
            .arg(self.dir.join("hosts"))
            .arg(program)
            .env("SLURM_CONF", self.conf());
        c
    }

    /// Starts a daemon in the foreground in `role`'s namespaces, its output in log/LOG.
    fn daemon(&mut self, role: &str, program: &Path, log: &str) {
        let log = std::fs::File::create(self.dir.join("log").join(log)).unwrap();
        let child = self
            .in_namespace(role, program)
            .arg("-D")
            .arg("-f")
            .arg(self.conf())
            .stdin(Stdio::null())
            .stdout(log.try_clone().unwrap())
            .stderr(log)
            .spawn()
            .unwrap_or_else(|e| panic!("cannot start {}: {e}", program.display()));
        self.daemons.push(child);
    }

    /// A Slurm client command, run from the controller's network namespace (the only way to the cluster).
    fn client(&self, program: &Path) -> Command {
        let mut c = Command::new(&self.tools.nsenter);
        c.arg(format!("--net=/run/netns/{}", self.ns(CONTROLLER.0)))
            .arg(program)
            .env("SLURM_CONF", self.conf());
        c
    }

    /// `sbatch docker/slurm/heredity.sbatch ARGS` from `submit`, one CPU a node on both nodes, `env` added
    /// to the job's environment (sbatch exports the submitting one); the job's id.
    fn submit(
        &self,
        submit: &Path,
        output: &Path,
        env: &[(&str, &OsStr)],
        args: &[&str],
    ) -> String {
        let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docker/slurm/heredity.sbatch");
        let mut cmd = self.client(&self.tools.sbatch);
        cmd.args(["--parsable", "--nodes=2", "--cpus-per-task=1", "--time=20"])
            .arg(format!("--output={}", output.display()))
            .arg(format!("--chdir={}", submit.display()))
            .arg(script)
            .args(args)
            .env("RUST_LOG", "info")
            .env_remove("HEREDITY_TOKEN");
        // A test run inside a Slurm job must not hand that job's settings to this cluster's.
        for (k, _) in std::env::vars_os() {
            if k.to_string_lossy().starts_with("SLURM_") && k != "SLURM_CONF" {
                cmd.env_remove(k);
            }
        }
        for (k, v) in env {
            cmd.env(k, v);
        }
        let out = ok(&mut cmd);
        let id = out.trim().split(';').next().unwrap_or_default().to_string();
        assert!(
            !id.is_empty() && id.bytes().all(|b| b.is_ascii_digit()),
            "sbatch printed {out:?}"
        );
        id
    }

    /// The job's state; `None` while scontrol cannot say (a busy controller answers late).
    fn state(&self, job: &str) -> Option<JobState> {
        let out = run(self
            .client(&self.tools.scontrol)
            .args(["--oneliner", "show", "job", job]));
        if !out.status.success() {
            return None;
        }
        let text = String::from_utf8_lossy(&out.stdout);
        let field = |name: &str| {
            text.split_whitespace()
                .find_map(|f| f.strip_prefix(name))
                .unwrap_or_default()
                .to_string()
        };
        Some(JobState {
            state: field("JobState="),
            exit_code: field("ExitCode="),
        })
    }

    /// Waits until the job is over and nothing it started runs any more.
    fn wait(&self, job: &str, output: &Path, end: Instant) -> JobState {
        let state = poll(end, || self.state(job).filter(JobState::done));
        let Some(state) = state else {
            panic!(
                "job {job} did not end within the test's {BUDGET:?}\n{}",
                tail(output)
            )
        };
        let quiet = poll(end, || {
            self.job_processes(Some(job)).is_empty().then_some(())
        });
        assert!(
            quiet.is_some(),
            "job {job} is over but processes of it still run: {:?}",
            self.job_processes(Some(job))
        );
        state
    }

    fn cancel(&self, job: &str) {
        ok(self.client(&self.tools.scancel).arg(job));
    }

    fn pids(&self, role: &str) -> Vec<i32> {
        let out = run(Command::new(&self.tools.ip).args(["netns", "pids", &self.ns(role)]));
        String::from_utf8_lossy(&out.stdout)
            .split_whitespace()
            .filter_map(|p| p.parse().ok())
            .collect()
    }

    /// Processes in the nodes' namespaces other than their slurmd: the jobs' steps and tasks; with `job`,
    /// only those of that job (its tasks and batch script, which have SLURM_JOB_ID=JOB in their
    /// environment).
    fn job_processes(&self, job: Option<&str>) -> Vec<i32> {
        let daemons: Vec<i32> = self
            .daemons
            .iter()
            .map(|c| i32::try_from(c.id()).unwrap())
            .collect();
        NODES
            .iter()
            .flat_map(|(n, _)| self.pids(n))
            .filter(|p| !daemons.contains(p))
            .filter(|p| {
                job.is_none_or(|job| {
                    let environ = std::fs::read(format!("/proc/{p}/environ")).unwrap_or_default();
                    let want = format!("SLURM_JOB_ID={job}");
                    environ.split(|b| *b == 0).any(|v| v == want.as_bytes())
                })
            })
            .collect()
    }
}

impl Drop for Cluster {
    fn drop(&mut self) {
        // Everything the cluster started runs in its namespaces (slurmd's children are the steps, the
        // workers and the masters), so killing each process there, by pid, stops the jobs too; again until
        // none is left, as a daemon may fork while the others die.
        for _ in 0..50 {
            let pids: Vec<i32> = Cluster::roles().flat_map(|(r, _)| self.pids(r)).collect();
            if pids.is_empty() {
                break;
            }
            for p in pids {
                if let Some(pid) = rustix::process::Pid::from_raw(p) {
                    let _ = rustix::process::kill_process(pid, rustix::process::Signal::KILL);
                }
            }
            std::thread::sleep(Duration::from_millis(100));
        }
        for c in &mut self.daemons {
            let _ = c.kill();
            let _ = c.wait();
        }
        if let Some(m) = &mut self.munged {
            let _ = m.kill();
            let _ = m.wait();
        }
        for (role, _) in Cluster::roles() {
            let _ = run(Command::new(&self.tools.ip).args(["netns", "del", &self.ns(role)]));
        }
        let _ = run(Command::new(&self.tools.ip).args(["netns", "del", &self.ns("sw")]));
    }
}

/// The study's command line after `sbatch heredity.sbatch` (and after `master` for the local run).
fn study_args(out: &Path) -> Vec<String> {
    let study = Path::new(env!("CARGO_MANIFEST_DIR")).join("../experiments/paper-study.toml");
    [
        "study",
        "--config",
        study.to_str().unwrap(),
        "--scale",
        "smoke",
        "--out",
        out.to_str().unwrap(),
    ]
    .map(String::from)
    .into()
}

/// The folder HEREDITY_BIN names: the one cargo built the binaries into, or, when `HEREDITY_*_BIN` put
/// them in several, one of links to them (the master then finds analysis through HEREDITY_ANALYSIS).
fn bin_folder(dir: &Path) -> PathBuf {
    let bins = ["worker", "master", "analysis"].map(|b| (b, binary(b)));
    let first = bins[0].1.parent().unwrap().to_path_buf();
    if bins
        .iter()
        .all(|(_, p)| p.parent() == Some(first.as_path()))
    {
        return first;
    }
    let links = dir.join("bin");
    std::fs::create_dir_all(&links).unwrap();
    for (name, path) in &bins {
        std::os::unix::fs::symlink(path, links.join(name)).unwrap();
    }
    links
}

fn strs(args: &[String]) -> Vec<&str> {
    args.iter().map(String::as_str).collect()
}

fn names_in(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    names
}

/// A job that ran the study to its end: COMPLETED with exit code 0, the workers up on both nodes, stopped
/// without a kill, the token and the workers' logs gone from the submit folder.
fn assert_clean(job: &str, state: &JobState, output: &Path, submit: &Path) {
    let text = std::fs::read_to_string(output).unwrap_or_default();
    assert_eq!(
        (state.state.as_str(), state.exit_code.as_str()),
        ("COMPLETED", "0:0"),
        "job {job}:\n{text}"
    );
    assert!(
        text.contains("heredity: 2 workers listening on port ")
            && text.contains(": node1 node2")
            && text.contains("study complete")
            && text.contains("heredity: master exited with status 0"),
        "job {job}:\n{text}"
    );
    for forced in FORCED {
        assert!(
            !text.contains(forced),
            "job {job} printed {forced:?}:\n{text}"
        );
    }
    assert_eq!(names_in(submit), Vec::<String>::new(), "job {job}");
}

#[test]
fn the_sbatch_script_runs_a_study_to_the_local_runs_databases_and_resumes_after_scancel() {
    let tools = match Tools::find() {
        Ok(t) => t,
        Err(why) => {
            assert!(
                std::env::var_os(REQUIRE).is_none(),
                "cannot make a Slurm cluster ({why}) and {REQUIRE} is set"
            );
            println!(
                "SKIPPED Slurm test: cannot make a Slurm cluster ({why}); .ci/run installs slurm-wlm \
                 and munge and sets {REQUIRE}"
            );
            return;
        }
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    // munged wants every folder above its socket searchable by all; the tempdir is 0700.
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(d, std::fs::Permissions::from_mode(0o755)).unwrap();
    }
    // Built (if need be) before the cluster starts, so that no job waits for cargo.
    let bin = bin_folder(d);
    let analysis = binary("analysis");
    let started = Instant::now();
    let end = started + BUDGET;
    let cluster = Cluster::start(tools, &d.join("cluster"), end);

    // The reference, meanwhile: the same study on local workers.
    let local = d.join("local");
    let mut reference = Proc {
        child: Command::new(binary("master"))
            .args(study_args(&local))
            .args(["--local-workers", "2"])
            .env("HEREDITY_ANALYSIS", &analysis)
            .stdin(Stdio::null())
            .stdout(Stdio::null())
            .stderr(std::fs::File::create(d.join("local.log")).unwrap())
            .spawn()
            .expect("start the local study"),
        addr: None,
    };

    // Two jobs at once, one CPU a node each: the workers of the second on another port.
    let env = [
        ("HEREDITY_BIN", bin.as_os_str()),
        ("HEREDITY_ANALYSIS", analysis.as_os_str()),
    ];
    let (submit_a, submit_b) = (d.join("submit-a"), d.join("submit-b"));
    std::fs::create_dir(&submit_a).unwrap();
    std::fs::create_dir(&submit_b).unwrap();
    let (out_a, out_b) = (d.join("a"), d.join("b"));
    let args_a = study_args(&out_a);
    // The second keeps three runs in flight (the first, every run): with all nine, every run's first
    // generation ends only as the last of all of them does, about half way, too late to cancel it at.
    let mut args_b = study_args(&out_b);
    args_b.extend(["--concurrent-runs".to_string(), "3".to_string()]);
    let env_b = [env[0], env[1], ("HEREDITY_PORT", OsStr::new("50061"))];
    let log_a = d.join("job-a.out");
    let a = cluster.submit(&submit_a, &log_a, &env, &strs(&args_a));
    let log_b = d.join("job-b.out");
    let b = cluster.submit(&submit_b, &log_b, &env_b, &strs(&args_b));

    // The second is cancelled once the first generation of its first arm is stored.
    let first = out_b.join("tree.sqlite");
    let stored = poll(end, || {
        let c = read(&first).ok()?;
        c.generations.iter().any(|g| g.completed).then_some(())
    });
    assert!(
        stored.is_some(),
        "job {b} stored no generation\n{}",
        tail(&log_b)
    );
    cluster.cancel(&b);
    let cancelled = cluster.wait(&b, &log_b, end);
    assert_eq!(cancelled.state, "CANCELLED", "job {b}\n{}", tail(&log_b));
    assert!(
        !out_b.join("report").exists(),
        "cancelled too late: job {b} had finished the study"
    );
    // Its EXIT trap ran: no token (nor worker log) left for anyone to read.
    assert_eq!(names_in(&submit_b), Vec::<String>::new(), "job {b}");
    let at_cancel = evaluated(&first);

    // Submitted again, it finishes what is missing.
    let log_c = d.join("job-b-again.out");
    let c = cluster.submit(&submit_b, &log_c, &env_b, &strs(&args_b));
    let state_a = cluster.wait(&a, &log_a, end);
    assert_clean(&a, &state_a, &log_a, &submit_a);
    let state_c = cluster.wait(&c, &log_c, end);
    assert_clean(&c, &state_c, &log_c, &submit_b);
    // Both jobs over, the nodes run nothing but their slurmd.
    let idle = poll(end, || cluster.job_processes(None).is_empty().then_some(()));
    assert!(
        idle.is_some(),
        "processes left on the nodes: {:?}",
        cluster.job_processes(None)
    );
    let resumed = std::fs::read_to_string(&log_c).unwrap();
    assert!(
        resumed.contains("already_done=") && !resumed.contains("already_done=0 "),
        "job {c} did not resume the study:\n{resumed}"
    );

    let done = poll(end, || reference.child.try_wait().unwrap());
    let status = done.unwrap_or_else(|| panic!("the local study did not end within {BUDGET:?}"));
    assert!(status.success(), "{}", tail(&d.join("local.log")));

    for arm in ARMS {
        let want = contents(&local.join(format!("{arm}.sqlite")));
        assert!(
            !want.is_empty(),
            "arm {arm}: the local study stored nothing"
        );
        assert_eq!(
            contents(&out_a.join(format!("{arm}.sqlite"))),
            want,
            "arm {arm}: Slurm job {a} vs local workers"
        );
        assert_eq!(
            contents(&out_b.join(format!("{arm}.sqlite"))),
            want,
            "arm {arm}: Slurm job {b} cancelled ({at_cancel} of its first arm's individuals stored) and \
             submitted again as {c}, vs local workers"
        );
    }
    let table = |out: &Path| {
        std::fs::read_to_string(out.join("report/tables/first_generation.csv")).unwrap()
    };
    assert_eq!(table(&out_a), table(&local), "the reports differ");
    println!(
        "Slurm jobs {a}, {b} (cancelled) and {c} on 2 nodes, {} s in all",
        started.elapsed().as_secs()
    );
}
