//! A real worker process on 127.0.0.1, killed when dropped so that no test leaks processes.

use crate::binaries::workspace_binary;
use std::io::{BufRead, BufReader, Read};
use std::net::SocketAddr;
use std::process::{Child, Command, ExitStatus, Stdio};
use std::sync::{Arc, Mutex, mpsc};
use std::time::{Duration, Instant};

/// How long a worker may take to print its address (a loaded machine can be slow to start a process).
const STARTUP: Duration = Duration::from_secs(60);

/// A running `worker serve` process.
pub struct WorkerProcess {
    child: Child,
    addr: SocketAddr,
    log: Arc<Mutex<String>>,
}

impl WorkerProcess {
    /// Starts `worker serve --listen 127.0.0.1:0 <args>` with trace logging (a "simulating" line when a
    /// simulation starts, an "evaluated" line when it ends) and waits for its
    /// "listening on ADDR" line.
    ///
    /// # Panics
    /// If the worker cannot start or does not announce its address in time.
    pub fn start(args: &[&str]) -> WorkerProcess {
        let mut child = Command::new(workspace_binary("worker", "worker"))
            .args(["serve", "--listen", "127.0.0.1:0"])
            .args(args)
            .env("RUST_LOG", "worker=trace")
            .stdin(Stdio::null())
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("start the worker binary");
        let log = Arc::new(Mutex::new(String::new()));
        // Drain stderr into the log, so the worker never blocks on a full pipe.
        if let Some(mut stderr) = child.stderr.take() {
            let log = Arc::clone(&log);
            std::thread::spawn(move || {
                let mut buf = [0u8; 4096];
                while let Ok(n) = stderr.read(&mut buf) {
                    if n == 0 {
                        break;
                    }
                    let mut l = log.lock().unwrap_or_else(|e| e.into_inner());
                    l.push_str(&String::from_utf8_lossy(&buf[..n]));
                }
            });
        }
        let (tx, rx) = mpsc::channel();
        if let Some(stdout) = child.stdout.take() {
            std::thread::spawn(move || {
                for line in BufReader::new(stdout).lines() {
                    let Ok(line) = line else { break };
                    if let Some(a) = line.strip_prefix("listening on ") {
                        let _ = tx.send(a.trim().to_string());
                    }
                }
            });
        }
        let mut worker = WorkerProcess {
            child,
            addr: SocketAddr::from(([127, 0, 0, 1], 0)),
            log,
        };
        match rx.recv_timeout(STARTUP) {
            Ok(a) => {
                worker.addr = a
                    .parse()
                    .unwrap_or_else(|e| panic!("worker printed a bad address {a:?}: {e}"));
            }
            Err(_) => panic!(
                "worker did not print its address within {STARTUP:?}; its log:\n{}",
                worker.log()
            ),
        }
        worker
    }

    /// The address it listens on.
    pub fn addr(&self) -> SocketAddr {
        self.addr
    }

    /// `http://ADDR`, for a gRPC channel.
    pub fn url(&self) -> String {
        format!("http://{}", self.addr)
    }

    /// The process id.
    pub fn pid(&self) -> u32 {
        self.child.id()
    }

    /// Everything the worker has logged on stderr so far.
    pub fn log(&self) -> String {
        self.log.lock().unwrap_or_else(|e| e.into_inner()).clone()
    }

    /// Sends SIGTERM: the worker stops accepting work and exits once in-flight evaluations are done.
    pub fn terminate(&self) -> std::io::Result<()> {
        let pid = rustix::process::Pid::from_child(&self.child);
        rustix::process::kill_process(pid, rustix::process::Signal::TERM)?;
        Ok(())
    }

    /// Sends SIGSTOP: the process stops answering while its connections stay open, as a hung node's do.
    pub fn pause(&self) -> std::io::Result<()> {
        self.signal(rustix::process::Signal::STOP)
    }

    /// Sends SIGCONT: a paused process runs again.
    pub fn resume(&self) -> std::io::Result<()> {
        self.signal(rustix::process::Signal::CONT)
    }

    fn signal(&self, signal: rustix::process::Signal) -> std::io::Result<()> {
        let pid = rustix::process::Pid::from_child(&self.child);
        rustix::process::kill_process(pid, signal)?;
        Ok(())
    }

    /// Waits up to `timeout` for the process to exit.
    pub fn wait_for_exit(&mut self, timeout: Duration) -> Option<ExitStatus> {
        let end = Instant::now() + timeout;
        loop {
            match self.child.try_wait() {
                Ok(Some(status)) => return Some(status),
                Ok(None) if Instant::now() < end => std::thread::sleep(Duration::from_millis(20)),
                _ => return None,
            }
        }
    }
}

impl Drop for WorkerProcess {
    fn drop(&mut self) {
        // SIGKILL and reap; an already exited process makes both calls harmless errors.
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}
