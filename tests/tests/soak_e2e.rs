//! A soak of the master (ignored in CI; a few minutes): four workers that die (kill -9) and come back on
//! their address at random, one at a time, over `HEREDITY_SOAK_GENERATIONS` (300) generations of a tiny
//! run. The database equals an undisturbed run's, and the master's resident memory and open descriptors,
//! sampled over the run and printed, stay flat.
//!
//! `HEREDITY_SOAK_GENERATIONS=300 cargo test -p heredity-tests --test soak_e2e -- --ignored --nocapture`

mod support;

use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};
use support::db::contents;
use support::{Proc, master_ok, spawn_master, start_worker};

const POPULATION: usize = 4;
const WORKERS: usize = 4;

fn config(dir: &Path, generations: usize) -> PathBuf {
    let path = dir.join("soak.toml");
    std::fs::write(
        &path,
        format!(
            "name = \"soak\"\nencoding = \"tree\"\nseed = 51\npopulation_size = {POPULATION}\n\
             generations = {generations}\ndatabase = \"{}\"\n[sim]\nduration = 0.5\n\
             [dispatch]\nmax_attempts = 20\n",
            dir.join("default.sqlite").display()
        ),
    )
    .unwrap();
    path
}

/// Resident memory (KiB) and open descriptors of `pid`, or `None` once it is gone.
fn resources(pid: u32) -> Option<(u64, usize)> {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).ok()?;
    let rss = status
        .lines()
        .find_map(|l| l.strip_prefix("VmRSS:"))?
        .trim()
        .trim_end_matches("kB")
        .trim()
        .parse()
        .ok()?;
    let fds = std::fs::read_dir(format!("/proc/{pid}/fd")).ok()?.count();
    Some((rss, fds))
}

/// SplitMix64, for which worker dies and how long it stays away.
struct Draws(u64);

impl Draws {
    fn below(&mut self, n: u64) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        (z ^ (z >> 31)) % n
    }
}

fn urls_args(cfg: &Path, db: &Path, urls: &[String]) -> Vec<String> {
    let mut args = vec![
        "run".to_string(),
        "--config".into(),
        cfg.to_str().unwrap().into(),
        "--db".into(),
        db.to_str().unwrap().into(),
    ];
    for u in urls {
        args.extend(["--worker".to_string(), u.clone()]);
    }
    args
}

#[test]
#[ignore = "a soak of a few minutes; run with --ignored"]
fn four_workers_dying_and_coming_back_for_hundreds_of_generations_change_nothing() {
    let generations: usize = std::env::var("HEREDITY_SOAK_GENERATIONS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(300);
    let dir = tempfile::tempdir().unwrap();
    let d = dir.path();
    let cfg = config(d, generations);
    let mut workers: Vec<Proc> = (0..WORKERS)
        .map(|_| start_worker("127.0.0.1:0", 1))
        .collect();
    let addrs: Vec<String> = workers.iter().map(|w| w.addr.clone().unwrap()).collect();
    let urls: Vec<String> = workers.iter().map(Proc::url).collect();

    let db = d.join("soak.sqlite");
    let log = d.join("master.log");
    let args = urls_args(&cfg, &db, &urls);
    let started = Instant::now();
    let mut m = spawn_master(&args.iter().map(String::as_str).collect::<Vec<_>>(), &log);
    let mut draws = Draws(0x736f_616b);
    let mut samples: Vec<(f64, (u64, usize))> = Vec::new();
    let mut kills = 0;
    while m.child.try_wait().unwrap().is_none() {
        // A process still being exec'd has no resident set yet.
        if let Some(r) = resources(m.pid()).filter(|r| r.0 > 0) {
            samples.push((started.elapsed().as_secs_f64(), r));
        }
        // One worker at a time dies and is away for 0.2-1.2 s; the others carry the run meanwhile.
        let victim = draws.below(WORKERS as u64) as usize;
        std::thread::sleep(Duration::from_millis(300 + draws.below(700)));
        workers[victim].kill();
        kills += 1;
        std::thread::sleep(Duration::from_millis(200 + draws.below(1000)));
        workers[victim] = start_worker(&addrs[victim], 1);
    }
    let status = m.child.wait().unwrap();
    let text = std::fs::read_to_string(&log).unwrap();
    assert!(status.success(), "master failed:\n{text}");

    let calm = d.join("calm.sqlite");
    master_ok(
        &urls_args(&cfg, &calm, &urls[..1])
            .iter()
            .map(String::as_str)
            .collect::<Vec<_>>(),
    );
    assert_eq!(
        contents(&db),
        contents(&calm),
        "{kills} worker deaths vs undisturbed"
    );

    eprintln!(
        "{generations} generations, {kills} worker deaths, {:.0} s; master: seconds, resident MiB, open descriptors:",
        started.elapsed().as_secs_f64()
    );
    let step = (samples.len() / 10).max(1);
    for (t, (rss, fds)) in samples.iter().step_by(step) {
        eprintln!("{t:>8.1} {:>8.1} {fds:>4}", *rss as f64 / 1024.0);
    }
    let (half, last) = (samples[samples.len() / 2].1, samples[samples.len() - 1].1);
    assert!(last.1 <= half.1 + 4, "descriptors grow: {samples:?}");
    assert!(
        last.0 <= half.0 + half.0 / 5,
        "memory grows over the second half: {samples:?}"
    );
}
