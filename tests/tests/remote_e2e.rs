//! Workers across machines, on 127.0.0.1: the shared token, TLS with certificates made at test time, and
//! `dns:///` workers. Every bad setup stops the master at start-up with a message naming the problem, in
//! bounded time, before it writes a byte; a good one gives the database local workers give.

mod support;

use proto::v1::InfoRequest;
use proto::v1::worker_client::WorkerClient;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};
use support::certs::{Ca, Validity};
use support::db::contents;
use support::{Proc, binary, listening};

const TOKEN: &str = "e2e-shared-token-0123456789abcdef";
/// Start-up errors must come well within this.
const BOUND: Duration = Duration::from_secs(30);

fn config(dir: &Path) -> PathBuf {
    let path = dir.join("remote.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"remote\"\nencoding = \"tree\"\nseed = 21\npopulation_size = 6\ngenerations = 2\n\
             database = \"{}\"\n[sim]\nduration = 1.0\n",
            dir.join("default.sqlite").display()
        ),
    )
    .unwrap();
    path
}

fn token_file(dir: &Path, name: &str, token: &str) -> PathBuf {
    let p = dir.join(name);
    heredity_tests::write_secret(&p, format!("{token}\n"));
    p
}

/// `worker serve --listen 127.0.0.1:0 ARGS`, stderr to `log`.
fn worker(args: &[&str], log: &Path) -> Proc {
    let mut cmd = Command::new(binary("worker"));
    cmd.args(["serve", "--listen", "127.0.0.1:0", "--concurrency", "2"])
        .args(args)
        .env_remove("HEREDITY_TOKEN")
        // One line per evaluation, to tell which worker did what.
        .env("RUST_LOG", "worker=debug")
        .stderr(std::fs::File::create(log).unwrap());
    listening(cmd).unwrap_or_else(|| {
        panic!(
            "worker {args:?} did not start:\n{}",
            std::fs::read_to_string(log).unwrap_or_default()
        )
    })
}

fn port(w: &Proc) -> &str {
    w.addr.as_deref().unwrap().rsplit_once(':').unwrap().1
}

struct Outcome {
    ok: bool,
    stderr: String,
    took: Duration,
}

/// `master run --config CFG --db DB ARGS` with `env`, to the end.
fn master(cfg: &Path, db: &Path, args: &[&str], env: &[(&str, &str)]) -> Outcome {
    let exe = binary("master");
    let t = Instant::now();
    let out = Command::new(exe)
        .args(["run", "--config"])
        .arg(cfg)
        .arg("--db")
        .arg(db)
        .args(args)
        .env_remove("HEREDITY_TOKEN")
        .envs(env.iter().copied())
        .env("RUST_LOG", "info")
        .stdin(Stdio::null())
        .output()
        .expect("run master");
    Outcome {
        ok: out.status.success(),
        stderr: String::from_utf8_lossy(&out.stderr).into_owned(),
        took: t.elapsed(),
    }
}

/// A master run that must stop at start-up: non-zero, within the bound, saying each of `says`, with no
/// database written.
fn refused(cfg: &Path, db: &Path, args: &[&str], env: &[(&str, &str)], says: &[&str]) -> String {
    let o = master(cfg, db, args, env);
    assert!(!o.ok, "master {args:?} should have failed:\n{}", o.stderr);
    assert!(o.took < BOUND, "master {args:?} took {:?} to fail", o.took);
    for s in says {
        assert!(
            o.stderr.contains(s),
            "master {args:?} should say {s:?}:\n{}",
            o.stderr
        );
    }
    assert!(!db.exists(), "master {args:?} wrote {}", db.display());
    assert!(
        !o.stderr.contains(TOKEN),
        "the token was logged:\n{}",
        o.stderr
    );
    // With --nocapture: what a user sees, and how fast.
    let said = o
        .stderr
        .lines()
        .find(|l| l.starts_with("Error:"))
        .unwrap_or_default();
    println!("{:.2} s: {said}", o.took.as_secs_f64());
    o.stderr
}

fn block_on<F: std::future::Future>(f: F) -> F::Output {
    support::db::block_on(f)
}

#[test]
fn the_token_is_checked_on_every_call_in_constant_time_but_health_stays_open() {
    let dir = tempfile::tempdir().unwrap();
    let log = dir.path().join("worker.log");
    let tf = token_file(dir.path(), "token", TOKEN);
    let w = worker(&["--token-file", tf.to_str().unwrap()], &log);
    let url = w.url();
    block_on(async {
        let mut client = WorkerClient::connect(url.clone()).await.unwrap();
        let call = |header: Option<String>| {
            let mut r = tonic::Request::new(InfoRequest {});
            if let Some(h) = header {
                r.metadata_mut().insert("authorization", h.parse().unwrap());
            }
            r
        };
        let e = client.info(call(None)).await.unwrap_err();
        assert_eq!(e.code(), tonic::Code::Unauthenticated, "{e:?}");
        let e = client
            .info(call(Some("Bearer not-the-token-0123456789".into())))
            .await
            .unwrap_err();
        assert_eq!(e.code(), tonic::Code::Unauthenticated, "{e:?}");
        let ok = client.info(call(Some(format!("Bearer {TOKEN}")))).await;
        assert!(ok.is_ok(), "{ok:?}");
        let channel = tonic::transport::Endpoint::from_shared(url)
            .unwrap()
            .connect()
            .await
            .unwrap();
        let mut health = tonic_health::pb::health_client::HealthClient::new(channel);
        let h = health
            .check(tonic_health::pb::HealthCheckRequest {
                service: "heredity.v1.Worker".into(),
            })
            .await
            .expect("health answers without a token")
            .into_inner();
        assert_eq!(
            h.status,
            tonic_health::pb::health_check_response::ServingStatus::Serving as i32
        );
    });
    let text = std::fs::read_to_string(&log).unwrap();
    let refusals: Vec<&str> = text
        .lines()
        .filter(|l| l.contains("UNAUTHENTICATED"))
        .collect();
    assert_eq!(refusals.len(), 2, "one line per refused call:\n{text}");
    assert!(
        refusals[0].contains("no token") && refusals[1].contains("wrong token"),
        "{text}"
    );
    assert!(
        !text.contains(TOKEN) && !text.contains("not-the-token"),
        "a token was logged:\n{text}"
    );
}

#[test]
fn a_wrong_or_missing_token_stops_the_master_at_start_up() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path());
    let db = dir.path().join("run.sqlite");
    let tf = token_file(dir.path(), "token", TOKEN);
    let w = worker(
        &["--token-file", tf.to_str().unwrap()],
        &dir.path().join("w.log"),
    );
    let url = w.url();
    refused(
        &cfg,
        &db,
        &["--worker", &url],
        &[],
        &["Unauthenticated", "give the master the token"],
    );
    refused(
        &cfg,
        &db,
        &["--worker", &url],
        &[("HEREDITY_TOKEN", "a-wrong-token-0123456789abcdef")],
        &["Unauthenticated", "refused the token"],
    );
    let wrong = token_file(dir.path(), "wrong", "another-token-0123456789abcdef");
    refused(
        &cfg,
        &db,
        &["--worker", &url, "--token-file", wrong.to_str().unwrap()],
        &[],
        &["Unauthenticated", "refused the token"],
    );
    // A token given twice is ambiguous, and one too short is refused before any worker is called.
    refused(
        &cfg,
        &db,
        &["--worker", &url, "--token-file", tf.to_str().unwrap()],
        &[("HEREDITY_TOKEN", TOKEN)],
        &["use one"],
    );
    let short = token_file(dir.path(), "short", "abc");
    refused(
        &cfg,
        &db,
        &["--worker", &url, "--token-file", short.to_str().unwrap()],
        &[],
        &["fewer than 16"],
    );
}

#[test]
fn tls_mistakes_stop_the_master_at_start_up_naming_the_problem() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cfg = config(d);
    let db = d.join("run.sqlite");
    let ca = Ca::new(d, "lab");
    let other_ca = Ca::new(d, "other");
    let good = ca.server("good", &["localhost", "127.0.0.1"], Validity::Now);
    let elsewhere = ca.server("elsewhere", &["elsewhere.heredity.test"], Validity::Now);
    let expired = ca.server("expired", &["localhost", "127.0.0.1"], Validity::Expired);
    let tls = |p: &support::certs::Pair| {
        vec![
            "--tls-cert".to_string(),
            p.cert.display().to_string(),
            "--tls-key".to_string(),
            p.key.display().to_string(),
        ]
    };
    let start = |args: Vec<String>, name: &str| {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        worker(&a, &d.join(format!("{name}.log")))
    };
    let w_good = start(tls(&good), "good");
    let w_elsewhere = start(tls(&elsewhere), "elsewhere");
    let w_expired = start(tls(&expired), "expired");
    let mut mtls = tls(&good);
    mtls.extend(["--client-ca".to_string(), ca.cert.display().to_string()]);
    let w_mtls = start(mtls, "mtls");
    let ca_arg = ca.cert.to_str().unwrap();
    let https = |w: &Proc| format!("https://127.0.0.1:{}", port(w));

    // A plaintext client against a TLS worker.
    refused(
        &cfg,
        &db,
        &["--worker", &w_good.url()],
        &[],
        &["unreachable", "serves TLS"],
    );
    // TLS without a CA to check the worker against.
    refused(
        &cfg,
        &db,
        &["--worker", &https(&w_good)],
        &[],
        &["dispatch.ca"],
    );
    // A CA that did not sign the worker's certificate.
    let other = other_ca.cert.to_str().unwrap();
    refused(
        &cfg,
        &db,
        &["--worker", &https(&w_good), "--ca", other],
        &[],
        &["UnknownIssuer"],
    );
    // A certificate for another name.
    refused(
        &cfg,
        &db,
        &["--worker", &https(&w_elsewhere), "--ca", ca_arg],
        &[],
        &[
            "certificate not valid for name \"127.0.0.1\"",
            "elsewhere.heredity.test",
        ],
    );
    // An expired certificate.
    refused(
        &cfg,
        &db,
        &["--worker", &https(&w_expired), "--ca", ca_arg],
        &[],
        &["certificate expired"],
    );
    // A worker that wants a client certificate, and a master without one.
    refused(
        &cfg,
        &db,
        &["--worker", &https(&w_mtls), "--ca", ca_arg],
        &[],
        &["unreachable", "--client-cert"],
    );
    // A CA file that is not one.
    let junk = d.join("junk.pem");
    std::fs::write(&junk, "hello").unwrap();
    refused(
        &cfg,
        &db,
        &["--worker", &https(&w_good), "--ca", junk.to_str().unwrap()],
        &[],
        &["junk.pem", "no PEM CERTIFICATE"],
    );
}

/// Sets the permission bits of `f`.
#[cfg(unix)]
fn chmod(f: &Path, mode: u32) {
    use std::os::unix::fs::PermissionsExt;
    std::fs::set_permissions(f, std::fs::Permissions::from_mode(mode)).unwrap();
}

/// `worker serve ARGS` that must refuse to start, saying each of `says`; what it said.
#[cfg(unix)]
fn worker_refuses(args: &[&str], says: &[&str]) -> String {
    let t = Instant::now();
    let out = Command::new(binary("worker"))
        .args(["serve", "--listen", "127.0.0.1:0"])
        .args(args)
        .env_remove("HEREDITY_TOKEN")
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert!(!out.status.success(), "worker {args:?} started:\n{err}");
    assert!(
        t.elapsed() < BOUND,
        "worker {args:?} took {:?}",
        t.elapsed()
    );
    assert!(
        String::from_utf8_lossy(&out.stdout).is_empty(),
        "worker {args:?} listened"
    );
    for s in says {
        assert!(err.contains(s), "worker {args:?} should say {s:?}:\n{err}");
    }
    assert!(!err.contains(TOKEN), "the token was logged:\n{err}");
    println!("{:.2} s: {}", t.elapsed().as_secs_f64(), err.trim());
    err
}

#[cfg(unix)]
#[test]
fn secrets_readable_by_group_or_others_are_refused_and_private_ones_used() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cfg = config(d);
    let db = d.join("run.sqlite");
    let ca = Ca::new(d, "lab");
    let server = ca.server("worker", &["localhost", "127.0.0.1"], Validity::Now);
    let client = ca.client("master");
    let tf = token_file(d, "token", TOKEN);
    let (token, key, client_key) = (
        tf.to_str().unwrap(),
        server.key.to_str().unwrap(),
        client.key.to_str().unwrap(),
    );
    let tls = [
        "--tls-cert",
        server.cert.to_str().unwrap(),
        "--tls-key",
        key,
    ];
    let fix = |path: &str| format!("run chmod 600 {path}");
    for f in [&tf, &server.key, &client.key] {
        chmod(f, 0o644);
    }
    // The worker: its token file, then its private key.
    worker_refuses(
        &["--token-file", token],
        &[
            &format!("the token file {token} is readable by group or others (mode 0644)"),
            &fix(token),
        ],
    );
    worker_refuses(
        &tls,
        &[
            &format!("--tls-key {key} is readable by group or others (mode 0644)"),
            &fix(key),
        ],
    );
    // The master: its token file, then its client key; both before any worker is called.
    let nowhere = "https://127.0.0.1:9";
    let ca_arg = ca.cert.to_str().unwrap();
    refused(
        &cfg,
        &db,
        &["--worker", nowhere, "--ca", ca_arg, "--token-file", token],
        &[],
        &[
            &format!("the token file {token} is readable by group or others (mode 0644)"),
            &fix(token),
        ],
    );
    chmod(&tf, 0o600);
    let client_cert = client.cert.to_str().unwrap();
    let master_tls = [
        "--ca",
        ca_arg,
        "--client-cert",
        client_cert,
        "--client-key",
        client_key,
        "--token-file",
        token,
    ];
    let mut args = vec!["--worker", nowhere];
    args.extend(master_tls);
    refused(
        &cfg,
        &db,
        &args,
        &[],
        &[
            &format!(
                "dispatch.client_key (--client-key) {client_key} is readable by group or others (mode 0644)"
            ),
            &fix(client_key),
        ],
    );
    // Group bits alone, or write or execute bits, are refused too.
    for mode in [0o640, 0o620, 0o601] {
        chmod(&tf, mode);
        worker_refuses(&["--token-file", token], &[&format!("(mode {mode:04o})")]);
    }
    // Readable by their owner only: the same files serve and run an experiment.
    for f in [&tf, &server.key, &client.key] {
        chmod(f, 0o600);
    }
    let mut serve: Vec<&str> = tls.to_vec();
    serve.extend(["--token-file", token]);
    let w = worker(&serve, &d.join("w.log"));
    let url = format!("https://127.0.0.1:{}", port(&w));
    let mut args = vec!["--worker", url.as_str()];
    args.extend(master_tls);
    let o = master(&cfg, &db, &args, &[]);
    assert!(o.ok, "{}", o.stderr);
    assert_eq!(contents(&db).len(), 12);
}

#[test]
fn an_unresolvable_dns_name_stops_the_master_at_start_up() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path());
    let db = dir.path().join("run.sqlite");
    refused(
        &cfg,
        &db,
        &["--worker", "dns:///no-such-worker.invalid:50051"],
        &[],
        &["cannot resolve dns:///no-such-worker.invalid:50051"],
    );
    refused(
        &cfg,
        &db,
        &["--worker", "dns:///w"],
        &[],
        &["port is missing"],
    );
}

#[test]
fn a_worker_refuses_to_listen_beyond_loopback_without_tls_or_a_token() {
    let dir = tempfile::tempdir().unwrap();
    let exe = binary("worker");
    let t = Instant::now();
    let out = Command::new(exe)
        .args(["serve", "--listen", "0.0.0.0:0"])
        .env_remove("HEREDITY_TOKEN")
        .stdin(Stdio::null())
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success() && t.elapsed() < BOUND, "{err}");
    for s in [
        "refusing to listen on 0.0.0.0:0",
        "--tls-cert",
        "HEREDITY_TOKEN",
        "--insecure",
    ] {
        assert!(err.contains(s), "{s:?} missing from:\n{err}");
    }
    assert!(
        String::from_utf8_lossy(&out.stdout).is_empty(),
        "it must not listen"
    );
    // --insecure, or a token, and it serves (loopback needs neither).
    for extra in [vec!["--insecure"], vec![]] {
        let mut cmd = Command::new(binary("worker"));
        cmd.args(["serve", "--listen", "0.0.0.0:0"])
            .args(&extra)
            .stderr(Stdio::null());
        if extra.is_empty() {
            cmd.env("HEREDITY_TOKEN", TOKEN);
        } else {
            cmd.env_remove("HEREDITY_TOKEN");
        }
        assert!(listening(cmd).is_some(), "{extra:?}");
    }
    let _ = dir;
}

#[test]
fn tls_with_client_certificates_a_token_and_a_dns_name_give_the_database_local_workers_give() {
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cfg = config(d);
    let ca = Ca::new(d, "lab");
    let server = ca.server("worker", &["localhost", "127.0.0.1"], Validity::Now);
    let client = ca.client("master");
    let tf = token_file(d, "token", TOKEN);
    let args: Vec<String> = [
        "--tls-cert",
        server.cert.to_str().unwrap(),
        "--tls-key",
        server.key.to_str().unwrap(),
        "--client-ca",
        ca.cert.to_str().unwrap(),
        "--token-file",
        tf.to_str().unwrap(),
    ]
    .map(String::from)
    .into();
    let a: Vec<&str> = args.iter().map(String::as_str).collect();
    let w1 = worker(&a, &d.join("w1.log"));
    let w2 = worker(&a, &d.join("w2.log"));
    // One by a real name lookup (localhost, TLS server name "localhost"), one by its address.
    let by_name = format!("dns:///localhost:{}", port(&w1));
    let by_addr = format!("https://127.0.0.1:{}", port(&w2));
    let remote_db = d.join("remote.sqlite");
    let o = master(
        &cfg,
        &remote_db,
        &[
            "--worker",
            &by_name,
            "--worker",
            &by_addr,
            "--ca",
            ca.cert.to_str().unwrap(),
            "--client-cert",
            client.cert.to_str().unwrap(),
            "--client-key",
            client.key.to_str().unwrap(),
        ],
        &[("HEREDITY_TOKEN", TOKEN)],
    );
    assert!(o.ok, "{}", o.stderr);
    assert!(o.stderr.contains("worker joined"), "{}", o.stderr);
    assert!(!o.stderr.contains(TOKEN), "the token was logged");
    let local_db = d.join("local.sqlite");
    let l = master(
        &cfg,
        &local_db,
        &["--local-workers", "2"],
        &[("HEREDITY_TOKEN", TOKEN)],
    );
    assert!(l.ok, "{}", l.stderr);
    let (remote, local) = (contents(&remote_db), contents(&local_db));
    assert_eq!(remote.len(), 12);
    assert_eq!(
        remote, local,
        "TLS, tokens and DNS change nothing in the results"
    );
    // Both workers did work, and each saw only authenticated calls.
    for log in ["w1.log", "w2.log"] {
        let text = std::fs::read_to_string(d.join(log)).unwrap();
        assert!(!text.contains("UNAUTHENTICATED"), "{log}:\n{text}");
        assert!(text.contains("evaluated"), "{log} did no work:\n{text}");
    }
}
