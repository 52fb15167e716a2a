//! Generations written at their place: runs that write their generations in any order get the ids (and the
//! generation rows) that runs written one after another get, and a generation that has no free place is
//! refused with nothing written.

use evaluation::FitnessTrait;
use lineage::{NewExperiment, NewIndividual, Placement, Reader, Store};
use std::path::Path;

const POPULATION: u32 = 3;
const GENERATIONS: u32 = 2;

fn experiment(run: u32) -> NewExperiment<'static> {
    NewExperiment {
        name: "placed",
        encoding: "tree",
        run,
        runs: 2,
        seed: 7 + u64::from(run),
        population_size: POPULATION,
        generations: GENERATIONS,
        fitness: FitnessTrait::speed(),
        config_text: "name = 'placed'",
        config_json: "{}",
        engine: "test engine",
    }
}

/// Generation `generation` of run `run`, its children's parents the ids given.
fn generation(run: u32, generation: u32, parents: Option<(i64, i64)>) -> Vec<NewIndividual> {
    (0..POPULATION)
        .map(|p| NewIndividual {
            position: p,
            parents,
            genotype: vec![run as u8, generation as u8, p as u8],
            genotype_json: format!("{{\"run\":{run},\"generation\":{generation},\"p\":{p}}}"),
            eval_seed: u64::from(100 * run + 10 * generation + p),
            shares: None,
        })
        .collect()
}

/// Every individual as (id, experiment, generation, position, parents, genotype), and every generation
/// row as (rowid, experiment, generation, encoding state).
async fn rows(path: &Path) -> (Vec<String>, Vec<(i64, i64, i64, Option<String>)>) {
    let reader = Reader::open(path).await.unwrap();
    let individuals = reader
        .snapshot()
        .await
        .unwrap()
        .individuals()
        .await
        .unwrap();
    reader.close().await;
    let individuals = individuals
        .iter()
        .map(|i| {
            format!(
                "{} {} {} {} {:?} {:?}",
                i.id, i.experiment_id, i.generation, i.position, i.parents, i.genotype
            )
        })
        .collect();
    let pool = sqlx::SqlitePool::connect(&format!("sqlite://{}", path.display()))
        .await
        .unwrap();
    let generations = sqlx::query_as(
        "SELECT rowid, experiment_id, generation, encoding_state FROM generations ORDER BY rowid",
    )
    .fetch_all(&pool)
    .await
    .unwrap();
    pool.close().await;
    (individuals, generations)
}

#[tokio::test]
async fn interleaved_runs_get_the_ids_of_runs_written_one_after_another() {
    let dir = tempfile::tempdir().unwrap();

    // One after another, ids in insertion order.
    let sequential = dir.path().join("sequential.sqlite");
    let store = Store::open(&sequential).await.unwrap();
    for run in 0..2 {
        let e = store.create_experiment(&experiment(run)).await.unwrap();
        let first = store
            .insert_generation(e, 0, Some("s0"), &generation(run, 0, None))
            .await
            .unwrap();
        let parents = Some((first[0], first[2]));
        store
            .insert_generation(e, 1, Some("s1"), &generation(run, 1, parents))
            .await
            .unwrap();
    }
    store.close().await.unwrap();

    // Both experiments first, then their generations interleaved, the second run ahead.
    let interleaved = dir.path().join("interleaved.sqlite");
    let store = Store::open(&interleaved).await.unwrap();
    let e0 = store.create_experiment(&experiment(0)).await.unwrap();
    let e1 = store.create_experiment(&experiment(1)).await.unwrap();
    assert_eq!(
        store.placement(e1, 1).await.unwrap(),
        Placement {
            first_id: 1 + i64::from(POPULATION * GENERATIONS + POPULATION),
            population: POPULATION.into(),
            generation_rowid: 1 + i64::from(GENERATIONS) + 1,
        }
    );
    let r1 = store
        .insert_placed_generation(e1, 0, Some("s0"), &generation(1, 0, None))
        .await
        .unwrap();
    assert_eq!(r1, [7, 8, 9]);
    let r0 = store
        .insert_placed_generation(e0, 0, Some("s0"), &generation(0, 0, None))
        .await
        .unwrap();
    assert_eq!(r0, [1, 2, 3]);
    store
        .insert_placed_generation(e1, 1, Some("s1"), &generation(1, 1, Some((r1[0], r1[2]))))
        .await
        .unwrap();
    store
        .insert_placed_generation(e0, 1, Some("s1"), &generation(0, 1, Some((r0[0], r0[2]))))
        .await
        .unwrap();
    store.close().await.unwrap();

    let (a, b) = (rows(&sequential).await, rows(&interleaved).await);
    assert_eq!(a.0.len(), 12);
    assert_eq!(a, b, "interleaved vs one after another");
}

#[tokio::test]
async fn a_generation_without_a_free_place_is_refused_with_nothing_written() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("run.sqlite");
    let store = Store::open(&path).await.unwrap();
    let e0 = store.create_experiment(&experiment(0)).await.unwrap();
    let e1 = store.create_experiment(&experiment(1)).await.unwrap();
    let refused = |r: lineage::Result<Vec<i64>>, what: &str| {
        let e = r.unwrap_err().to_string();
        assert!(
            e.contains(&path.display().to_string()) && e.contains(what),
            "{what}: {e}"
        );
    };

    // Beyond the run's generations, more individuals than its population, an experiment not stored.
    refused(
        store
            .insert_placed_generation(e0, GENERATIONS, None, &generation(0, 2, None))
            .await,
        "beyond the run's 2 generations",
    );
    let mut four = generation(0, 0, None);
    four.push(four[0].clone());
    refused(
        store.insert_placed_generation(e0, 0, None, &four).await,
        "4 individuals for a population of 3",
    );
    refused(
        store
            .insert_placed_generation(e1 + 1, 0, None, &generation(0, 0, None))
            .await,
        "there is no experiment",
    );

    // Run 1's first generation written in insertion order takes ids 1-3, run 0's place.
    store
        .insert_generation(e1, 0, None, &generation(1, 0, None))
        .await
        .unwrap();
    refused(
        store
            .insert_placed_generation(e0, 0, None, &generation(0, 0, None))
            .await,
        "belongs at ids 1..=3, but they are taken",
    );
    // And one generation written twice.
    store
        .insert_placed_generation(e0, 1, None, &generation(0, 1, None))
        .await
        .unwrap();
    assert!(
        store
            .insert_placed_generation(e0, 1, None, &generation(0, 1, None))
            .await
            .is_err()
    );
    assert!(store.load_generation(e0, 0).await.unwrap().is_empty());
    assert_eq!(store.load_generation(e0, 1).await.unwrap().len(), 3);
    assert_eq!(store.last_generation(e0).await.unwrap(), Some(1));
    store.close().await.unwrap();
}
