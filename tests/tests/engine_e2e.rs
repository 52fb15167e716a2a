//! One experiment, one engine: a worker built from other simulating code is refused by name, a database whose
//! runs another engine evaluated is refused with nothing written when there is work left, and
//! `--allow-engine-change` goes on and records the engine that did.

mod support;

use proto::v1::worker_server::{Worker, WorkerServer};
use proto::v1::{EvaluateRequest, EvaluateResponse, InfoRequest, InfoResponse};
use std::path::Path;
use support::{master, master_ok, run_two_workers};
use tonic::{Request, Response, Status};

/// A worker that answers Info as a build of other simulating code would, and never evaluates.
struct Foreign;

const FOREIGN: &str = "sim 0.1.0 0123456789abcdef elsewhere";

#[tonic::async_trait]
impl Worker for Foreign {
    async fn evaluate(
        &self,
        _: Request<EvaluateRequest>,
    ) -> Result<Response<EvaluateResponse>, Status> {
        Err(Status::failed_precondition(
            "a refused worker must never be sent work",
        ))
    }

    async fn info(&self, _: Request<InfoRequest>) -> Result<Response<InfoResponse>, Status> {
        Ok(Response::new(InfoResponse {
            version: env!("CARGO_PKG_VERSION").into(),
            cores: 2,
            concurrency: 2,
            determinism: proto::v1::DeterminismMode::SameBinary as i32,
            arch: std::env::consts::ARCH.into(),
            encodings: vec!["tree".into()],
            engine: FOREIGN.into(),
        }))
    }
}

fn bytes(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap()
}

#[test]
fn a_worker_of_another_engine_is_refused_by_name_before_anything_is_written() {
    let runtime = tokio::runtime::Runtime::new().unwrap();
    let listener = runtime
        .block_on(tokio::net::TcpListener::bind("127.0.0.1:0"))
        .unwrap();
    let addr = listener.local_addr().unwrap();
    let incoming = tonic::transport::server::TcpIncoming::from(listener);
    runtime.spawn(
        tonic::transport::Server::builder()
            .add_service(WorkerServer::new(Foreign))
            .serve_with_incoming(incoming),
    );

    let dir = tempfile::tempdir().unwrap();
    let cfg = dir.path().join("foreign.toml");
    let db = dir.path().join("foreign.sqlite");
    std::fs::write(
        &cfg,
        format!(
            "name = \"e2e-foreign\"\nencoding = \"tree\"\nseed = 3\npopulation_size = 4\ngenerations = 1\n\
             database = \"{}\"\n",
            db.display()
        ),
    )
    .unwrap();
    let url = format!("http://{addr}");
    let out = master(&["run", "--config", cfg.to_str().unwrap(), "--worker", &url]);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains("refused worker") && err.contains(&url) && err.contains(FOREIGN),
        "the error names the worker and its engine: {err}"
    );
    assert!(
        err.contains(sim::ENGINE),
        "and the master's own engine: {err}"
    );
    assert!(!db.exists(), "nothing was written");
}

#[test]
fn runs_of_another_engine_are_refused_unless_allowed_and_the_engine_is_recorded() {
    let dir = tempfile::tempdir().unwrap();
    let rest = "encoding = \"tree\"\nseed = 4\npopulation_size = 4\ngenerations = 1\n[sim]\nduration = 0.5\n";
    let db = run_two_workers(dir.path(), "engine", rest);
    let engines = |db: &Path| -> Vec<Option<String>> {
        support::db::read(db)
            .unwrap()
            .experiments
            .into_iter()
            .map(|e| e.engine)
            .collect()
    };
    assert_eq!(engines(&db), [Some(sim::ENGINE.to_string())]);

    // As if another build of the simulating code had made run 0.
    support::db::block_on(lineage::testing::execute(
        &db,
        &format!("UPDATE experiments SET engine = '{FOREIGN}'"),
    ))
    .unwrap();
    let before = bytes(&db);
    let cfg = dir.path().join("engine.toml");
    let more = ["run", "--config", cfg.to_str().unwrap(), "--runs", "2"];
    let out = master(&[&more[..], &["--local-workers", "2"]].concat());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(!out.status.success(), "{err}");
    assert!(
        err.contains(FOREIGN) && err.contains(sim::ENGINE) && err.contains("--allow-engine-change"),
        "the error names both engines and the way out: {err}"
    );
    assert_eq!(bytes(&db), before, "a refused database is not changed");
    // Nothing is left to evaluate in the finished run, so resuming it is a no-op, whatever the engine.
    master_ok(&[
        "resume",
        "--db",
        db.to_str().unwrap(),
        "--local-workers",
        "1",
    ]);
    assert_eq!(engines(&db), [Some(FOREIGN.to_string())]);

    master_ok(
        &[
            &more[..],
            &["--local-workers", "2", "--allow-engine-change"],
        ]
        .concat(),
    );
    // The finished run keeps the engine that made it; the new run records this build's.
    assert_eq!(
        engines(&db),
        [Some(FOREIGN.to_string()), Some(sim::ENGINE.to_string())]
    );
}
