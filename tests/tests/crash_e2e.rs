//! The master against the faults of a real machine, each ending in the database of an undisturbed run: a
//! kill -9 at twenty random points of one run (some right at a generation's end, where it marks the
//! generation done and breeds the next), a database disk that fills up mid-run, and a database folder that
//! is read-only. The last two mount a small tmpfs of their own (root only; unmounted on drop).

mod support;

use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};
use support::db::{contents, evaluated, read};
use support::{Proc, master, spawn_master, start_worker, wait_until};

const POPULATION: i64 = 6;
const GENERATIONS: i64 = 4;
const KILLS: usize = 20;

/// A small tree run whose database is `db`, its config `STEM.toml` in `dir`.
fn config(dir: &Path, db: &Path) -> PathBuf {
    let stem = db.file_stem().unwrap().to_str().unwrap();
    let path = dir.join(format!("{stem}.toml"));
    std::fs::write(
        &path,
        format!(
            "name = \"crash\"\nencoding = \"tree\"\nseed = 21\npopulation_size = {POPULATION}\n\
             generations = {GENERATIONS}\ndatabase = \"{}\"\n[sim]\nduration = 1.0\n",
            db.display()
        ),
    )
    .unwrap();
    path
}

/// `master run --config CFG --worker URL` (the config names the database); it continues an unfinished run.
fn run_args(cfg: &Path, worker: &Proc) -> Vec<String> {
    vec![
        "run".into(),
        "--config".into(),
        cfg.to_str().unwrap().into(),
        "--worker".into(),
        worker.url(),
    ]
}

fn run_to_the_end(cfg: &Path, worker: &Proc) -> std::process::Output {
    let args = run_args(cfg, worker);
    master(&args.iter().map(String::as_str).collect::<Vec<_>>())
}

fn assert_finished(db: &Path) {
    let c = read(db).unwrap();
    assert_eq!(c.individuals.len() as i64, POPULATION * GENERATIONS);
    assert!(
        c.experiments.iter().all(|e| e.finished),
        "experiment finished"
    );
    assert_eq!(c.generations.len() as i64, GENERATIONS);
    assert!(
        c.generations.iter().all(|g| g.completed),
        "every generation done"
    );
}

/// The undisturbed run's database contents.
fn undisturbed(dir: &Path, worker: &Proc) -> Vec<String> {
    let db = dir.join("undisturbed.sqlite");
    let out = run_to_the_end(&config(dir, &db), worker);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_finished(&db);
    contents(&db)
}

/// SplitMix64: the kill points come from a fixed seed, so a failure replays.
struct Points(u64);

impl Points {
    fn next(&mut self, below: u64) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        (z ^ (z >> 31)) % below
    }
}

/// Where a kill lands: once `stored` results are in the database, `delay` later.
#[derive(Debug, Clone, Copy)]
struct KillPoint {
    stored: i64,
    delay: Duration,
}

/// Twenty points in the order the run reaches them: half at a generation's last result (the master then
/// marks the generation, breeds and writes the next in the few milliseconds after it), half anywhere.
fn kill_points() -> Vec<KillPoint> {
    let mut rng = Points(0x6b69_6c6c);
    let total = (POPULATION * GENERATIONS) as u64;
    let mut points: Vec<KillPoint> = (0..KILLS)
        .map(|k| {
            let stored = if k % 2 == 0 {
                POPULATION * (1 + rng.next(GENERATIONS as u64 - 1) as i64)
            } else {
                1 + rng.next(total - 1) as i64
            };
            KillPoint {
                stored,
                delay: Duration::from_millis(rng.next(25)),
            }
        })
        .collect();
    points.sort_by_key(|p| (p.stored, p.delay));
    points
}

#[test]
fn a_master_killed_at_twenty_random_points_ends_in_the_undisturbed_database() {
    let dir = tempfile::tempdir().unwrap();
    let worker = start_worker("127.0.0.1:0", 1);
    let reference = undisturbed(dir.path(), &worker);

    let db = dir.path().join("killed.sqlite");
    let cfg = config(dir.path(), &db);
    let args = run_args(&cfg, &worker);
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let mut interrupted = 0;
    for (k, point) in kill_points().into_iter().enumerate() {
        let mut m = spawn_master(&args, &dir.path().join(format!("master-{k}.log")));
        let reached = wait_until(Duration::from_secs(120), || {
            evaluated(&db) >= point.stored || m.child.try_wait().unwrap().is_some()
        });
        assert!(
            reached,
            "kill {k} at {point:?}: the master neither stored nor ended"
        );
        std::thread::sleep(point.delay);
        if m.child.try_wait().unwrap().is_none() {
            interrupted += 1;
        }
        m.kill();
    }
    assert!(
        interrupted >= KILLS * 3 / 4,
        "only {interrupted} of {KILLS} kills found the master still running"
    );
    let out = run_to_the_end(&cfg, &worker);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    assert_finished(&db);
    assert_eq!(
        contents(&db),
        reference,
        "killed {KILLS} times vs undisturbed"
    );
}

/// A tmpfs of `size` mounted on a fresh folder, unmounted (lazily, should anything still hold it) on drop.
struct Tmpfs {
    dir: tempfile::TempDir,
}

impl Tmpfs {
    /// `None` (the test skips) when not root; a failed mount as root is a failure.
    fn mount(size: &str) -> Option<Tmpfs> {
        if !is_root() {
            eprintln!("skipped: mounting a tmpfs needs root");
            return None;
        }
        let dir = tempfile::tempdir().unwrap();
        let opts = format!("size={size},mode=0700");
        mount(&["-t", "tmpfs", "-o", &opts, "tmpfs", path(dir.path())]);
        Some(Tmpfs { dir })
    }

    fn path(&self) -> &Path {
        self.dir.path()
    }

    fn remount(&self, opts: &str) {
        mount(&["-o", &format!("remount,{opts}"), path(self.path())]);
    }
}

impl Drop for Tmpfs {
    fn drop(&mut self) {
        let _ = Command::new("umount")
            .arg("-l")
            .arg(self.dir.path())
            .status();
    }
}

fn is_root() -> bool {
    Command::new("id")
        .arg("-u")
        .output()
        .is_ok_and(|o| String::from_utf8_lossy(&o.stdout).trim() == "0")
}

fn path(p: &Path) -> &str {
    p.to_str().expect("a UTF-8 temporary path")
}

fn mount(args: &[&str]) {
    let out = Command::new("mount")
        .args(args)
        .output()
        .expect("run mount");
    assert!(
        out.status.success(),
        "mount {args:?}: {}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Fills the file system of `dir` with a file of zeros until it has no space left.
fn fill(dir: &Path) -> PathBuf {
    use std::io::Write;
    let filler = dir.join("filler");
    let mut f = std::fs::File::create(&filler).unwrap();
    let block = vec![0u8; 4096];
    while f.write_all(&block).and_then(|()| f.sync_data()).is_ok() {}
    filler
}

fn stderr(out: &std::process::Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// The master waited on until it ends, with a bound.
fn wait_for_exit(m: &mut Proc, timeout: Duration) -> std::process::ExitStatus {
    let end = Instant::now() + timeout;
    loop {
        if let Some(status) = m.child.try_wait().unwrap() {
            return status;
        }
        assert!(
            Instant::now() < end,
            "the master did not stop within {timeout:?}"
        );
        std::thread::sleep(Duration::from_millis(20));
    }
}

#[test]
fn a_database_disk_that_fills_up_stops_the_master_clearly_and_the_resume_is_exact() {
    let Some(disk) = Tmpfs::mount("2m") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let worker = start_worker("127.0.0.1:0", 1);
    let reference = undisturbed(dir.path(), &worker);

    let db = disk.path().join("full.sqlite");
    let cfg = config(dir.path(), &db);
    let args = run_args(&cfg, &worker);
    let log = dir.path().join("full.log");
    let mut m = spawn_master(&args.iter().map(String::as_str).collect::<Vec<_>>(), &log);
    assert!(
        wait_until(Duration::from_secs(120), || evaluated(&db)
            >= POPULATION * 2),
        "the master never stored two generations"
    );
    let filler = fill(disk.path());
    let status = wait_for_exit(&mut m, Duration::from_secs(120));
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(
        !status.success(),
        "the master went on with a full disk:\n{text}"
    );
    assert!(
        text.contains("full") && text.contains(path(&db)),
        "the error names the full disk and the database:\n{text}"
    );
    assert!(!text.contains("panicked"), "{text}");
    let stored = read(&db).expect("the database is intact and readable");
    assert!(
        (stored.individuals.len() as i64) < POPULATION * GENERATIONS
            || !stored.experiments[0].finished
    );

    std::fs::remove_file(filler).unwrap();
    let out = run_to_the_end(&cfg, &worker);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_finished(&db);
    assert_eq!(
        contents(&db),
        reference,
        "resumed after the full disk vs undisturbed"
    );
}

#[test]
fn a_read_only_database_folder_is_refused_clearly_and_changes_nothing() {
    let Some(disk) = Tmpfs::mount("16m") else {
        return;
    };
    let dir = tempfile::tempdir().unwrap();
    let worker = start_worker("127.0.0.1:0", 1);
    let reference = undisturbed(dir.path(), &worker);

    // A run cut short by a kill, then its folder made read-only.
    let db = disk.path().join("part.sqlite");
    let cfg = config(dir.path(), &db);
    let args = run_args(&cfg, &worker);
    let mut m = spawn_master(
        &args.iter().map(String::as_str).collect::<Vec<_>>(),
        &dir.path().join("part.log"),
    );
    assert!(wait_until(Duration::from_secs(120), || evaluated(&db) >= POPULATION));
    m.kill();
    let before = contents(&db);
    let files = support::file_names(disk.path());
    let bytes: Vec<Vec<u8>> = files
        .iter()
        .map(|f| std::fs::read(disk.path().join(f)).unwrap())
        .collect();
    disk.remount("ro");

    let out = run_to_the_end(&cfg, &worker);
    let text = stderr(&out);
    assert!(
        !out.status.success(),
        "the master ran in a read-only folder:\n{text}"
    );
    assert!(
        text.contains("read-only") && text.contains(path(&db)),
        "the error names the read-only database:\n{text}"
    );
    assert!(!text.contains("panicked"), "{text}");
    assert_eq!(
        support::file_names(disk.path()),
        files,
        "no file added or removed"
    );
    for (f, b) in files.iter().zip(&bytes) {
        assert_eq!(
            &std::fs::read(disk.path().join(f)).unwrap(),
            b,
            "{f} unchanged"
        );
    }

    // A new run whose database would go there is refused the same way, before anything is written.
    let fresh = config(dir.path(), &disk.path().join("new.sqlite"));
    let out = run_to_the_end(&fresh, &worker);
    assert!(
        !out.status.success() && stderr(&out).contains("read-only"),
        "{}",
        stderr(&out)
    );
    assert_eq!(support::file_names(disk.path()), files);

    disk.remount("rw");
    assert_eq!(contents(&db), before);
    let out = run_to_the_end(&cfg, &worker);
    assert!(out.status.success(), "{}", stderr(&out));
    assert_finished(&db);
    assert_eq!(
        contents(&db),
        reference,
        "resumed once writable vs undisturbed"
    );
}
