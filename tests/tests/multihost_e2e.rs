//! Several hosts, made by the test: the master and each worker in its own network namespace, joined by veth
//! pairs to a bridge on a private subnet (10.213.0.0/24, which exists only inside these namespaces), real
//! TCP between them, TLS with a CA made at test time, client certificates and the shared token. The master
//! finds the workers through a DNS name (the master's namespace has its own hosts file, which `ip netns
//! exec` mounts over /etc/hosts). Mid-run one worker is killed and a third appears behind the name; the
//! database is still the one an undisturbed run gives, bit for bit.
//!
//! Needs root and `ip netns` (CI and the test machines have both); anywhere else it says why and skips, unless
//! `HEREDITY_REQUIRE_NETNS` is set, as `.ci/run` does: there a machine that cannot make the hosts fails.

mod support;

use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use support::certs::{Ca, Validity};
use support::db::{contents, evaluated, read};
use support::{Proc, binary, listening, wait_until};

const SUBNET: &str = "10.213.0";
const NAME: &str = "workers.heredity.test";
const PORT: u16 = 50051;
const TOKEN: &str = "multi-host-token-0123456789abcdef";
const POPULATION: usize = 8;
const GENERATIONS: usize = 8;

/// Network namespaces of this test, deleted (with their hosts files) when dropped, even on a failure.
struct Net {
    prefix: String,
}

fn ip(args: &[&str]) -> Result<(), String> {
    let out = Command::new("ip")
        .args(args)
        .stdin(Stdio::null())
        .output()
        .map_err(|e| format!("cannot run ip: {e}"))?;
    if out.status.success() {
        Ok(())
    } else {
        Err(format!(
            "ip {}: {}",
            args.join(" "),
            String::from_utf8_lossy(&out.stderr).trim()
        ))
    }
}

impl Net {
    /// A bridge in a switch namespace and one namespace per host, `(role, last octet)`.
    fn new(hosts: &[(&str, u8)]) -> Result<Net, String> {
        if !rustix::process::geteuid().is_root() {
            return Err("not running as root".into());
        }
        let net = Net {
            prefix: format!("hrd{}", std::process::id()),
        };
        let sw = net.ns("sw");
        ip(&["netns", "add", &sw])?;
        ip(&["-n", &sw, "link", "add", "br0", "type", "bridge"])?;
        ip(&["-n", &sw, "link", "set", "br0", "up"])?;
        for (role, octet) in hosts {
            let ns = net.ns(role);
            ip(&["netns", "add", &ns])?;
            let port = format!("p-{role}");
            ip(&[
                "-n", &sw, "link", "add", &port, "type", "veth", "peer", "name", "eth0", "netns",
                &ns,
            ])?;
            ip(&["-n", &sw, "link", "set", &port, "master", "br0", "up"])?;
            ip(&[
                "-n",
                &ns,
                "addr",
                "add",
                &format!("{SUBNET}.{octet}/24"),
                "dev",
                "eth0",
            ])?;
            ip(&["-n", &ns, "link", "set", "eth0", "up"])?;
            ip(&["-n", &ns, "link", "set", "lo", "up"])?;
        }
        Ok(net)
    }

    fn ns(&self, role: &str) -> String {
        format!("{}-{role}", self.prefix)
    }

    /// Writes the hosts file of `role`'s namespace: NAME has one A record per address. Written in place
    /// (same inode), so that a process already running in the namespace sees the change.
    fn hosts(&self, role: &str, addrs: &[&str]) {
        let dir = Path::new("/etc/netns").join(self.ns(role));
        std::fs::create_dir_all(&dir).unwrap();
        let mut text = "127.0.0.1 localhost\n".to_string();
        for a in addrs {
            text.push_str(&format!("{a} {NAME}\n"));
        }
        std::fs::write(dir.join("hosts"), text).unwrap();
    }

    /// `program args` run inside `role`'s namespace.
    fn command(&self, role: &str, program: &Path) -> Command {
        let mut c = Command::new("ip");
        c.args(["netns", "exec", &self.ns(role)]).arg(program);
        c
    }
}

impl Drop for Net {
    fn drop(&mut self) {
        for role in ["m", "w1", "w2", "w3", "sw"] {
            let ns = self.ns(role);
            let _ = ip(&["netns", "del", &ns]);
            let _ = std::fs::remove_dir_all(Path::new("/etc/netns").join(&ns));
        }
    }
}

fn config(dir: &Path) -> PathBuf {
    let path = dir.join("multihost.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"multihost\"\nencoding = \"tree\"\nseed = 31\npopulation_size = {POPULATION}\n\
             generations = {GENERATIONS}\ndatabase = \"{}\"\n[sim]\nduration = 2.0\n\
             [dispatch]\nresolve_every = 0.2\nmax_attempts = 5\n",
            dir.join("default.sqlite").display()
        ),
    )
    .unwrap();
    path
}

#[test]
fn master_and_workers_on_separate_hosts_over_tls_survive_a_kill_and_a_join_bit_for_bit() {
    let started = Instant::now();
    let hosts = [("m", 1), ("w1", 11), ("w2", 12), ("w3", 13)];
    let net = match Net::new(&hosts) {
        Ok(n) => n,
        Err(why) => {
            assert!(
                std::env::var_os("HEREDITY_REQUIRE_NETNS").is_none(),
                "cannot make network namespaces ({why}) and HEREDITY_REQUIRE_NETNS is set"
            );
            println!(
                "SKIPPED multi-host test: cannot make network namespaces ({why}); run as root with iproute2"
            );
            return;
        }
    };
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let ca = Ca::new(d, "lab");
    let client = ca.client("master");
    let token = d.join("token");
    heredity_tests::write_secret(&token, TOKEN);
    let cfg = config(d);

    let worker = |role: &str, octet: u8| -> Proc {
        let pair = ca.server(role, &[NAME], Validity::Now);
        let mut cmd = net.command(role, &binary("worker"));
        cmd.args([
            "serve",
            "--listen",
            &format!("{SUBNET}.{octet}:{PORT}"),
            "--concurrency",
            "2",
        ])
        .arg("--tls-cert")
        .arg(&pair.cert)
        .arg("--tls-key")
        .arg(&pair.key)
        .arg("--client-ca")
        .arg(&ca.cert)
        .arg("--token-file")
        .arg(&token)
        .env_remove("HEREDITY_TOKEN")
        .env("RUST_LOG", "worker=debug")
        .stderr(std::fs::File::create(d.join(format!("{role}.log"))).unwrap());
        listening(cmd).unwrap_or_else(|| {
            panic!(
                "worker {role} did not start:\n{}",
                std::fs::read_to_string(d.join(format!("{role}.log"))).unwrap_or_default()
            )
        })
    };
    let mut w1 = worker("w1", 11);
    let _w2 = worker("w2", 12);
    net.hosts("m", &[&format!("{SUBNET}.11"), &format!("{SUBNET}.12")]);

    let db = d.join("multihost.sqlite");
    let log = d.join("master.log");
    let mut master = net.command("m", &binary("master"));
    master
        .args(["run", "--config"])
        .arg(&cfg)
        .arg("--db")
        .arg(&db)
        .args(["--worker", &format!("dns:///{NAME}:{PORT}")])
        .arg("--ca")
        .arg(&ca.cert)
        .arg("--client-cert")
        .arg(&client.cert)
        .arg("--client-key")
        .arg(&client.key)
        .arg("--token-file")
        .arg(&token)
        .env_remove("HEREDITY_TOKEN")
        .env("RUST_LOG", "info")
        .stdin(Stdio::null())
        .stdout(Stdio::null())
        .stderr(std::fs::File::create(&log).unwrap());
    let mut master = Proc {
        child: master.spawn().expect("start master"),
        addr: None,
    };
    let log_text = || std::fs::read_to_string(&log).unwrap_or_default();

    // Mid-run (generation 0 stored, more to come): a third worker appears behind the name, and the first
    // is killed at once, with evaluations in flight.
    let reached = wait_until(Duration::from_secs(60), || {
        db.exists() && evaluated(&db) >= POPULATION as i64
    });
    assert!(reached, "the master never got going:\n{}", log_text());
    let _w3 = worker("w3", 13);
    net.hosts("m", &[&format!("{SUBNET}.12"), &format!("{SUBNET}.13")]);
    w1.kill();
    let at_kill = evaluated(&db);
    assert!(
        at_kill < (POPULATION * GENERATIONS) as i64,
        "the run was over before the kill"
    );

    let finished = wait_until(Duration::from_secs(120), || {
        matches!(master.child.try_wait(), Ok(Some(_)))
    });
    assert!(finished, "the master did not finish:\n{}", log_text());
    let status = master.child.wait().unwrap();
    let text = log_text();
    assert!(status.success(), "master failed:\n{text}");
    assert!(
        text.contains(&format!("{SUBNET}.13")) && text.contains("worker joined"),
        "the third worker was not discovered:\n{text}"
    );
    assert!(!text.contains(TOKEN), "the token was logged");
    let w3_log = std::fs::read_to_string(d.join("w3.log")).unwrap();
    assert!(
        w3_log.contains("evaluated"),
        "the third worker did no work:\n{w3_log}"
    );
    for role in ["w1", "w2", "w3"] {
        let l = std::fs::read_to_string(d.join(format!("{role}.log"))).unwrap();
        assert!(!l.contains("UNAUTHENTICATED"), "{role}:\n{l}");
    }

    // Nothing lost, nothing pending, no evaluation given up on.
    let c = read(&db).unwrap();
    let retried = c.individuals.iter().filter(|i| i.attempts > 1).count();
    assert_eq!(c.individuals.len(), POPULATION * GENERATIONS);
    assert!(c.experiments.iter().all(|e| e.finished));
    assert!(c.generations.iter().all(|g| g.completed));
    for i in &c.individuals {
        assert_ne!(
            i.status,
            lineage::Status::Pending,
            "{} never evaluated",
            i.id
        );
        if let Some((code, m)) = &i.failure {
            assert_eq!(
                *code,
                Some(lineage::FailureCode::Simulation),
                "{}: {m}",
                i.id
            );
        }
    }

    // The same config, undisturbed, on local workers.
    let quiet = d.join("undisturbed.sqlite");
    let out = Command::new(binary("master"))
        .args(["run", "--config"])
        .arg(&cfg)
        .arg("--db")
        .arg(&quiet)
        .args(["--local-workers", "2"])
        .env_remove("HEREDITY_TOKEN")
        .stdin(Stdio::null())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_eq!(
        contents(&db),
        contents(&quiet),
        "the disturbed multi-host run differs"
    );
    println!(
        "multi-host run: {} evaluations, {at_kill} stored when worker 1 was killed, {retried} retried \
         elsewhere, {:.1} s in all",
        POPULATION * GENERATIONS,
        started.elapsed().as_secs_f64()
    );
    // Dropped in reverse order: the processes, then the namespaces.
}
