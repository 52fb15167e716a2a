//! `analysis heritability`: both estimators on synthetic databases, and every kind of bad input (one
//! generation, a trait without variance, an unknown trait, a broken pedigree) answered by a stated
//! "not estimable" row or an error naming the problem, never a panic or a silent number.

mod common;

use common::cli::{analysis, json, text, tree_database as database};
use common::{path_in, temp_dir};
use lineage::testing;
use serde_json::Value;

#[tokio::test]
async fn both_methods_give_a_row_per_trait_and_scope() {
    let dir = temp_dir();
    let db = database(&dir, "run.sqlite", 6).await;
    let out = json(&analysis(&[
        "heritability",
        "--method",
        "animal",
        "--db",
        &db,
        "--trait",
        "size",
        "--trait",
        "speed",
        "--json",
    ]));
    assert_eq!(out["method"], "animal");
    let rows = out["rows"].as_array().expect("rows");
    // Two runs and the pool, for each of two traits.
    assert_eq!(rows.len(), 6, "{out:#}");
    let pooled: Vec<&Value> = rows
        .iter()
        .filter(|r| r["scope"]["kind"] == "pooled")
        .collect();
    assert_eq!(pooled.len(), 2);
    for r in rows {
        let o = &r["fit"]["outcome"];
        assert_eq!(o["status"], "estimated", "{r:#}");
        let h2 = o["h2"].as_f64().expect("h2");
        assert!((0.0..1.0).contains(&h2), "{r:#}");
        let (lo, hi) = (
            o["interval"]["lower"].as_f64().unwrap(),
            o["interval"]["upper"].as_f64().unwrap(),
        );
        assert!(lo <= h2 && h2 <= hi, "{r:#}");
        assert_eq!(r["generations"], 6);
    }
    // The pool holds both runs' animals, base animals and records.
    let count = |r: &Value, k: &str| r["fit"]["counts"][k].as_u64().unwrap();
    let runs: Vec<&Value> = rows
        .iter()
        .filter(|r| r["scope"]["kind"] == "run" && r["trait"] == "size")
        .collect();
    let pool = pooled.iter().find(|r| r["trait"] == "size").unwrap();
    for k in ["animals", "base_animals", "records"] {
        assert_eq!(count(pool, k), count(runs[0], k) + count(runs[1], k), "{k}");
    }
    assert_eq!(count(pool, "animals"), 2 * 16 * 6);
    assert_eq!(count(pool, "base_animals"), 2 * 16);

    // The table: a header and one line per row; progress goes to stderr, not into the table.
    let o = analysis(&[
        "heritability",
        "--method",
        "animal",
        "--db",
        &db,
        "--trait",
        "size",
    ]);
    assert!(o.status.success(), "{}", text(&o.stderr));
    let table = text(&o.stdout);
    assert!(
        table.contains(
            "| encoding | trait | inheritance | scope | generations | animals | base | records | h2 | se |"
        ),
        "{table}"
    );
    assert_eq!(
        table
            .lines()
            .filter(|l| l.starts_with("| tree | size |"))
            .count(),
        3,
        "{table}"
    );
    assert!(text(&o.stderr).contains("pooled (2 runs)"));

    // Mosaic inheritance beside Mendelian: these synthetic robots have no genotypes to breed again, so
    // their shares stay unknown, are taken as half each, and every mosaic row says so.
    let out = json(&analysis(&[
        "heritability",
        "--method",
        "animal",
        "--inheritance",
        "mendelian",
        "--inheritance",
        "mosaic",
        "--db",
        &db,
        "--trait",
        "size",
        "--json",
    ]));
    let rows = out["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 6);
    for r in rows {
        let mosaic = r["inheritance"] == "mosaic";
        assert_eq!(r["unknown_shares"].as_u64().unwrap() > 0, mosaic, "{r}");
        assert_eq!(
            r["note"].as_str().unwrap().contains("shares unknown"),
            mosaic,
            "{r}"
        );
    }

    // The paper's estimator: generation 1 on 0, pooled.
    let out = json(&analysis(&[
        "heritability",
        "--method",
        "midparent",
        "--db",
        &db,
        "--trait",
        "size",
        "--json",
    ]));
    let rows = out["rows"].as_array().expect("rows");
    assert_eq!(rows.len(), 1);
    assert_eq!(rows[0]["runs"], 2);
    assert!(rows[0]["h2"].as_f64().is_some(), "{out:#}");
    // The influence diagnostic leaves out 1 % of the pairs, rounded up, and refits.
    assert_eq!(rows[0]["influential"], 1, "{out:#}");
    assert!(rows[0]["h2_without_influential"].as_f64().is_some());
    assert_eq!(out["scale"], "raw");

    // On the log scale: each estimator on log(size + c), c a hundredth of the median size.
    for method in ["midparent", "animal"] {
        let raw = json(&analysis(&[
            "heritability",
            "--method",
            method,
            "--db",
            &db,
            "--trait",
            "size",
            "--json",
        ]));
        let out = json(&analysis(&[
            "heritability",
            "--method",
            method,
            "--scale",
            "log",
            "--db",
            &db,
            "--trait",
            "size",
            "--json",
        ]));
        assert_eq!(out["scale"], "log");
        let offset = &out["log_offsets"][0];
        assert_eq!(offset["trait"], "size");
        assert!(offset["offset"]["Ok"].as_f64().unwrap() > 0.0, "{out:#}");
        let h2 = |o: &Value| {
            o["rows"][0]["h2"]
                .as_f64()
                .or(o["rows"][0]["fit"]["outcome"]["h2"].as_f64())
        };
        assert_ne!(
            h2(&out),
            h2(&raw),
            "{method}: the scale changes the estimate"
        );
    }
}

#[tokio::test]
async fn one_generation_is_not_estimable_and_says_why() {
    let dir = temp_dir();
    let db = database(&dir, "first.sqlite", 1).await;
    let out = json(&analysis(&[
        "heritability",
        "--method",
        "animal",
        "--db",
        &db,
        "--trait",
        "speed",
        "--json",
    ]));
    for r in out["rows"].as_array().unwrap() {
        let o = &r["fit"]["outcome"];
        assert_eq!(o["status"], "not_estimable", "{r:#}");
        assert_eq!(o["reason"], "no_relatives", "{r:#}");
        assert!(o.get("h2").is_none(), "no number for a non-estimate: {r:#}");
        assert!(
            r["note"].as_str().unwrap().contains("not separable"),
            "{r:#}"
        );
    }
    let o = analysis(&[
        "heritability",
        "--method",
        "animal",
        "--db",
        &db,
        "--trait",
        "speed",
    ]);
    assert!(o.status.success());
    let table = text(&o.stdout);
    assert!(table.contains("not estimable: no two of the"), "{table}");
    assert!(!table.contains("NaN") && !table.contains("inf"), "{table}");
    let o = analysis(&[
        "heritability",
        "--method",
        "midparent",
        "--db",
        &db,
        "--trait",
        "speed",
    ]);
    assert!(o.status.success());
    assert!(
        text(&o.stdout).contains("undefined: 0 complete pairs"),
        "{}",
        text(&o.stdout)
    );
}

#[tokio::test]
async fn a_trait_without_variance_is_not_estimable() {
    let dir = temp_dir();
    let db = database(&dir, "flat.sqlite", 4).await;
    testing::execute(
        std::path::Path::new(&db),
        "UPDATE individuals SET size = 7 WHERE size IS NOT NULL",
    )
    .await
    .unwrap();
    let out = json(&analysis(&[
        "heritability",
        "--method",
        "animal",
        "--db",
        &db,
        "--trait",
        "size",
        "--json",
    ]));
    let rows = out["rows"].as_array().unwrap();
    assert_eq!(rows.len(), 3);
    for r in rows {
        assert_eq!(r["fit"]["outcome"]["reason"], "no_variance", "{r:#}");
        assert_eq!(
            r["note"],
            "not estimable: no variance: every record has the same value"
        );
    }
}

#[tokio::test]
async fn unknown_traits_and_broken_pedigrees_are_errors_naming_the_problem() {
    let dir = temp_dir();
    let db = database(&dir, "run.sqlite", 4).await;
    let o = analysis(&[
        "heritability",
        "--method",
        "animal",
        "--db",
        &db,
        "--trait",
        "wingspan",
    ]);
    assert!(!o.status.success());
    let err = text(&o.stderr);
    assert!(
        err.contains("unknown trait \"wingspan\"; the known traits are: fitness"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");

    // A robot of run 0 whose first parent is a robot of run 1.
    let path = std::path::Path::new(&db);
    let rows = testing::query(
        path,
        "SELECT (SELECT id FROM individuals WHERE experiment_id = 1 AND generation = 2 ORDER BY id LIMIT 1), \
                (SELECT id FROM individuals WHERE experiment_id = 2 AND generation = 1 ORDER BY id LIMIT 1)",
    )
    .await
    .unwrap();
    let (child, stranger) = (rows[0][0].as_i64().unwrap(), rows[0][1].as_i64().unwrap());
    let broken = path_in(&dir, "broken.sqlite");
    std::fs::copy(path, &broken).unwrap();
    testing::execute(
        &broken,
        &format!("UPDATE individuals SET parent1_id = {stranger} WHERE id = {child}"),
    )
    .await
    .unwrap();
    let o = analysis(&[
        "heritability",
        "--method",
        "animal",
        "--db",
        broken.to_str().unwrap(),
        "--trait",
        "size",
    ]);
    assert!(!o.status.success());
    let err = text(&o.stderr);
    assert!(
        err.contains("the pedigree of")
            && err.contains(&format!(
                "animal {child} has parent {stranger}, which is not in the pedigree"
            )),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");

    // A cycle: a first-generation robot made the child of its own grandchild.
    let rows = testing::query(
        path,
        "SELECT c.id, p.id, p.parent1_id FROM individuals c JOIN individuals p ON p.id = c.parent1_id \
         WHERE c.experiment_id = 1 AND c.generation = 2 ORDER BY c.id LIMIT 1",
    )
    .await
    .unwrap();
    let (grandchild, grandparent) = (rows[0][0].as_i64().unwrap(), rows[0][2].as_i64().unwrap());
    let cyclic = path_in(&dir, "cyclic.sqlite");
    std::fs::copy(path, &cyclic).unwrap();
    testing::execute(
        &cyclic,
        &format!("UPDATE individuals SET parent1_id = {grandchild} WHERE id = {grandparent}"),
    )
    .await
    .unwrap();
    let o = analysis(&[
        "heritability",
        "--method",
        "animal",
        "--db",
        cyclic.to_str().unwrap(),
        "--trait",
        "size",
    ]);
    let err = text(&o.stderr);
    assert!(!o.status.success(), "{}", text(&o.stdout));
    assert!(
        err.contains("cycle") && err.contains("is its own ancestor"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
}
