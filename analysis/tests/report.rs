//! The report writes every table and figure, links each from index.html and report.md, is deterministic,
//! and shows undefined values as undefined (never NaN).

mod common;

use analysis::db;
use analysis::report::{ReportOptions, write_report};
use analysis::stats::bootstrap::BootstrapConfig;
use analysis::stats::heritability::Heritability;
use analysis::study::first_generation::heritability_rows;
use analysis::{Trait, report::default_traits};
use common::synthetic::{self, Spec, SyntheticRun};
use common::{path_in, temp_dir};
use std::path::Path;

/// Two traits keep the unoptimised test build quick; the full trait list is checked without drawing.
fn options() -> ReportOptions {
    ReportOptions {
        traits: Some(vec![Trait::SIZE, Trait::SPEED]),
        bootstrap: BootstrapConfig {
            replicates: 200,
            ..BootstrapConfig::default()
        },
        ..ReportOptions::default()
    }
}

fn small(spec: Spec, runs: u32) -> Spec {
    Spec {
        runs,
        population: 10,
        generations: 4,
        ..spec
    }
}

async fn two_encodings(dir: &tempfile::TempDir) -> (std::path::PathBuf, std::path::PathBuf) {
    let a = path_in(dir, "tree.sqlite");
    let b = path_in(dir, "lsystem.sqlite");
    synthetic::write_database(&a, &[small(Spec::tree(2), 2)]).await;
    synthetic::write_database(&b, &[small(Spec::lsystem(2), 2)]).await;
    (a, b)
}

fn read(p: &Path) -> String {
    std::fs::read_to_string(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

#[tokio::test]
async fn the_report_shows_every_table_and_figure() {
    let dir = temp_dir();
    let (a, b) = two_encodings(&dir).await;
    let dataset = db::load_all(&[&a, &b]).await.unwrap();
    let out = path_in(&dir, "report");
    let summary = write_report(&dataset, &out, &options()).unwrap();
    let html = read(&summary.index);
    let md = read(&summary.markdown);
    // The headline panels, 2 traits x 2 encodings scatter plots, 2 series, generation 0, diversity, breeder.
    assert_eq!(summary.figures.len(), 1 + 2 * 2 + 2 + 3);
    for f in &summary.figures {
        let png = std::fs::read(&f.png).unwrap();
        assert!(
            png.starts_with(b"\x89PNG") && png.len() > 5_000,
            "{}",
            f.png.display()
        );
        let svg = read(&f.svg);
        assert!(
            svg.starts_with("<svg") && !svg.contains("NaN"),
            "{}",
            f.svg.display()
        );
        let rel = f
            .png
            .strip_prefix(&out)
            .unwrap()
            .to_string_lossy()
            .to_string();
        assert!(
            html.contains(&format!("src=\"{rel}\"")),
            "{rel} not in index.html"
        );
        assert!(md.contains(&format!("]({rel})")), "{rel} not in report.md");
    }
    for t in &summary.tables {
        let rel = t.strip_prefix(&out).unwrap().to_string_lossy().to_string();
        assert!(
            html.contains(&rel) && md.contains(&rel),
            "{rel} is not linked"
        );
        let text = read(t);
        assert!(
            !text.contains("NaN") && !text.to_lowercase().contains("inf,"),
            "{rel}"
        );
    }
    for name in [
        "runs",
        "first_generation",
        "series_speed",
        "overall_diversity",
        "breeders_equation",
    ] {
        assert!(
            out.join(format!("tables/{name}.csv")).is_file(),
            "{name}.csv"
        );
        assert!(out.join(format!("tables/{name}.md")).is_file(), "{name}.md");
    }
    let first = read(&out.join("tables/first_generation.csv"));
    assert!(
        first.starts_with("encoding,trait,runs,n,failed,missing,h2,se,ci_low,ci_high,r2,note\n")
    );
    // Every trait asked for, for each of the two encodings.
    assert_eq!(first.lines().count(), 1 + 2 * 2);
    assert!(!html.contains("NaN") && !md.contains("NaN"));

    // Realised h²: each of the two runs and the pool, per encoding, each estimated from 3 generations.
    let realised = read(&out.join("tables/realised_heritability.csv"));
    let lines: Vec<&str> = realised.lines().collect();
    assert!(
        lines[0]
            .starts_with("encoding,scope,generations,cumulative_S,cumulative_R,h2_realised,se,"),
        "{}",
        lines[0]
    );
    assert_eq!(lines.len(), 1 + 2 * 3, "{realised}");
    assert!(
        lines.iter().any(|l| l.contains("pooled (2 runs),6,")),
        "{realised}"
    );
    assert!(html.contains("Realised heritability") && md.contains("Realised heritability"));
    // The animal model under both relationship matrices; these synthetic robots have no genotypes to breed
    // again, so every mosaic row says its shares were taken as half each.
    let animal = read(&out.join("tables/animal_model.csv"));
    for inheritance in ["mendelian", "mosaic"] {
        let rows: Vec<&str> = animal
            .lines()
            .filter(|l| l.contains(&format!(",{inheritance},")))
            .collect();
        assert!(!rows.is_empty(), "{animal}");
        assert!(
            rows.iter()
                .all(|l| l.contains("shares unknown") == (inheritance == "mosaic")),
            "{animal}"
        );
    }
    assert!(html.contains("Animal model") && md.contains("Animal model"));
    // The paper's estimator on the log scale, and the influence diagnostic on both scales.
    let log = read(&out.join("tables/first_generation_log.csv"));
    assert_eq!(log.lines().count(), first.lines().count(), "{log}");
    for name in ["influence", "influence_log"] {
        let t = read(&out.join(format!("tables/{name}.csv")));
        assert!(
            t.starts_with("encoding,trait,n,h2,left_out,h2_without,shift,note\n"),
            "{t}"
        );
        assert_eq!(t.lines().count(), 1 + 2 * 2, "{t}");
    }
    // Genetic correlations: a matrix per encoding and generations, and the long table of every pair.
    for e in ["tree", "lsystem"] {
        for g in ["first", "all"] {
            let m = read(&out.join(format!("tables/genetic_correlations_{e}_{g}.md")));
            assert!(m.contains("| trait | size | speed |"), "{m}");
        }
    }
    let pairs = read(&out.join("tables/genetic_correlations.csv"));
    assert_eq!(pairs.lines().count(), 1 + 2 * 2, "{pairs}");
    assert!(html.contains("Genetic correlations"));
}

#[tokio::test]
async fn the_report_opens_with_the_answer_and_ends_with_its_bookkeeping() {
    let dir = temp_dir();
    let (a, b) = two_encodings(&dir).await;
    let dataset = db::load_all(&[&a, &b]).await.unwrap();
    let out = path_in(&dir, "report");
    let summary = write_report(&dataset, &out, &options()).unwrap();
    let html = read(&summary.index);
    let md = read(&summary.markdown);
    // In both files the summary comes first and the bookkeeping last, sections in the same order.
    let order = [
        "Summary",
        "Over the generations",
        "Heritability in the first generation",
        "Animal model",
        "Evolution of each trait",
        "Breeder's equation",
        "Appendix: runs",
        "Appendix: code, engines and configs",
    ];
    for (text, name) in [(&html, "index.html"), (&md, "report.md")] {
        let at: Vec<usize> = order
            .iter()
            .map(|t| {
                let heading = if name == "report.md" {
                    format!("## {t}\n")
                } else {
                    format!("<h2>{t}</h2>")
                };
                text.find(&heading)
                    .unwrap_or_else(|| panic!("{name} has no section {t:?}"))
            })
            .collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{name}: {at:?}");
    }
    assert_eq!(html.matches("<h1>").count(), 1);
    assert_eq!(
        html.matches("<section id=\"").count(),
        html.matches("<h2>").count(),
        "every section has an anchor"
    );
    // The summary: one row per trait and estimator, the encodings side by side, their difference as
    // the comparison table has it.
    let csv = read(&out.join("tables/summary.csv"));
    let lines: Vec<&str> = csv.lines().collect();
    assert_eq!(
        lines[0],
        "trait,estimator,lsystem_h2,lsystem_ci_low,lsystem_ci_high,tree_h2,tree_ci_low,tree_ci_high,\
         lsystem_minus_tree,lsystem_minus_tree_ci_low,lsystem_minus_tree_ci_high,lsystem_vs_tree_p,\
         lsystem_vs_tree_verdict"
    );
    let speed: Vec<&str> = lines
        .iter()
        .filter(|l| l.starts_with("speed,"))
        .copied()
        .collect();
    let estimators: Vec<&str> = speed.iter().map(|l| l.split(',').nth(1).unwrap()).collect();
    assert_eq!(estimators, ["midparent slope", "animal model", "realised"]);
    let comparison = read(&out.join("tables/encoding_comparison.csv"));
    let speed_comparison: Vec<&str> = comparison
        .lines()
        .find(|l| l.starts_with("speed,lsystem,tree,"))
        .unwrap()
        .split(',')
        .collect();
    let midparent: Vec<&str> = speed[0].split(',').collect();
    assert_eq!(
        midparent[8..11],
        speed_comparison[5..8],
        "{csv}\n{comparison}"
    );
    assert_eq!(midparent[2], speed_comparison[3]);
    let first = read(&out.join("tables/first_generation.csv"));
    let tree_speed = first
        .lines()
        .find(|l| l.starts_with("tree,speed,"))
        .unwrap()
        .split(',')
        .nth(6)
        .unwrap()
        .to_string();
    assert_eq!(midparent[5], tree_speed, "the summary's h² is the table's");
    // Shown with the digits the intervals support: no four-decimal h² in the summary's Markdown.
    let shown = read(&out.join("tables/summary.md"));
    assert!(
        shown.contains("| lsystem − tree | p | higher h² |"),
        "{shown}"
    );
    assert!(!shown.contains("e-"), "{shown}");
}

#[tokio::test]
async fn by_default_every_trait_is_reported_and_fitness_once_when_it_is_speed() {
    let dir = temp_dir();
    let (a, _) = two_encodings(&dir).await;
    let dataset = db::load_all(&[&a]).await.unwrap();
    let (traits, note) = default_traits(&dataset);
    assert_eq!(traits.len(), Trait::COUNT - 1);
    assert!(!traits.contains(&Trait::FITNESS) && traits.contains(&Trait::SPEED));
    assert!(note.unwrap().contains("selected on speed"));
}

#[tokio::test]
async fn the_report_is_deterministic() {
    let dir = temp_dir();
    let (a, b) = two_encodings(&dir).await;
    let dataset = db::load_all(&[&a, &b]).await.unwrap();
    let one = write_report(&dataset, &path_in(&dir, "one"), &options()).unwrap();
    let two = write_report(
        &dataset,
        &path_in(&dir, "two"),
        &ReportOptions {
            threads: 1,
            ..options()
        },
    )
    .unwrap();
    let files = |s: &analysis::report::ReportSummary| {
        let mut v: Vec<_> = s.tables.clone();
        v.extend(
            s.figures
                .iter()
                .flat_map(|f| [f.png.clone(), f.svg.clone()]),
        );
        v.push(s.index.clone());
        v.push(s.markdown.clone());
        v
    };
    for (x, y) in files(&one).iter().zip(files(&two)) {
        assert_eq!(
            std::fs::read(x).unwrap(),
            std::fs::read(&y).unwrap(),
            "{} differs",
            x.display()
        );
    }
    // Another bootstrap seed moves the intervals but not the estimates.
    let intervals = |seed| {
        let b = BootstrapConfig {
            seed,
            ..options().bootstrap
        };
        heritability_rows(&dataset, &[Trait::SIZE], 1, &b)
            .into_iter()
            .map(|r| match r.value {
                Heritability::Defined(e) => (e.h2(), e.ci.ok()),
                Heritability::Undefined(_) => panic!("undefined"),
            })
            .collect::<Vec<_>>()
    };
    let (a, b) = (intervals(1), intervals(2));
    assert!(
        a.iter().zip(&b).all(|(x, y)| x.0 == y.0 && x.1 != y.1),
        "{a:?} {b:?}"
    );
    assert_eq!(a, intervals(1));
}

#[tokio::test]
async fn zero_variance_is_undefined_with_a_reason_and_a_gap() {
    let dir = temp_dir();
    let path = path_in(&dir, "flat.sqlite");
    synthetic::write_database(&path, &[small(Spec::tree(2), 2)]).await;
    // Every robot of generation 0 gets the same size: the midparents of generation 1 do not vary.
    lineage::testing::execute(
        &path,
        "UPDATE individuals SET size = 5 WHERE generation = 0",
    )
    .await
    .unwrap();
    let dataset = db::load_all(&[&path]).await.unwrap();
    let out = path_in(&dir, "report");
    write_report(&dataset, &out, &options()).unwrap();
    let first = read(&out.join("tables/first_generation.csv"));
    let size = first.lines().find(|l| l.starts_with("tree,size,")).unwrap();
    let fields: Vec<&str> = size.split(',').collect();
    assert_eq!(&fields[6..11], &["", "", "", "", ""], "{size}");
    assert!(
        fields[11].starts_with("undefined: zero variance: all ")
            && fields[11].ends_with(" midparent values are 5"),
        "{size}"
    );
    let md = read(&out.join("tables/first_generation.md"));
    assert!(
        md.contains("| tree | size |") && md.contains("undefined: zero variance"),
        "{md}"
    );
    // The series has a gap at generation 0 for h^2 of size; the next generations are defined.
    let series = read(&out.join("tables/series_size.csv"));
    let header: Vec<&str> = series.lines().next().unwrap().split(',').collect();
    let h2 = header.iter().position(|h| *h == "h2").unwrap();
    let row = |g: &str| -> Vec<String> {
        let line = series
            .lines()
            .find(|l| l.starts_with(&format!("tree,{g},")))
            .unwrap();
        line.split(',').map(String::from).collect()
    };
    assert_eq!(row("0")[h2], "");
    assert!(row("1")[h2].parse::<f64>().is_ok());
    assert!(!read(&out.join("figures/scatter_tree_size.svg")).contains("NaN"));
}

#[tokio::test]
async fn a_run_still_being_written_is_analysed_up_to_its_last_complete_generation() {
    let dir = temp_dir();
    let path = path_in(&dir, "open.sqlite");
    let store = synthetic::create(&path).await;
    let spec = small(Spec::tree(1), 1);
    let mut r = SyntheticRun::start(&store, &spec, 0).await;
    for _ in 0..3 {
        r.insert_next_generation(&store).await;
        r.evaluate(&store).await;
    }
    // Generation 3 is written but not evaluated; the store stays open, as the master's would.
    r.insert_next_generation(&store).await;
    let dataset = db::load_all(&[&path]).await.unwrap();
    assert_eq!(dataset.runs[0].generations.len(), 4);
    assert_eq!(dataset.runs[0].complete_generations(), 3);
    let out = path_in(&dir, "report");
    let summary = write_report(&dataset, &out, &options()).unwrap();
    assert!(
        summary
            .notes
            .iter()
            .any(|n| n.contains("generation 3 is not completely evaluated")),
        "{:?}",
        summary.notes
    );
    let series = read(&out.join("tables/series_speed.csv"));
    assert_eq!(series.lines().count(), 1 + 3, "{series}");
    store.close().await.unwrap();
}

#[tokio::test]
async fn a_single_generation_renders_with_undefined_heritability() {
    let dir = temp_dir();
    let path = path_in(&dir, "one.sqlite");
    let spec = Spec {
        generations: 1,
        ..small(Spec::tree(1), 1)
    };
    synthetic::write_database(&path, &[spec]).await;
    let dataset = db::load_all(&[&path]).await.unwrap();
    let out = path_in(&dir, "report");
    write_report(&dataset, &out, &options()).unwrap();
    let first = read(&out.join("tables/first_generation.csv"));
    assert!(
        first.contains("undefined: 0 complete pairs, at least 3 needed"),
        "{first}"
    );
}

#[tokio::test]
async fn a_database_without_runs_has_no_data() {
    let dir = temp_dir();
    let path = path_in(&dir, "empty.sqlite");
    synthetic::create(&path).await.close().await.unwrap();
    let dataset = db::load_all(&[&path]).await.unwrap();
    let e = write_report(&dataset, &path_in(&dir, "report"), &options()).unwrap_err();
    assert!(
        e.to_string()
            .contains("no data: the databases hold no experiment runs"),
        "{e}"
    );
}

#[tokio::test]
async fn the_provenance_table_names_each_runs_code_engine_and_config_and_a_mix_of_engines_is_pointed_out()
 {
    let dir = temp_dir();
    let (a, b) = two_encodings(&dir).await;
    let mut dataset = db::load_all(&[&a, &b]).await.unwrap();
    assert!(
        dataset
            .runs
            .iter()
            .all(|r| r.engine.as_deref() == Some("synthetic"))
    );
    let out = path_in(&dir, "same");
    let summary = write_report(&dataset, &out, &options()).unwrap();
    let engines = read(&out.join("tables/engines.csv"));
    assert_eq!(
        engines.lines().next(),
        Some("database,experiment,run,code,engine,config"),
        "{engines}"
    );
    assert_eq!(engines.lines().count(), 1 + dataset.runs.len());
    let code = lineage::code_version();
    for (line, run) in engines.lines().skip(1).zip(&dataset.runs) {
        let fields: Vec<&str> = line.split(',').collect();
        assert_eq!(fields[3..5], [code.as_str(), "synthetic"], "{line}");
        // The config file the row names holds the run's stored config.
        assert_eq!(read(&out.join(fields[5])), run.config, "{line}");
    }
    assert!(code.contains(lineage::COMMIT), "{code}");
    assert!(!read(&summary.markdown).contains("simulation engines"));

    dataset.runs[0].engine = Some("sim 0.1.0 0123456789abcdef other".into());
    let out = path_in(&dir, "mixed");
    let summary = write_report(&dataset, &out, &options()).unwrap();
    let md = read(&summary.markdown);
    assert!(
        md.contains(
            "The runs come from 2 simulation engines (sim 0.1.0 0123456789abcdef other, synthetic"
        ),
        "{md}"
    );
}
