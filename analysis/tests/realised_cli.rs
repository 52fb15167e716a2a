//! `analysis heritability --method realised` and `analysis genetic-correlations` on synthetic databases, and
//! their bad input (one or two generations, a trait other than fitness, a single trait) answered by a stated
//! "not estimable" or an error naming the problem, never a panic or a silent number.

mod common;

use common::cli::{analysis, json, text, tree_database as database};
use common::temp_dir;

#[tokio::test]
async fn realised_heritability_gives_each_run_and_the_pool_beside_the_other_estimators() {
    let dir = temp_dir();
    let db = database(&dir, "run.sqlite", 6).await;
    let out = json(&analysis(&[
        "heritability",
        "--method",
        "realised",
        "--db",
        &db,
        "--json",
    ]));
    assert_eq!(out["method"], "realised");
    let rows = out["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 3, "{out:#}");
    for r in rows {
        let h2 = r["h2"].as_f64().unwrap_or_else(|| panic!("{r:#}"));
        let (lo, hi) = (
            r["ci_low"].as_f64().unwrap(),
            r["ci_high"].as_f64().unwrap(),
        );
        assert!(lo < h2 && h2 < hi, "{r:#}");
        assert!(r["midparent"]["h2"].is_f64(), "{r:#}");
        assert!(r["animal"]["h2"].is_f64(), "{r:#}");
        assert_eq!(r["note"], "");
    }
    assert_eq!(rows[2]["scope"]["kind"], "pooled");
    assert_eq!(
        rows[2]["generations"], 10,
        "five generations of selection per run"
    );
    let table = analysis(&["heritability", "--method", "realised", "--db", &db]);
    assert!(table.status.success(), "{}", text(&table.stderr));
    let stdout = text(&table.stdout);
    assert!(
        stdout.contains("| encoding | scope | generations |"),
        "{stdout}"
    );
    assert!(!stdout.contains("NaN"));

    let refused = analysis(&[
        "heritability",
        "--method",
        "realised",
        "--db",
        &db,
        "--trait",
        "size",
    ]);
    assert!(!refused.status.success());
    let e = text(&refused.stderr);
    assert!(e.contains("fitness") && !e.contains("panicked"), "{e}");
}

#[tokio::test]
async fn a_run_of_two_generations_has_no_realised_heritability_and_says_why() {
    let dir = temp_dir();
    let db = database(&dir, "short.sqlite", 2).await;
    let out = json(&analysis(&[
        "heritability",
        "--method",
        "realised",
        "--db",
        &db,
        "--json",
    ]));
    for r in out["rows"].as_array().unwrap() {
        assert!(r["h2"].is_null(), "{r:#}");
        let note = r["note"].as_str().unwrap();
        assert!(
            note.starts_with("not estimable: ") && note.contains("at least 3 needed"),
            "{note}"
        );
    }
}

#[tokio::test]
async fn genetic_correlations_give_a_matrix_per_encoding_and_refuse_one_trait() {
    let dir = temp_dir();
    let db = database(&dir, "run.sqlite", 4).await;
    let out = json(&analysis(&[
        "genetic-correlations",
        "--db",
        &db,
        "--trait",
        "size",
        "--trait",
        "speed",
        "--trait",
        "limbs",
        "--generations",
        "all",
        "--bootstrap",
        "200",
        "--json",
    ]));
    let m = &out["matrices"][0];
    assert_eq!(m["encoding"], "tree");
    assert_eq!(m["generations"], "all");
    assert_eq!(m["pairs"].as_array().unwrap().len(), 3);
    for p in m["pairs"].as_array().unwrap() {
        match p["r"].as_f64() {
            Some(r) => assert!(r.is_finite(), "{p:#}"),
            None => assert!(
                p["note"].as_str().unwrap().starts_with("not estimable"),
                "{p:#}"
            ),
        }
    }
    let table = analysis(&["genetic-correlations", "--db", &db]);
    assert!(table.status.success(), "{}", text(&table.stderr));
    let stdout = text(&table.stdout);
    assert!(
        stdout.contains("| trait | proportion | size | limbs | coverage | speed | balance |"),
        "{stdout}"
    );
    assert!(!stdout.contains("NaN"));
    let one = analysis(&["genetic-correlations", "--db", &db, "--trait", "size"]);
    assert!(!one.status.success());
    assert!(
        text(&one.stderr).contains("two traits"),
        "{}",
        text(&one.stderr)
    );
}
