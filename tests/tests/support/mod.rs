//! Real processes for end-to-end tests: the workspace's binaries, started on loopback, killed on drop.
#![allow(dead_code)]

pub mod browser;
pub mod certs;
pub mod db;

use std::io::{BufRead, BufReader};
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};
use std::time::{Duration, Instant};

/// A workspace binary of this test's profile, built first if missing or stale.
pub fn binary(name: &str) -> PathBuf {
    heredity_tests::workspace_binary(name, name)
}

/// Runs the workspace's `analysis` binary with `args` and returns what it did.
pub fn analysis(args: &[&str]) -> Output {
    Command::new(binary("analysis"))
        .args(args)
        .output()
        .expect("run analysis")
}

/// The file names in `dir`, sorted.
pub fn file_names(dir: &Path) -> Vec<String> {
    let mut names: Vec<String> = std::fs::read_dir(dir)
        .expect("read the folder")
        .map(|e| {
            e.expect("a folder entry")
                .file_name()
                .to_string_lossy()
                .into_owned()
        })
        .collect();
    names.sort();
    names
}

/// A child process killed (SIGKILL) when dropped.
pub struct Proc {
    pub child: Child,
    pub addr: Option<String>,
}

impl Proc {
    /// Kills the process at once (kill -9) and reaps it.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }

    /// The process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// `http://ADDR` of a worker.
    pub fn url(&self) -> String {
        format!(
            "http://{}",
            self.addr.as_deref().expect("a listening process")
        )
    }
}

impl Drop for Proc {
    fn drop(&mut self) {
        self.kill();
    }
}

/// Starts a worker on `listen` (e.g. 127.0.0.1:0) and waits until it prints its address.
pub fn start_worker(listen: &str, concurrency: usize) -> Proc {
    let mut cmd = Command::new(binary("worker"));
    cmd.args(["serve", "--listen", listen, "--concurrency"])
        .arg(concurrency.to_string())
        .stderr(Stdio::null());
    listening(cmd).expect("worker exited before listening")
}

/// Runs `cmd` (a worker serve command line, stdout captured here) and waits until it prints the address it
/// listens on; `None` if it exits first. Its stderr goes wherever `cmd` says.
pub fn listening(mut cmd: Command) -> Option<Proc> {
    let mut child = cmd
        .stdin(Stdio::null())
        .stdout(Stdio::piped())
        .spawn()
        .expect("start worker");
    let stdout = child.stdout.take().expect("worker stdout");
    let mut lines = BufReader::new(stdout).lines();
    let addr = loop {
        match lines.next() {
            Some(Ok(line)) => {
                if let Some(a) = line.strip_prefix("listening on ") {
                    break a.trim().to_string();
                }
            }
            _ => {
                let _ = child.wait();
                return None;
            }
        }
    };
    // Keep draining so the worker never blocks on a full pipe.
    std::thread::spawn(move || for _ in lines {});
    Some(Proc {
        child,
        addr: Some(addr),
    })
}

/// Runs the master to completion with `args`, capturing its output.
pub fn master(args: &[&str]) -> Output {
    Command::new(binary("master"))
        .args(args)
        .env("RUST_LOG", "info")
        .stdin(Stdio::null())
        .output()
        .expect("run master")
}

/// [`master`], panicking with the master's stderr unless it succeeds.
pub fn master_ok(args: &[&str]) -> Output {
    let out = master(args);
    assert!(
        out.status.success(),
        "master {args:?} failed: {}",
        String::from_utf8_lossy(&out.stderr)
    );
    out
}

/// Writes the config `NAME.toml` in `dir` (experiment `e2e-NAME`, database `NAME.sqlite` beside it, then the
/// TOML `rest`), runs the master on two local workers to completion and returns the database's path; panics
/// with the master's stderr if the run fails.
pub fn run_two_workers(dir: &Path, name: &str, rest: &str) -> PathBuf {
    let cfg = dir.join(format!("{name}.toml"));
    let db = dir.join(format!("{name}.sqlite"));
    let text = format!(
        "name = \"e2e-{name}\"\ndatabase = \"{}\"\n{rest}",
        db.display()
    );
    std::fs::write(&cfg, text).expect("write the config");
    let cfg = cfg.to_str().expect("a UTF-8 temporary path");
    master_ok(&["run", "--config", cfg, "--local-workers", "2"]);
    db
}

/// Starts the master in the background with `args`, its stderr captured to `log`.
pub fn spawn_master(args: &[&str], log: &Path) -> Proc {
    let child = Command::new(binary("master"))
        .args(args)
        .env("RUST_LOG", "info")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(log).expect("log file"))
        .spawn()
        .expect("start master");
    Proc { child, addr: None }
}

/// Polls `f` every 20 ms until it returns true or `timeout` passes.
pub fn wait_until(timeout: Duration, mut f: impl FnMut() -> bool) -> bool {
    let end = Instant::now() + timeout;
    while Instant::now() < end {
        if f() {
            return true;
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    false
}
