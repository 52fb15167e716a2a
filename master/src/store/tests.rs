use super::*;
use robot::Morphology;
use sim::Traits;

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
        config_text: "name = 'x'",
        config_json: "{}",
    }
}

fn individual(position: u32, parents: Option<(i64, i64)>) -> NewIndividual {
    NewIndividual {
        position,
        parents,
        genotype: vec![position as u8, 1, 2],
        genotype_json: format!("{{\"p\":{position}}}"),
        eval_seed: u64::MAX - position as u64,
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

#[tokio::test]
async fn generations_round_trip_with_parents_and_results() {
    let (_dir, store) = fresh().await;
    let e = store.create_experiment(&experiment("x", 0)).await.unwrap();
    let gen0: Vec<_> = (0..3).map(|p| individual(p, None)).collect();
    let ids = store.insert_generation(e, 0, None, &gen0).await.unwrap();
    assert_eq!(ids.len(), 3);
    let gen1: Vec<_> = (0..3)
        .map(|p| individual(p, Some((ids[0], ids[2]))))
        .collect();
    store.insert_generation(e, 1, None, &gen1).await.unwrap();
    store
        .record_results(&[
            EvalRecord {
                id: ids[0],
                outcome: Ok(traits(1.5)),
                attempts: 1,
                worker: Some("w".into()),
                wall_seconds: Some(0.1),
            },
            EvalRecord {
                id: ids[1],
                outcome: Err("simulation failed: non-finite".into()),
                attempts: 3,
                worker: None,
                wall_seconds: None,
            },
        ])
        .await
        .unwrap();
    let back = store.load_generation(e, 0).await.unwrap();
    assert_eq!(back.iter().map(|i| i.id).collect::<Vec<_>>(), ids);
    assert_eq!(back[0].status, Status::Ok);
    assert_eq!(back[0].fitness, Some(1.5));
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
    let parents: Vec<(i64, i64)> =
        sqlx::query_as("SELECT child_id, parent_id FROM parentage WHERE generation = 1 ORDER BY child_id, parent_id")
            .fetch_all(store.pool())
            .await
            .unwrap();
    assert_eq!(parents.len(), 6);
    assert!(parents.iter().all(|(_, p)| *p == ids[0] || *p == ids[2]));
}

#[tokio::test]
async fn a_generation_is_written_whole_or_not_at_all() {
    let (_dir, store) = fresh().await;
    let e = store.create_experiment(&experiment("x", 0)).await.unwrap();
    // A duplicate position violates the unique constraint halfway through the batch.
    let rows = vec![
        individual(0, None),
        individual(1, None),
        individual(1, None),
    ];
    assert!(store.insert_generation(e, 0, None, &rows).await.is_err());
    assert_eq!(store.last_generation(e).await.unwrap(), None);
    let n: i64 = sqlx::query_scalar("SELECT COUNT(*) FROM individuals")
        .fetch_one(store.pool())
        .await
        .unwrap();
    assert_eq!(n, 0);
}

#[tokio::test]
async fn foreign_and_newer_databases_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let other = dir.path().join("other.sqlite");
    {
        let pool = sqlx::SqlitePool::connect(&format!("sqlite://{}?mode=rwc", other.display()))
            .await
            .unwrap();
        sqlx::query("CREATE TABLE birds (name TEXT)")
            .execute(&pool)
            .await
            .unwrap();
        pool.close().await;
    }
    let err = format!("{:#}", Store::open(&other).await.err().unwrap());
    assert!(err.contains("not a heredity"), "{err}");

    let newer = dir.path().join("newer.sqlite");
    let store = Store::open(&newer).await.unwrap();
    sqlx::query("UPDATE meta SET value = '99' WHERE key = 'schema'")
        .execute(store.pool())
        .await
        .unwrap();
    store.close().await.unwrap();
    let err = format!("{:#}", Store::open(&newer).await.err().unwrap());
    assert!(err.contains("schema 99"), "{err}");

    let text = dir.path().join("notes.sqlite");
    std::fs::write(
        &text,
        "just some text, not a database at all........................................",
    )
    .unwrap();
    assert!(Store::open(&text).await.is_err());
}
