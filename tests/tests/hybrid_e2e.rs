//! The hybrid encoding end to end: genotypes through a real worker process give the in-process traits bit
//! for bit (with non-default decode settings, so those travel too), a bad hybrid genome gets
//! INVALID_ARGUMENT naming the problem, and a run on two local workers is the same database whatever the
//! worker count and after a kill -9 plus resume, innovation registry included.

mod support;

use proto::convert::{self, EvaluateJob, Outcome};
use proto::v1;
use robot::rng::{Purpose, stream};
use robot::{DecodeSettings, Genotype, HybridGenome, HybridParams};
use std::path::{Path, PathBuf};
use std::time::Duration;
use support::db::{contents, encoding_states, evaluated, read};
use support::{Proc, master, spawn_master, start_worker, wait_until};

const POPULATION: i64 = 8;
const GENERATIONS: i64 = 5;

/// A hybrid experiment with CPPN structural mutations frequent enough that every generation hands out new
/// innovation numbers (so a registry not restored on resume would show).
fn config(dir: &Path) -> PathBuf {
    let path = dir.join("hybrid.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"e2e-hybrid\"\nencoding = \"hybrid\"\nseed = 13\npopulation_size = {POPULATION}\n\
             generations = {GENERATIONS}\ndatabase = \"{}\"\n[hybrid]\nneighbour_distance = 3\n\
             [hybrid.cppn]\np_add_node = 0.3\np_add_link = 0.5\np_perturb_weights = 0.2\n\
             [sim]\nduration = 2.0\n",
            dir.join("default.sqlite").display()
        ),
    )
    .unwrap();
    path
}

fn run_master(args: &[String]) {
    let out = master(&args.iter().map(String::as_str).collect::<Vec<_>>());
    assert!(
        out.status.success(),
        "master {args:?} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn run_args(cfg: &Path, db: &Path, workers: &[&Proc]) -> Vec<String> {
    let mut args: Vec<String> = ["run", "--config", cfg.to_str().unwrap(), "--db"]
        .map(String::from)
        .into();
    args.push(db.to_str().unwrap().to_string());
    for w in workers {
        args.extend(["--worker".to_string(), w.url()]);
    }
    args
}

#[test]
fn a_hybrid_run_is_the_same_on_two_workers_and_after_a_kill_and_resume() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path());
    let a = start_worker("127.0.0.1:0", 1);
    let b = start_worker("127.0.0.1:0", 1);

    let one = dir.path().join("one.sqlite");
    run_master(&run_args(&cfg, &one, &[&a]));
    let reference = contents(&one);
    assert_eq!(reference.len() as i64, POPULATION * GENERATIONS);
    let c = read(&one).unwrap();
    let ok = c
        .individuals
        .iter()
        .filter(|i| i.status == lineage::Status::Ok)
        .count() as i64;
    assert!(
        ok > POPULATION * GENERATIONS / 2,
        "most robots evaluate, got {ok}"
    );
    assert_eq!(c.experiments[0].encoding, "hybrid");
    let states = encoding_states(&one);
    let counters: Vec<String> = states
        .iter()
        .map(|(_, s)| {
            let v: serde_json::Value = serde_json::from_str(
                s.as_deref()
                    .expect("a hybrid generation stores its registry"),
            )
            .unwrap();
            v["next_innovation"].to_string()
        })
        .collect();
    assert_eq!(counters.len() as i64, GENERATIONS);
    assert_ne!(counters.first(), counters.last(), "{counters:?}");

    let two = dir.path().join("two.sqlite");
    run_master(&run_args(&cfg, &two, &[&a, &b]));
    assert_eq!(contents(&two), reference, "1 worker vs 2 workers");

    // Kill once generation 1 is evaluated, so that at least two generations are bred after the resume.
    let resumed = dir.path().join("resumed.sqlite");
    let log = resumed.with_extension("log");
    let args = run_args(&cfg, &resumed, &[&a, &b]);
    let mut m = spawn_master(&args.iter().map(String::as_str).collect::<Vec<_>>(), &log);
    let reached = wait_until(Duration::from_secs(120), || {
        resumed.exists() && evaluated(&resumed) >= 2 * POPULATION
    });
    assert!(
        reached,
        "the master never stored {} results",
        2 * POPULATION
    );
    m.kill();
    let bred = read(&resumed).unwrap().generations.len() as i64;
    assert!(
        bred < GENERATIONS,
        "killed too late to test resume ({bred} generations bred)"
    );
    run_master(
        &[
            "resume",
            "--db",
            resumed.to_str().unwrap(),
            "--worker",
            &a.url(),
            "--worker",
            &b.url(),
        ]
        .map(String::from),
    );
    assert_eq!(
        contents(&resumed),
        reference,
        "uninterrupted vs killed and resumed"
    );
    assert_eq!(encoding_states(&resumed), states);

    // The report puts the hybrid's first-generation heritability beside the tree's and the L-system's (from
    // the committed schema-1 databases of the other two encodings).
    let fixture = Path::new(env!("CARGO_MANIFEST_DIR")).join("../analysis/tests/data/schema1");
    let dbs = [
        one.clone(),
        fixture.join("tree.sqlite"),
        fixture.join("lsystem.sqlite"),
    ];
    let dataset = support::db::block_on(analysis::db::load_all(&dbs)).unwrap();
    let report = dir.path().join("report");
    let options = analysis::report::ReportOptions {
        traits: Some(vec![analysis::Trait::SIZE, analysis::Trait::SPEED]),
        ..analysis::report::ReportOptions::default()
    };
    analysis::report::write_report(&dataset, &report, &options).unwrap();
    let first = std::fs::read_to_string(report.join("tables/first_generation.csv")).unwrap();
    for encoding in ["tree", "lsystem", "hybrid"] {
        let row = first
            .lines()
            .find(|l| l.starts_with(&format!("{encoding},size,")))
            .unwrap_or_else(|| panic!("no {encoding} row:\n{first}"));
        let h2 = row.split(',').nth(6).unwrap();
        assert!(h2.parse::<f64>().is_ok_and(f64::is_finite), "{row}");
    }
}

/// The first random hybrid genomes whose robots have couplings, so that the CPPN-weighted CPG is exercised.
fn genomes() -> Vec<HybridGenome> {
    let p = HybridParams::default();
    (0..200u64)
        .map(|id| HybridGenome::random(&p, &mut stream(23, Purpose::Genesis, 0, id)))
        .filter(|g| {
            let phenotype = g.decode(&p.decode_settings()).unwrap();
            matches!(&phenotype.brain, robot::Brain::Cpg(n) if !n.connections.is_empty())
        })
        .take(4)
        .collect()
}

#[tokio::test(flavor = "multi_thread", worker_threads = 2)]
async fn hybrid_genotypes_evaluate_as_in_process_and_bad_ones_are_named() {
    let w = heredity_tests::WorkerProcess::start(&["--concurrency", "1"]);
    let mut c = proto::v1::worker_client::WorkerClient::connect(w.url())
        .await
        .unwrap();
    let decode = DecodeSettings {
        neighbour_distance: 4,
        weight_scale: 1.5,
        ..DecodeSettings::default()
    };
    let genomes = genomes();
    assert_eq!(genomes.len(), 4);
    for (i, g) in genomes.iter().enumerate() {
        let job = EvaluateJob {
            individual_id: i as u64,
            seed: 700 + i as u64,
            genotype: Genotype::Hybrid(g.clone()),
            decode,
            settings: sim::Settings {
                duration: 3.0,
                ..sim::Settings::default()
            },
        };
        let expected = sim::evaluate(&job.genotype.decode(&job.decode).unwrap(), &job.settings);
        let resp = c
            .evaluate(convert::evaluate_request(&job))
            .await
            .unwrap()
            .into_inner();
        match (convert::outcome_from_proto(&resp).unwrap(), expected) {
            (Outcome::Evaluated(got), Ok(want)) => {
                assert_eq!(got.traits, want.traits, "genome {i}")
            }
            (Outcome::Failed(reason), Err(f)) => assert_eq!(reason, f.to_string()),
            (got, want) => panic!("genome {i}: worker said {got:?}, in-process {want:?}"),
        }
    }
    // Genes on a hybrid body, and a dangling CPPN link, are named.
    let mut req = convert::evaluate_request(&EvaluateJob {
        individual_id: 9,
        seed: 9,
        genotype: Genotype::Hybrid(genomes[0].clone()),
        decode,
        settings: sim::Settings::default(),
    });
    let good = req.clone();
    let Some(v1::genotype::Encoding::Hybrid(h)) = &mut req.genotype.as_mut().unwrap().encoding
    else {
        panic!("a hybrid genotype");
    };
    let mut dangling = h.clone();
    h.body.as_mut().unwrap().modules[0].oscillator = Some(v1::Oscillator {
        period: 1.0,
        phase: 0.0,
        amplitude: 0.5,
    });
    let status = c.evaluate(req.clone()).await.unwrap_err();
    assert_eq!(status.code(), tonic::Code::InvalidArgument);
    assert!(
        status.message().contains("oscillator"),
        "{}",
        status.message()
    );
    dangling.cppn.as_mut().unwrap().links.push(v1::CppnLink {
        innovation: 90_000,
        from: 2,
        to: 6666,
        weight: 0.5,
    });
    req.genotype.as_mut().unwrap().encoding = Some(v1::genotype::Encoding::Hybrid(dangling));
    let status = c.evaluate(req).await.unwrap_err();
    assert_eq!(status.code(), tonic::Code::InvalidArgument);
    assert!(
        status.message().contains("node 6666 does not exist"),
        "{}",
        status.message()
    );
    // The worker still serves the unbroken request.
    let resp = c.evaluate(good).await.unwrap().into_inner();
    assert!(convert::outcome_from_proto(&resp).is_ok());
}
