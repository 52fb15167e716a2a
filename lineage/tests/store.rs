//! The write API round-trips what the master stores, the read API sees it, and files that are not heredity
//! databases are refused without a byte of them changing.

use evaluation::{FitnessTrait, TRAITS, Traits};
use lineage::{
    EnvironmentRecord, EvalRecord, Failure, FailureCode, NewExperiment, NewIndividual,
    ParentShares, Reader, Status, Store,
};
use robot::Morphology;
use std::path::Path;

async fn fresh() -> (tempfile::TempDir, Store) {
    let dir = tempfile::tempdir().unwrap();
    let store = Store::open(&dir.path().join("run.sqlite")).await.unwrap();
    (dir, store)
}

fn experiment<'a>(name: &'a str, run: u32) -> NewExperiment<'a> {
    NewExperiment {
        name,
        encoding: "tree",
        run,
        runs: 1,
        seed: u64::MAX - 3,
        population_size: 3,
        generations: 2,
        fitness: FitnessTrait::speed(),
        config_text: "name = 'x'",
        config_json: "{}",
        engine: "test engine",
    }
}

fn individual(position: u32, parents: Option<(i64, i64)>) -> NewIndividual {
    NewIndividual {
        position,
        parents,
        genotype: vec![position as u8, 1, 2],
        genotype_json: format!("{{\"p\":{position}}}"),
        eval_seed: u64::MAX - position as u64,
        shares: parents.map(|_| ParentShares {
            body: 0.75,
            brain: 0.25 + position as f64 / 1000.0,
        }),
    }
}

fn traits(speed: f64) -> Traits {
    Traits {
        morphology: Morphology {
            size: 3,
            joints: 1,
            bricks: 1,
            extent: [2, 2, 1],
            proportion: 1.0,
            coverage: 0.75,
            limbs: 1.0,
            symmetry: 0.5,
            branching: 0.0,
        },
        speed,
        balance: 0.9,
    }
}

fn hash(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap()
}

#[tokio::test]
async fn generations_round_trip_with_parents_results_and_failure_codes() {
    let (dir, store) = fresh().await;
    let e = store.create_experiment(&experiment("x", 0)).await.unwrap();
    let gen0: Vec<_> = (0..3).map(|p| individual(p, None)).collect();
    let ids = store.insert_generation(e, 0, None, &gen0).await.unwrap();
    assert_eq!(ids.len(), 3);
    let gen1: Vec<_> = (0..3)
        .map(|p| individual(p, Some((ids[0], ids[2]))))
        .collect();
    store
        .insert_generation(e, 1, Some("{\"state\":1}"), &gen1)
        .await
        .unwrap();
    let failure = Failure {
        code: FailureCode::Simulation,
        message: "simulation failed: non-finite".into(),
    };
    let in_environment =
        |index: u32, name: &str, outcome: Result<Traits, Failure>| EnvironmentRecord {
            index,
            name: name.into(),
            fitness: outcome.as_ref().ok().map(|t| t.balance),
            outcome,
            attempts: 1 + index,
            worker: Some("w".into()),
            wall_seconds: Some(0.05),
        };
    store
        .record_results(&[
            EvalRecord {
                id: ids[0],
                outcome: Ok(traits(1.5)),
                fitness: Some(0.9),
                attempts: 1,
                worker: Some("w".into()),
                wall_seconds: Some(0.1),
                environments: vec![
                    in_environment(0, "flat", Ok(traits(1.5))),
                    in_environment(1, "hill", Ok(traits(0.5))),
                ],
            },
            EvalRecord {
                id: ids[1],
                outcome: Err(failure.clone()),
                fitness: None,
                attempts: 3,
                worker: None,
                wall_seconds: None,
                environments: vec![
                    in_environment(0, "flat", Ok(traits(1.0))),
                    in_environment(1, "hill", Err(failure.clone())),
                ],
            },
        ])
        .await
        .unwrap();
    let back = store.load_generation(e, 0).await.unwrap();
    assert_eq!(back.iter().map(|i| i.id).collect::<Vec<_>>(), ids);
    assert_eq!(back[0].status, Status::Ok);
    assert_eq!(
        back[0].fitness,
        Some(0.9),
        "the fitness is the chosen trait"
    );
    assert_eq!(back[1].status, Status::Failed);
    assert_eq!(back[1].fitness, None);
    assert_eq!(back[2].status, Status::Pending);
    assert_eq!(
        back[2].eval_seed,
        u64::MAX - 2,
        "u64 seeds survive the i64 column"
    );
    assert_eq!(back[2].genotype, vec![2, 1, 2]);
    assert_eq!(store.last_generation(e).await.unwrap(), Some(1));
    assert_eq!(
        store.encoding_state(e, 1).await.unwrap().as_deref(),
        Some("{\"state\":1}")
    );
    store.close().await.unwrap();

    let reader = Reader::open(&dir.path().join("run.sqlite")).await.unwrap();
    assert_eq!(reader.schema(), lineage::SCHEMA_VERSION);
    let mut snap = reader.snapshot().await.unwrap();
    let rows = snap.individuals().await.unwrap();
    assert_eq!(rows.len(), 6);
    let t = traits(1.5);
    let expected: Vec<Option<f64>> = TRAITS.iter().map(|d| Some(d.read(&t))).collect();
    assert_eq!(rows[0].traits, expected, "every schema trait is stored");
    assert_eq!(
        rows[1].failure,
        Some((
            Some(FailureCode::Simulation),
            "simulation failed: non-finite".into()
        ))
    );
    assert!(
        rows[3..]
            .iter()
            .all(|r| r.parents == Some((ids[0], ids[2])))
    );
    // The parents' shares come back as written, and only with parents.
    let shares = ParentShares {
        body: 0.75,
        brain: 0.25 + rows[4].position as f64 / 1000.0,
    };
    assert_eq!(rows[4].shares, Some(shares));
    assert!(rows[..3].iter().all(|r| r.shares.is_none()));
    // Each environment's evaluation comes back as written, every schema trait included.
    let per_environment = snap.environment_results().await.unwrap();
    let keys: Vec<(i64, u32, &str)> = per_environment
        .iter()
        .map(|r| (r.individual_id, r.environment, r.name.as_str()))
        .collect();
    assert_eq!(
        keys,
        [
            (ids[0], 0, "flat"),
            (ids[0], 1, "hill"),
            (ids[1], 0, "flat"),
            (ids[1], 1, "hill")
        ]
    );
    let hill = traits(0.5);
    assert_eq!(
        per_environment[1].traits,
        TRAITS
            .iter()
            .map(|d| Some(d.read(&hill)))
            .collect::<Vec<_>>()
    );
    assert_eq!(per_environment[1].attempts, 2);
    assert_eq!(per_environment[2].fitness, Some(0.9));
    assert_eq!(per_environment[3].status, Status::Failed);
    assert_eq!(
        per_environment[3].failure,
        Some((Some(FailureCode::Simulation), failure.message.clone()))
    );
    assert!(per_environment[3].traits.iter().all(Option::is_none));
    let by_trait = snap.trait_rows().await.unwrap();
    assert_eq!(by_trait[4].shares, Some(shares));
    let experiments = snap.experiments().await.unwrap();
    assert_eq!(experiments[0].fitness, "speed");
    assert_eq!(experiments[0].seed, u64::MAX - 3);
    assert_eq!(experiments[0].engine.as_deref(), Some("test engine"));
    let ancestry = snap
        .ancestry(rows[3].id, 1, lineage::Column::Fitness)
        .await
        .unwrap();
    let mut found: Vec<i64> = ancestry.iter().map(|a| a.id).collect();
    found.sort_unstable();
    assert_eq!(found, vec![ids[0], ids[2], rows[3].id]);
}

#[tokio::test]
async fn a_generation_is_written_whole_or_not_at_all() {
    let (dir, store) = fresh().await;
    let e = store.create_experiment(&experiment("x", 0)).await.unwrap();
    // A duplicate position violates the unique constraint halfway through the batch.
    let rows = vec![
        individual(0, None),
        individual(1, None),
        individual(1, None),
    ];
    assert!(store.insert_generation(e, 0, None, &rows).await.is_err());
    assert_eq!(store.last_generation(e).await.unwrap(), None);
    store.close().await.unwrap();
    let reader = Reader::open(&dir.path().join("run.sqlite")).await.unwrap();
    assert!(
        reader
            .snapshot()
            .await
            .unwrap()
            .individuals()
            .await
            .unwrap()
            .is_empty()
    );
}

async fn write_foreign(path: &Path, sql: &str) {
    let options = sqlx::sqlite::SqliteConnectOptions::new()
        .filename(path)
        .create_if_missing(true);
    let pool = sqlx::SqlitePool::connect_with(options).await.unwrap();
    sqlx::raw_sql(sqlx::AssertSqlSafe(sql.to_string()))
        .execute(&pool)
        .await
        .unwrap();
    pool.close().await;
}

#[tokio::test]
async fn foreign_newer_and_broken_files_are_refused_unchanged() {
    let dir = tempfile::tempdir().unwrap();
    let other = dir.path().join("other.sqlite");
    write_foreign(&other, "CREATE TABLE birds (name TEXT)").await;
    let with_meta = dir.path().join("meta.sqlite");
    write_foreign(&with_meta, "CREATE TABLE meta (key TEXT, value TEXT)").await;
    let newer = dir.path().join("newer.sqlite");
    Store::open(&newer).await.unwrap().close().await.unwrap();
    write_foreign(&newer, "UPDATE meta SET value = '99' WHERE key = 'schema'").await;
    let text = dir.path().join("notes.sqlite");
    std::fs::write(
        &text,
        "just some text, not a database at all........................................",
    )
    .unwrap();
    for (path, says) in [
        (&other, "not a heredity run database"),
        (&with_meta, "no 'application' key"),
        (&newer, "schema 99"),
        (&text, "not an SQLite database"),
    ] {
        let before = hash(path);
        let err = Store::open(path).await.err().unwrap().to_string();
        assert!(err.contains(says), "{}: {err}", path.display());
        let err = Reader::open(path).await.err().unwrap().to_string();
        assert!(err.contains(says), "{}: {err}", path.display());
        assert_eq!(hash(path), before, "{} changed", path.display());
    }
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .unwrap()
        .map(|e| e.unwrap().file_name().into_string().unwrap())
        .filter(|n| n.ends_with("-wal") || n.ends_with("-shm"))
        .collect();
    assert!(names.is_empty(), "refusing left {names:?}");
}

#[tokio::test]
async fn a_path_is_a_file_name_never_a_url() {
    let dir = tempfile::tempdir().unwrap();
    let odd = dir.path().join("db.sqlite?mode=memory");
    Store::open(&odd).await.unwrap().close().await.unwrap();
    assert!(
        odd.is_file(),
        "the database is the file with that very name"
    );
    assert!(!dir.path().join("db.sqlite").exists());
}

#[tokio::test]
async fn a_schema1_database_is_read_then_migrated_with_failure_codes() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("tree.sqlite");
    std::fs::copy(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../analysis/tests/data/schema1/tree.sqlite"),
        &path,
    )
    .unwrap();
    let before = hash(&path);
    let reader = Reader::open(&path).await.unwrap();
    assert_eq!(reader.schema(), 1);
    let mut snap = reader.snapshot().await.unwrap();
    let old_rows = snap.individuals().await.unwrap();
    let experiments = snap.experiments().await.unwrap();
    drop(snap);
    reader.close().await;
    assert_eq!(hash(&path), before, "reading changes nothing");
    assert!(experiments.iter().all(|e| e.fitness == "speed"));
    assert!(
        experiments.iter().all(|e| e.engine.is_none()),
        "a run older than schema 3 has no known engine"
    );
    assert_eq!(old_rows.len(), 36);
    assert!(
        old_rows.iter().all(|r| r.shares.is_none()),
        "a child bred before schema 4 has no stored shares"
    );

    // A failure stored by a schema-1 build gets its code from its text when the master migrates the file.
    write_foreign(
        &path,
        "UPDATE individuals SET status = 'failed', failure = 'gave up after 3 attempts; last: x' WHERE id = 1",
    )
    .await;
    Store::open(&path).await.unwrap().close().await.unwrap();
    let reader = Reader::open(&path).await.unwrap();
    assert_eq!(reader.schema(), lineage::SCHEMA_VERSION);
    let rows = reader
        .snapshot()
        .await
        .unwrap()
        .individuals()
        .await
        .unwrap();
    assert_eq!(
        rows[0].failure.as_ref().unwrap().0,
        Some(FailureCode::GaveUp)
    );
    assert_eq!(
        rows[1..],
        old_rows[1..],
        "migration keeps every other value"
    );
}

#[tokio::test]
async fn a_directory_is_named_as_one() {
    let dir = tempfile::tempdir().unwrap();
    for e in [
        Store::open(dir.path()).await.err().unwrap(),
        Reader::open(dir.path()).await.err().unwrap(),
        Store::existing_experiments(dir.path()).await.err().unwrap(),
    ] {
        assert!(e.to_string().contains("is a directory"), "{e}");
    }
}

#[tokio::test]
async fn a_resumed_run_records_the_engine_it_continues_with() {
    let (_dir, store) = fresh().await;
    let e = store.create_experiment(&experiment("x", 0)).await.unwrap();
    store.set_engine(e, "another engine").await.unwrap();
    let back = store.experiments().await.unwrap();
    assert_eq!(back[0].engine.as_deref(), Some("another engine"));
    store.close().await.unwrap();
}
