//! Careless and hostile input to the master and the analysis, from the command line: a database path is a
//! file name, never a URL; foreign, empty and malformed files are refused without a byte of them changing
//! (and without `-wal`/`-shm` files left beside them); config numbers are bounded before anything is written;
//! and the messages name the real problem.

mod support;

use std::path::{Path, PathBuf};
use std::process::Output;
use support::{analysis, master};

fn config(dir: &Path, extra: &str) -> PathBuf {
    let path = dir.join("c.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"t\"\nencoding = \"tree\"\nseed = 7\npopulation_size = 4\ngenerations = 2\n\
             database = \"db.sqlite\"\n{extra}[sim]\nduration = 1.0\n"
        ),
    )
    .unwrap();
    path
}

/// `master run --config CFG --local-workers 1 --db DB`.
fn run_local(cfg: &Path, db: &Path) -> Output {
    master(&[
        "run",
        "--config",
        cfg.to_str().unwrap(),
        "--local-workers",
        "1",
        "--db",
        db.to_str().unwrap(),
    ])
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every file in `dir` with its bytes.
fn snapshot(dir: &Path) -> Vec<(String, Vec<u8>)> {
    let mut files: Vec<_> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.is_file())
        .map(|p| {
            (
                p.file_name().unwrap().to_string_lossy().into_owned(),
                std::fs::read(&p).unwrap(),
            )
        })
        .collect();
    files.sort();
    files
}

/// A foreign SQLite file, written with the lineage crate's raw-SQL door for tests.
fn foreign(path: &Path, sql: &str) {
    support::db::block_on(lineage::testing::execute(path, sql)).unwrap();
}

#[test]
fn a_database_path_is_a_file_name_never_an_sqlite_url() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), "");
    let odd = dir.path().join("db.sqlite?mode=memory");
    let o = run_local(&cfg, &odd);
    assert!(o.status.success(), "{}", stderr(&o));
    let c = support::db::read(&odd).expect("the run is in the file of that very name");
    assert_eq!(c.individuals.len(), 8);

    // With a foreign dbA.sqlite present, db%41.sqlite is a new file, and dbA.sqlite is left alone.
    let other = tempfile::tempdir().unwrap();
    foreign(
        &other.path().join("dbA.sqlite"),
        "CREATE TABLE birds (name TEXT)",
    );
    let before = snapshot(other.path());
    let escaped = other.path().join("db%41.sqlite");
    let o = run_local(&cfg, &escaped);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(escaped.is_file());
    let after: Vec<_> = snapshot(other.path())
        .into_iter()
        .filter(|(n, _)| n == "dbA.sqlite")
        .collect();
    assert_eq!(after, before, "the foreign dbA.sqlite changed");
}

#[test]
fn foreign_empty_and_broken_files_are_refused_unchanged_by_master_and_analysis() {
    let dir = tempfile::tempdir().unwrap();
    let cfg = config(dir.path(), "");
    let files = tempfile::tempdir().unwrap();
    foreign(
        &files.path().join("birds.sqlite"),
        "CREATE TABLE birds (name TEXT)",
    );
    foreign(
        &files.path().join("meta.sqlite"),
        "CREATE TABLE meta (key TEXT PRIMARY KEY, value TEXT); INSERT INTO meta VALUES ('application', 'photos')",
    );
    foreign(
        &files.path().join("wal.sqlite"),
        "PRAGMA journal_mode = WAL; CREATE TABLE birds (name TEXT)",
    );
    std::fs::write(files.path().join("empty.sqlite"), b"").unwrap();
    std::fs::write(
        files.path().join("notes.sqlite"),
        "not a database at all, just words ".repeat(100),
    )
    .unwrap();
    let before = snapshot(files.path());
    for (name, says) in [
        ("birds.sqlite", "not a heredity run database"),
        ("meta.sqlite", "application = \"photos\""),
        ("wal.sqlite", "not a heredity run database"),
        ("notes.sqlite", "not an SQLite database"),
    ] {
        let db = files.path().join(name);
        let o = run_local(&cfg, &db);
        assert!(!o.status.success(), "master took {name}");
        assert!(stderr(&o).contains(says), "{name}: {}", stderr(&o));
        let o = analysis(&[
            "report",
            "--db",
            db.to_str().unwrap(),
            "--out",
            dir.path().join("r").to_str().unwrap(),
        ]);
        assert!(!o.status.success(), "analysis took {name}");
        assert!(stderr(&o).contains(says), "{name}: {}", stderr(&o));
    }
    let empty = files.path().join("empty.sqlite");
    let o = master(&["resume", "--db", empty.to_str().unwrap()]);
    assert!(stderr(&o).contains("holds no experiment"), "{}", stderr(&o));
    assert_eq!(
        snapshot(files.path()),
        before,
        "a refused file changed, or -wal/-shm appeared"
    );
}

#[test]
fn reading_a_heredity_database_changes_nothing_on_disk() {
    let dir = tempfile::tempdir().unwrap();
    let data = tempfile::tempdir().unwrap();
    let fixture =
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../analysis/tests/data/schema1/tree.sqlite");
    std::fs::copy(fixture, data.path().join("tree.sqlite")).unwrap();
    let before = snapshot(data.path());
    let db = data.path().join("tree.sqlite");
    for args in [
        vec![
            "report",
            "--db",
            db.to_str().unwrap(),
            "--out",
            dir.path().join("r").to_str().unwrap(),
            "--trait",
            "size",
        ],
        vec!["best", "--db", db.to_str().unwrap()],
        vec![
            "export",
            "--db",
            db.to_str().unwrap(),
            "--out",
            dir.path().join("e.csv").to_str().unwrap(),
        ],
    ] {
        let o = analysis(&args);
        assert!(o.status.success(), "{args:?}: {}", stderr(&o));
    }
    assert_eq!(
        snapshot(data.path()),
        before,
        "reading changed the folder of a WAL database"
    );
}

#[test]
fn config_numbers_are_bounded_before_anything_is_written() {
    for (extra, says) in [
        ("[dispatch]\ndeadline = 1e300\n", "dispatch.deadline"),
        ("population_size = 20000000\n", "population_size"),
        ("generations = 4294967295\n", "generations"),
    ] {
        let dir = tempfile::tempdir().unwrap();
        // `extra` may carry a table, which must come after the top-level keys of the config.
        let cfg = if extra.starts_with('[') {
            let path = dir.path().join("c.toml");
            std::fs::write(
                &path,
                format!(
                    "name = \"t\"\nencoding = \"tree\"\nseed = 7\npopulation_size = 4\ngenerations = 2\n\
                     database = \"db.sqlite\"\n{extra}"
                ),
            )
            .unwrap();
            path
        } else {
            let text = std::fs::read_to_string(config(dir.path(), "")).unwrap();
            let key = extra.split(" =").next().unwrap();
            let kept: String = text
                .lines()
                .filter(|l| !l.starts_with(key))
                .map(|l| format!("{l}\n"))
                .collect();
            let path = dir.path().join("c.toml");
            std::fs::write(&path, format!("{extra}{kept}")).unwrap();
            path
        };
        let db = dir.path().join("db.sqlite");
        let o = master(&[
            "run",
            "--config",
            cfg.to_str().unwrap(),
            "--db",
            db.to_str().unwrap(),
        ]);
        assert_eq!(o.status.code(), Some(1), "{extra}: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{extra}: {}", stderr(&o));
        assert!(!db.exists(), "{extra}: a database was written");
    }
}

#[test]
fn messages_name_the_real_problem() {
    let dir = tempfile::tempdir().unwrap();
    let o = analysis(&["report", "--db", dir.path().to_str().unwrap()]);
    assert!(stderr(&o).contains("is a directory"), "{}", stderr(&o));

    let empty = dir.path().join("empty.sqlite");
    support::db::block_on(async {
        lineage::Store::open(&empty)
            .await
            .unwrap()
            .close()
            .await
            .unwrap()
    });
    let o = analysis(&[
        "report",
        "--db",
        empty.to_str().unwrap(),
        "--out",
        dir.path().join("r").to_str().unwrap(),
    ]);
    let e = stderr(&o);
    assert!(
        e.contains("nothing to report in") && e.contains("no experiment runs"),
        "{e}"
    );
    assert!(!e.contains("cannot write the report"), "{e}");

    let cfg = dir.path().join("nan.toml");
    std::fs::write(
        &cfg,
        "name = \"t\"\nencoding = \"tree\"\nseed = 7\ndatabase = \"db.sqlite\"\n[sim]\nduration = nan\n",
    )
    .unwrap();
    let o = master(&["run", "--config", cfg.to_str().unwrap()]);
    assert!(stderr(&o).contains("sim.duration = NaN"), "{}", stderr(&o));
}
