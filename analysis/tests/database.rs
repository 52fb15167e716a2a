//! Reading databases: bad input gives clear errors, a database being written is read consistently, the data
//! read agree with independent SQL, and nothing is ever written.

mod common;

use analysis::db::{self, Database};
use analysis::study::pairs::pooled_pairs;
use analysis::{AnalysisError, Status, Trait};
use common::synthetic::{self, Spec, SyntheticRun};
use common::{path_in, temp_dir};
use lineage::testing;

async fn small_database(dir: &tempfile::TempDir) -> std::path::PathBuf {
    let path = path_in(dir, "run.sqlite");
    let mut tree = Spec::tree(2);
    tree.generations = 5;
    tree.population = 12;
    let mut lsystem = Spec::lsystem(1);
    lsystem.generations = 4;
    lsystem.population = 10;
    synthetic::write_database(&path, &[tree, lsystem]).await;
    path
}

#[tokio::test]
async fn a_missing_file_is_a_clear_error() {
    let dir = temp_dir();
    let e = Database::open(&path_in(&dir, "nope.sqlite"))
        .await
        .err()
        .expect("an error");
    assert!(
        matches!(e, AnalysisError::Database(lineage::Error::Missing { .. })),
        "{e:?}"
    );
    assert!(e.to_string().contains("nope.sqlite: no such file"), "{e}");
}

#[tokio::test]
async fn a_file_that_is_not_sqlite_is_refused() {
    let dir = temp_dir();
    let path = path_in(&dir, "notes.txt");
    std::fs::write(&path, "generation,fitness\n0,1.5\n".repeat(200)).unwrap();
    let e = Database::open(&path).await.err().expect("an error");
    assert!(
        matches!(e, AnalysisError::Database(lineage::Error::NotSqlite { .. })),
        "{e:?}"
    );
    assert!(e.to_string().contains("not an SQLite database"), "{e}");
}

#[tokio::test]
async fn another_sqlite_database_is_not_a_heredity_database() {
    let dir = temp_dir();
    let path = path_in(&dir, "other.sqlite");
    synthetic::create(&path).await.close().await.unwrap();
    testing::execute(&path, "DROP VIEW parentage; DROP TABLE individuals; DROP TABLE generations; DROP TABLE experiments; DROP TABLE meta; DROP TABLE _sqlx_migrations; CREATE TABLE t (x)")
        .await
        .unwrap();
    let e = Database::open(&path).await.err().expect("an error");
    assert!(
        e.to_string()
            .contains("not a heredity run database: it has no meta table"),
        "{e}"
    );

    let path = path_in(&dir, "foreign.sqlite");
    synthetic::create(&path).await.close().await.unwrap();
    testing::execute(
        &path,
        "UPDATE meta SET value = 'photos' WHERE key = 'application'",
    )
    .await
    .unwrap();
    let e = Database::open(&path).await.err().expect("an error");
    assert!(
        matches!(
            e,
            AnalysisError::Database(lineage::Error::NotHeredity { .. })
        ),
        "{e:?}"
    );
    assert!(e.to_string().contains("application = \"photos\""), "{e}");
}

#[tokio::test]
async fn a_newer_schema_is_refused_naming_both_versions() {
    let dir = temp_dir();
    let path = small_database(&dir).await;
    testing::execute(&path, "UPDATE meta SET value = '99' WHERE key = 'schema'")
        .await
        .unwrap();
    let e = Database::open(&path).await.err().expect("an error");
    assert!(
        matches!(
            e,
            AnalysisError::Database(lineage::Error::NewerSchema {
                found: 99,
                known: lineage::SCHEMA_VERSION,
                ..
            })
        ),
        "{e:?}"
    );
    assert!(
        e.to_string().contains(&format!(
            "schema 99 is newer than schema {}",
            lineage::SCHEMA_VERSION
        )),
        "{e}"
    );
}

#[tokio::test]
async fn an_unknown_trait_is_a_clear_error() {
    let e = "wingspan".parse::<Trait>().unwrap_err();
    assert!(matches!(e, AnalysisError::UnknownTrait { .. }));
    let text = e.to_string();
    assert!(
        text.starts_with("unknown trait \"wingspan\"; the known traits are: fitness, speed"),
        "{text}"
    );
}

#[tokio::test]
async fn loading_reads_every_run_and_never_writes() {
    let dir = temp_dir();
    let path = small_database(&dir).await;
    let before = std::fs::read(&path).unwrap();
    let dataset = db::load_all(&[&path]).await.unwrap();
    assert_eq!(
        std::fs::read(&path).unwrap(),
        before,
        "the database file changed"
    );
    assert_eq!(dataset.runs.len(), 3, "a database given twice is read once");
    assert_eq!(dataset.encodings(), vec!["lsystem", "tree"]);
    let tree = &dataset.runs[0];
    assert_eq!(
        (tree.encoding.as_str(), tree.run, tree.generations.len()),
        ("tree", 0, 5)
    );
    assert!(tree.finished);
    assert_eq!(tree.complete_generations(), 5);
    assert!(tree.generations.iter().all(|g| g.len() == 12));
    assert!(tree.generations[0].iter().all(|i| i.parents.is_empty()));
    assert!(tree.generations[1].iter().all(|i| i.parents.len() == 2));
    let failed = tree
        .generations
        .iter()
        .flatten()
        .filter(|i| i.status == Status::Failed);
    assert!(failed.clone().all(|i| i.get(Trait::SPEED).is_none()));
}

#[tokio::test]
async fn parent_offspring_pairs_agree_with_an_independent_join() {
    let dir = temp_dir();
    let path = small_database(&dir).await;
    let dataset = db::load_all(&[&path]).await.unwrap();
    let ours = pooled_pairs(&dataset, "tree", Trait::SIZE, 1);
    let rows: Vec<(f64, f64)> = testing::query(
        &path,
        "SELECT (p1.size + p2.size) / 2.0, CAST(c.size AS REAL)
         FROM individuals c
         JOIN experiments e ON e.id = c.experiment_id
         JOIN individuals p1 ON p1.id = c.parent1_id
         JOIN individuals p2 ON p2.id = c.parent2_id
         WHERE e.encoding = 'tree' AND c.generation = 1
           AND c.status = 'ok' AND p1.status = 'ok' AND p2.status = 'ok'",
    )
    .await
    .unwrap()
    .iter()
    .map(|r| (r[0].as_f64().unwrap(), r[1].as_f64().unwrap()))
    .collect();
    let failed = testing::query(
        &path,
        "SELECT COUNT(*) FROM individuals c JOIN experiments e ON e.id = c.experiment_id
         JOIN individuals p1 ON p1.id = c.parent1_id JOIN individuals p2 ON p2.id = c.parent2_id
         WHERE e.encoding = 'tree' AND c.generation = 1
           AND 'failed' IN (c.status, p1.status, p2.status)",
    )
    .await
    .unwrap()[0][0]
        .as_i64()
        .unwrap();
    let sorted = |mut v: Vec<(f64, f64)>| {
        v.sort_by(|a, b| a.partial_cmp(b).unwrap());
        v
    };
    let ours_sorted = sorted(
        ours.pairs
            .iter()
            .map(|p| (p.midparent, p.offspring))
            .collect(),
    );
    assert_eq!(ours_sorted, sorted(rows));
    assert_eq!(ours.left_out.failed as i64, failed);
    assert_eq!(ours.left_out.missing, 0);
}

#[tokio::test]
async fn a_database_being_written_is_read_consistently() {
    let dir = temp_dir();
    let path = path_in(&dir, "open.sqlite");
    let store = synthetic::create(&path).await;
    let population = 10;
    let spec = Spec {
        population,
        generations: 3,
        ..Spec::tree(1)
    };
    // The writer starts runs one after another and writes each generation in two transactions, like the
    // master: the individuals (pending), then their results.
    let writer = {
        let store = store.clone();
        tokio::spawn(async move {
            for run in 0..40 {
                let mut r = SyntheticRun::start(&store, &spec, run).await;
                for _ in 0..spec.generations {
                    r.insert_next_generation(&store).await;
                    tokio::task::yield_now().await;
                    r.evaluate(&store).await;
                    tokio::task::yield_now().await;
                }
                r.finish(&store).await;
            }
        })
    };
    let db = Database::open(&path).await.unwrap();
    let mut reads = 0;
    let mut last_total = 0;
    while !writer.is_finished() || reads == 0 {
        let runs = db::load(&db).await.expect("a consistent read");
        reads += 1;
        let total: usize = runs
            .iter()
            .map(|r| r.generations.iter().map(Vec::len).sum::<usize>())
            .sum();
        assert!(total >= last_total, "the snapshot went back in time");
        last_total = total;
        for r in &runs {
            for (g, individuals) in r.generations.iter().enumerate() {
                assert_eq!(
                    individuals.len(),
                    population as usize,
                    "run {} generation {g} is partial",
                    r.run
                );
                let pending = individuals
                    .iter()
                    .filter(|i| i.status == Status::Pending)
                    .count();
                assert!(
                    pending == 0 || pending == individuals.len(),
                    "run {} generation {g} is half evaluated",
                    r.run
                );
                // Parents written before their children are always there.
                for i in individuals {
                    assert!(i.parents.iter().all(|p| r.individual(*p).is_some()));
                }
            }
            assert!(r.complete_generations() + 1 >= r.generations.len());
        }
        tokio::task::yield_now().await;
    }
    writer.await.unwrap();
    let runs = db::load(&db).await.unwrap();
    assert_eq!(runs.len(), 40);
    assert!(reads >= 3, "only {reads} reads overlapped the writer");
    db.close().await;
    store.close().await.unwrap();
}

#[tokio::test]
async fn lineage_walks_parents_to_the_depth_asked() {
    let dir = temp_dir();
    let path = small_database(&dir).await;
    let row = testing::query(
        &path,
        "SELECT id, parent1_id, parent2_id FROM individuals WHERE generation = 3 AND status = 'ok'
         ORDER BY id LIMIT 1",
    )
    .await
    .unwrap();
    let [child, p1, p2] = [0, 1, 2].map(|k| row[0][k].as_i64().unwrap());
    let db = Database::open(&path).await.unwrap();
    let l = db::lineage(&db, child, 2, Trait::SIZE).await.unwrap();
    let text = l.render();
    let lines: Vec<&str> = text.lines().collect();
    // The individual, two parents and four grandparents (fewer only if a grandparent is repeated).
    assert!((5..=7).contains(&lines.len()), "{text}");
    assert!(
        lines[0].starts_with(&format!("#{child} generation 3 ")),
        "{text}"
    );
    assert!(
        lines[0].contains("fitness") && lines[0].contains("size"),
        "{text}"
    );
    assert!(
        lines[1].starts_with(&format!("├─ parent 1: #{p1} generation 2 ")),
        "{text}"
    );
    assert!(
        text.contains(&format!("└─ parent 2: #{p2} generation 2 ")),
        "{text}"
    );
    assert!(
        lines
            .iter()
            .skip(1)
            .all(|l| l.contains("generation 2") || l.contains("generation 1"))
    );
    assert!(text.contains("older ancestors beyond the depth"), "{text}");
    let deep = db::lineage(&db, child, 10, Trait::FITNESS)
        .await
        .unwrap()
        .render();
    assert!(
        deep.contains("generation 0") && deep.contains("(no parents)"),
        "{deep}"
    );
    let e = db::lineage(&db, 999_999, 2, Trait::FITNESS)
        .await
        .unwrap_err();
    assert!(
        e.to_string()
            .contains("there is no individual with id 999999"),
        "{e}"
    );
}

#[tokio::test]
async fn best_lists_the_top_of_every_generation() {
    let dir = temp_dir();
    let path = small_database(&dir).await;
    let db = Database::open(&path).await.unwrap();
    let rows = db::best(&db, 2, Trait::FITNESS).await.unwrap();
    // Two tree runs of 5 generations and one L-system run of 4, two each.
    assert_eq!(rows.len(), (2 * 5 + 4) * 2);
    for pair in rows.chunks(2) {
        assert_eq!((pair[0].rank, pair[1].rank), (1, 2));
        assert_eq!(pair[0].generation, pair[1].generation);
        assert!(pair[0].value >= pair[1].value);
    }
    let dataset = db::load_all(&[&path]).await.unwrap();
    let first = &dataset.runs[0].generations[0];
    let best = first
        .iter()
        .filter_map(|i| i.get(Trait::FITNESS))
        .fold(f64::NEG_INFINITY, f64::max);
    assert_eq!(rows[0].value, best);
    let table = db::best_table(&rows, Trait::SIZE);
    assert!(
        table.to_markdown().starts_with(
            "| experiment | encoding | run | generation | rank | id | size | fitness |"
        )
    );
}

#[tokio::test]
async fn export_writes_every_individual_with_parents_and_traits() {
    let dir = temp_dir();
    let path = small_database(&dir).await;
    let db = Database::open(&path).await.unwrap();
    let out = path_in(&dir, "out/individuals.csv");
    let n = db::export_csv(&db, &out).await.unwrap();
    assert_eq!(n, 2 * 5 * 12 + 4 * 10);
    let text = std::fs::read_to_string(&out).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    for t in Trait::ALL {
        assert!(header.contains(&t.name()), "{t} missing from {header:?}");
    }
    assert!(header.contains(&"parent1_id") && header.contains(&"parent2_id"));
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), n);
    assert!(rows.iter().all(|r| r.len() == header.len()));
    let col = |name: &str| header.iter().position(|h| *h == name).unwrap();
    let child = rows.iter().find(|r| r[col("generation")] == "1").unwrap();
    assert!(child[col("parent1_id")].parse::<i64>().is_ok());
    let ok = rows.iter().find(|r| r[col("status")] == "ok").unwrap();
    assert!(ok[col("size")].parse::<f64>().is_ok() && ok[col("speed")].parse::<f64>().is_ok());
    assert!(!text.contains("NaN"));
}

#[tokio::test]
async fn several_databases_export_as_one_gzip_table_naming_each_file() {
    use std::io::Read;
    let dir = temp_dir();
    let first = small_database(&dir).await;
    let second = path_in(&dir, "second.sqlite");
    std::fs::copy(&first, &second).unwrap();
    let dbs = [
        Database::open(&first).await.unwrap(),
        Database::open(&second).await.unwrap(),
    ];
    let out = path_in(&dir, "out/all.csv.gz");
    let n = db::export_all(&dbs, &out, db::Export::Individuals)
        .await
        .unwrap();
    assert_eq!(n, 2 * (2 * 5 * 12 + 4 * 10));
    let mut text = String::new();
    flate2::read::GzDecoder::new(std::fs::File::open(&out).unwrap())
        .read_to_string(&mut text)
        .unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&header[..3], ["database", "experiment", "encoding"]);
    let rows: Vec<Vec<&str>> = lines.map(|l| l.split(',').collect()).collect();
    assert_eq!(rows.len(), n);
    let stem = |p: &std::path::Path| p.file_stem().unwrap().to_string_lossy().into_owned();
    assert_eq!(rows.iter().filter(|r| r[0] == stem(&first)).count(), n / 2);
    assert_eq!(rows.iter().filter(|r| r[0] == stem(&second)).count(), n / 2);
    // Nothing but the table is left in the folder.
    let left: Vec<_> = std::fs::read_dir(out.parent().unwrap())
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(left, [std::ffi::OsString::from("all.csv.gz")]);
}
