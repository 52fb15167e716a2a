//! Replays of a database the master really wrote (two local workers): every evaluated individual's replay
//! reproduces its stored speed and balance bit for bit, with the experiment's own [sim] settings; the
//! `analysis replay` command says so and writes the GIF and the page; a missing, pending or failed
//! individual and an unwritable output get clear messages with nothing half-written.

mod support;

use analysis::db::{self, Database, StoredOutcome};
use analysis::replay::{Replay, Verdict};
use std::path::Path;
use support::{analysis, file_names, run_two_workers};

#[test]
fn a_replay_reproduces_what_the_master_stored_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    // Settings away from the defaults, so a replay with the wrong ones could not match.
    let db_path = run_two_workers(
        dir.path(),
        "replay",
        "encoding = \"tree\"\nseed = 9\npopulation_size = 6\ngenerations = 2\n\
         [sim]\nduration = 2.5\ncontrol_rate = 10.0\nservo_speed_limit = 3.0\n",
    );

    let rows = support::db::individuals(&db_path);
    assert_eq!(rows.len(), 12);
    let (ids, stored): (Vec<i64>, Vec<_>) = support::db::block_on(async {
        let database = Database::open(&db_path).await.unwrap();
        let ids: Vec<i64> = rows.iter().map(|r| r.id).collect();
        let stored = db::stored_genotypes(&database, &ids).await.unwrap();
        database.close().await;
        (
            ids.clone(),
            ids.iter().map(|id| stored[id].clone()).collect(),
        )
    });
    let mut reproduced = 0;
    let mut best: Option<(f64, i64)> = None;
    for g in &stored {
        let StoredOutcome::Evaluated(_) = g.outcome else {
            continue;
        };
        assert_eq!(g.sim.duration, 2.5);
        let r = Replay::of_stored(g, &db_path, 15.0).unwrap();
        assert_eq!(
            r.verdict(),
            Verdict::Reproduced,
            "#{}: {:?}",
            g.id,
            r.summary()
        );
        for c in r.comparisons() {
            assert_eq!(
                c.stored.map(f64::to_bits),
                c.replayed.map(f64::to_bits),
                "#{} {}",
                g.id,
                c.name
            );
        }
        let speed = g.outcome.value("speed").unwrap();
        if best.is_none_or(|(s, _)| speed > s) {
            best = Some((speed, g.id));
        }
        reproduced += 1;
    }
    assert!(
        reproduced >= 10,
        "most robots evaluate: {reproduced} of {}",
        ids.len()
    );

    // The command: the GIF and the page, and the verdict on stdout and in the page.
    let (_, id) = best.unwrap();
    let id = id.to_string();
    let outputs = dir.path().join("out");
    std::fs::create_dir(&outputs).unwrap();
    for ext in ["gif", "html"] {
        let file = outputs.join(format!("best.{ext}"));
        let o = analysis(&[
            "replay",
            "--db",
            db_path.to_str().unwrap(),
            "--id",
            &id,
            "--out",
            file.to_str().unwrap(),
        ]);
        let stdout = String::from_utf8_lossy(&o.stdout);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        assert!(
            stdout.contains("The replay reproduces the stored speed and balance bit for bit."),
            "{stdout}"
        );
        assert!(
            stdout.contains("speed: stored") && stdout.contains("equal bit for bit"),
            "{stdout}"
        );
        // 2.5 s at 15 frames a second, both ends included.
        assert!(stdout.contains("(38 frames)"), "{stdout}");
        let bytes = std::fs::read(&file).unwrap();
        match ext {
            "gif" => assert!(bytes.starts_with(b"GIF89a")),
            _ => {
                let page = String::from_utf8(bytes).unwrap();
                assert!(page.contains("data-verdict=\"reproduced\""));
                assert!(page.contains("bit for bit"));
            }
        }
    }
    assert_eq!(file_names(&outputs), ["best.gif", "best.html"]);

    // A pending and a failed individual, in a copy of the database.
    let edited = dir.path().join("edited.sqlite");
    std::fs::copy(&db_path, &edited).unwrap();
    let (pending, failed) = (ids[0], ids[1]);
    support::db::block_on(lineage::testing::execute(
        &edited,
        &format!(
            "UPDATE individuals SET status = 'pending', fitness = NULL WHERE id = {pending};
             UPDATE individuals SET status = 'failed', fitness = NULL, failure_code = 'simulation',
                 failure = 'simulation failed: runaway velocity 12.0 m/s at t = 1.000 s' WHERE id = {failed};"
        ),
    ))
    .unwrap();
    let bad = dir.path().join("bad");
    std::fs::create_dir(&bad).unwrap();
    let replay_of = |db: &Path, id: &str, out: &Path| {
        analysis(&[
            "replay",
            "--db",
            db.to_str().unwrap(),
            "--id",
            id,
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let cases = [
        (
            replay_of(&edited, "99999", &bad.join("x.gif")),
            "holds no individual with id 99999",
        ),
        (
            replay_of(&edited, &pending.to_string(), &bad.join("x.gif")),
            "is not evaluated yet (pending)",
        ),
        (
            replay_of(&edited, &id, &bad.join("no/such/dir/x.html")),
            "cannot write",
        ),
    ];
    for (o, expected) in cases {
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!o.status.success(), "{expected}: it succeeded");
        assert!(err.contains(expected), "{expected}: {err}");
        assert!(o.status.code() != Some(101), "panicked: {err}");
        assert!(
            file_names(&bad).is_empty(),
            "{expected}: left {:?}",
            file_names(&bad)
        );
    }
    // A failed individual: drawn, with the stored failure stated.
    let still = bad.join("failed.html");
    let o = replay_of(&edited, &failed.to_string(), &still);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        stdout.contains("The stored evaluation failed (simulation failed: runaway"),
        "{stdout}"
    );
    let page = std::fs::read_to_string(&still).unwrap();
    assert!(page.contains("data-verdict=\"stored-failure\""));
    assert_eq!(file_names(&bad), ["failed.html"]);
}

/// In an experiment with a list of environments an individual's record holds the mean of its traits over
/// them, which no one simulation gives: a replay stands for its evaluation in one environment (the list's
/// first unless `--environment` names another) and reproduces the result stored there bit for bit.
#[test]
fn a_replay_in_a_list_of_environments_reproduces_the_result_stored_in_each() {
    let dir = tempfile::tempdir().unwrap();
    let db_path = run_two_workers(
        dir.path(),
        "environments",
        "encoding = \"tree\"\nseed = 4\npopulation_size = 6\ngenerations = 1\n\
         [sim]\nduration = 2.5\n\
         [[environments]]\nname = \"flat\"\n\
         [[environments]]\nname = \"hill\"\nkind = \"slope\"\nangle = 10.0\n",
    );
    let ids: Vec<i64> = support::db::individuals(&db_path)
        .iter()
        .map(|r| r.id)
        .collect();
    let stored = support::db::block_on(async {
        let database = Database::open(&db_path).await.unwrap();
        let stored = db::stored_genotypes(&database, &ids).await.unwrap();
        database.close().await;
        stored
    });
    let mut speeds_differ = false;
    let mut evaluated = 0;
    for g in stored.values() {
        let StoredOutcome::Evaluated(_) = g.outcome else {
            continue;
        };
        evaluated += 1;
        assert_eq!(g.environment.as_deref(), Some("flat"), "#{}", g.id);
        let flat = Replay::of_stored(g, &db_path, 15.0).unwrap();
        let hill =
            Replay::of_stored(&g.clone().in_environment("hill").unwrap(), &db_path, 15.0).unwrap();
        for r in [&flat, &hill] {
            assert_eq!(
                r.verdict(),
                Verdict::Reproduced,
                "#{}: {:?}",
                g.id,
                r.summary()
            );
        }
        assert!(
            hill.title.ends_with("on hill (environment 2 of 2)"),
            "{}",
            hill.title
        );
        let speed = |r: &Replay| r.outcome.as_ref().unwrap().traits.speed;
        speeds_differ |= speed(&flat) != speed(&hill);
    }
    assert!(evaluated >= 4, "most robots evaluate: {evaluated} of 6");
    assert!(speeds_differ, "the slope changes how far robots go");

    let id = stored
        .values()
        .find(|g| matches!(g.outcome, StoredOutcome::Evaluated(_)))
        .unwrap()
        .id
        .to_string();
    let replay_in = |environment: &str, out: &Path| {
        analysis(&[
            "replay",
            "--db",
            db_path.to_str().unwrap(),
            "--id",
            &id,
            "--environment",
            environment,
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let page = dir.path().join("hill.html");
    let o = replay_in("hill", &page);
    let stdout = String::from_utf8_lossy(&o.stdout);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(stdout.contains("on hill (environment 2 of 2)"), "{stdout}");
    assert!(
        stdout.contains("reproduces the stored speed and balance bit for bit"),
        "{stdout}"
    );
    // An environment the experiment does not have is refused with the ones it has, and nothing is written.
    let none = dir.path().join("none.html");
    let o = replay_in("crater", &none);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && o.status.code() != Some(101), "{err}");
    assert!(
        err.contains("no environment \"crater\"; its environments are flat, hill"),
        "{err}"
    );
    assert!(!none.exists());

    // In a copy: an individual that failed before it reached the environments (no results in them) shows
    // its failure; one stored as evaluated whose result in an environment is missing is a broken database.
    let edited = dir.path().join("edited.sqlite");
    std::fs::copy(&db_path, &edited).unwrap();
    let others: Vec<i64> = stored
        .values()
        .filter(|g| matches!(g.outcome, StoredOutcome::Evaluated(_)) && g.id.to_string() != id)
        .map(|g| g.id)
        .take(2)
        .collect();
    let (failed, broken) = (others[0], others[1]);
    support::db::block_on(lineage::testing::execute(
        &edited,
        &format!(
            "UPDATE individuals SET status = 'failed', fitness = NULL, failure_code = 'decode',
                 failure = 'does not decode: too many modules' WHERE id = {failed};
             DELETE FROM environment_results WHERE individual_id IN ({failed}, {broken});"
        ),
    ))
    .unwrap();
    let replay_of = |id: i64, out: &Path| {
        analysis(&[
            "replay",
            "--db",
            edited.to_str().unwrap(),
            "--id",
            &id.to_string(),
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let o = replay_of(failed, &dir.path().join("failed.html"));
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    assert!(
        String::from_utf8_lossy(&o.stdout)
            .contains("The stored evaluation failed (does not decode: too many modules)"),
        "{o:?}"
    );
    let o = replay_of(broken, &dir.path().join("broken.html"));
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && o.status.code() != Some(101), "{err}");
    assert!(
        err.contains("its result in environment 0 (flat) is missing"),
        "{err}"
    );
    assert!(!dir.path().join("broken.html").exists());

    // The exported model of its evaluation on the hill carries the hill: gravity tilted 10 degrees.
    let models = dir.path().join("models");
    std::fs::create_dir(&models).unwrap();
    let o = analysis(&[
        "export-model",
        "--db",
        db_path.to_str().unwrap(),
        "--id",
        &id,
        "--environment",
        "hill",
        "--out",
        models.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let mjcf = std::fs::read_to_string(models.join(format!("individual-{id}.xml"))).unwrap();
    assert!(
        mjcf.contains("on hill (environment 2 of 2)"),
        "no provenance of the hill"
    );
    let gravity = mjcf
        .split("gravity=\"")
        .nth(1)
        .and_then(|s| s.split('"').next())
        .expect("a tilted gravity");
    let g: Vec<f64> = gravity
        .split_whitespace()
        .map(|v| v.parse().unwrap())
        .collect();
    let angle = (g[0].hypot(g[1]) / -g[2]).atan().to_degrees();
    assert!(
        (angle - 10.0).abs() < 1e-6,
        "gravity {gravity}: {angle} degrees"
    );
}
