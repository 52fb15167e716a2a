//! The ancestry picture: exactly the ancestors back the depth asked for, each once however many paths lead
//! to it, an edge for every parent-child link among them, each robot's picture nested in the SVG (or a box
//! saying why it cannot be drawn), and bad input refused by name with nothing written.

mod common;

use common::cli::analysis;

use analysis::Dataset;
use common::synthetic::{self, Spec};
use std::collections::{BTreeMap, BTreeSet};
use std::path::{Path, PathBuf};
use std::process::Output;

fn schema1(name: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(format!("tests/data/schema1/{name}.sqlite"))
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// Every individual of the dataset's runs by id: its parents.
fn parents_of(dataset: &Dataset) -> BTreeMap<i64, Vec<i64>> {
    dataset
        .runs
        .iter()
        .flat_map(|r| r.generations.iter().flatten())
        .map(|i| (i.id, i.parents.clone()))
        .collect()
}

/// The ancestors of `root` back `depth` links (root included), and the (parent, child) edges walked, by a
/// breadth-first walk over the stored parents.
fn expected(
    parents: &BTreeMap<i64, Vec<i64>>,
    root: i64,
    depth: u32,
) -> (BTreeSet<i64>, BTreeSet<(i64, i64)>) {
    let mut nodes = BTreeSet::from([root]);
    let mut edges = BTreeSet::new();
    let mut level = vec![root];
    for _ in 0..depth {
        let mut next = Vec::new();
        for c in level {
            for &p in &parents[&c] {
                edges.insert((p, c));
                if nodes.insert(p) {
                    next.push(p);
                }
            }
        }
        level = next;
    }
    (nodes, edges)
}

/// The values of attribute `name` in the elements of `svg` that carry `class="<class>"`, in order.
fn attributes(svg: &str, class: &str, name: &str) -> Vec<String> {
    let marker = format!("class=\"{class}\"");
    svg.match_indices(&marker)
        .map(|(at, _)| {
            let tag_end = at + svg[at..].find('>').unwrap();
            let tag = &svg[at..tag_end];
            let key = format!("{name}=\"");
            let start = tag.find(&key).unwrap_or_else(|| panic!("{name} in {tag}")) + key.len();
            tag[start..start + tag[start..].find('"').unwrap()].to_string()
        })
        .collect()
}

fn ids(svg: &str) -> Vec<i64> {
    attributes(svg, "node", "data-id")
        .iter()
        .map(|s| s.parse().unwrap())
        .collect()
}

fn edges(svg: &str) -> BTreeSet<(i64, i64)> {
    let p = attributes(svg, "edge", "data-parent");
    let c = attributes(svg, "edge", "data-child");
    assert_eq!(p.len(), c.len());
    p.iter()
        .zip(&c)
        .map(|(p, c)| (p.parse().unwrap(), c.parse().unwrap()))
        .collect()
}

#[tokio::test]
async fn the_tree_holds_exactly_the_ancestors_each_once_with_their_edges_and_pictures() {
    let db = schema1("tree");
    let dataset = analysis::db::load_all(std::slice::from_ref(&db))
        .await
        .unwrap();
    let parents = parents_of(&dataset);
    let dir = tempfile::tempdir().unwrap();
    // Every individual of the last generation of both runs, at both depths.
    let roots: Vec<i64> = dataset
        .runs
        .iter()
        .flat_map(|r| r.generations.last().unwrap().iter().map(|i| i.id))
        .collect();
    assert_eq!(roots.len(), 12);
    let mut shared = 0;
    for &root in &roots {
        for depth in [1u32, 2] {
            let out = dir.path().join(format!("tree-{root}-{depth}.svg"));
            let o = analysis(&[
                "ancestry",
                "--db",
                db.to_str().unwrap(),
                "--id",
                &root.to_string(),
                "--depth",
                &depth.to_string(),
                "--out",
                out.to_str().unwrap(),
            ]);
            assert!(o.status.success(), "{}", stderr(&o));
            let svg = std::fs::read_to_string(&out).unwrap();
            let (want_nodes, want_edges) = expected(&parents, root, depth);
            let got = ids(&svg);
            let got_set: BTreeSet<i64> = got.iter().copied().collect();
            assert_eq!(got.len(), got_set.len(), "#{root}: a node drawn twice");
            assert_eq!(got_set, want_nodes, "#{root} depth {depth}");
            assert_eq!(edges(&svg), want_edges, "#{root} depth {depth}");
            if depth == 2 && want_nodes.len() < 7 {
                shared += 1;
            }
            // Each member's picture is nested whole: one <svg> of its own with the robot's faces in it.
            let pictures = attributes(&svg, "node", "data-picture");
            assert!(pictures.iter().all(|p| p == "yes"), "{pictures:?}");
            assert_eq!(svg.matches("<svg").count(), 1 + want_nodes.len());
            for part in svg.split("<svg").skip(2) {
                let inner = &part[..part.find("</svg>").unwrap()];
                assert!(
                    inner.matches("<polygon").count() >= 6,
                    "a picture without faces"
                );
            }
            // Self-contained: nothing to fetch (the only URL is the SVG namespace).
            assert!(!svg.contains("href"), "an external reference");
            assert_eq!(
                svg.matches("http://").count(),
                svg.matches("xmlns=\"http://www.w3.org/2000/svg\"").count()
            );
            for id in &want_nodes {
                assert!(
                    svg.contains(&format!("#{id} · generation")),
                    "label of #{id}"
                );
            }
            assert_eq!(
                svg.trim_end().matches("</svg>").count(),
                1 + want_nodes.len()
            );
            assert!(svg.trim_end().ends_with("</svg>"));
        }
    }
    // Inbreeding is common in these runs: some ancestries reach an ancestor by two paths.
    assert!(
        shared > 0,
        "no ancestry with a shared ancestor: the test shows nothing"
    );

    // PNG is the same picture in pixels.
    let png = dir.path().join("tree.png");
    let o = analysis(&[
        "ancestry",
        "--db",
        db.to_str().unwrap(),
        "--id",
        &roots[0].to_string(),
        "--depth",
        "2",
        "--out",
        png.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    let bytes = std::fs::read(&png).unwrap();
    assert!(bytes.starts_with(b"\x89PNG\r\n\x1a\n"));
    let decoder = png::Decoder::new(std::io::Cursor::new(bytes));
    let reader = decoder.read_info().unwrap();
    let info = reader.info();
    assert!(
        info.width > 400 && info.height > 400,
        "{}x{}",
        info.width,
        info.height
    );
}

#[tokio::test]
async fn an_inbred_ancestry_is_drawn_once_per_ancestor_and_undecodable_members_as_boxes() {
    let dir = tempfile::tempdir().unwrap();
    let db = dir.path().join("synthetic.sqlite");
    // The synthetic genotypes are empty and its config is not a config: nobody can be drawn.
    synthetic::write_database(&db, &[Spec::tree(1)]).await;
    let dataset = analysis::db::load_all(std::slice::from_ref(&db))
        .await
        .unwrap();
    let parents = parents_of(&dataset);
    let run = &dataset.runs[0];
    let root = run.generations.last().unwrap()[0].id;
    let depth = 5;
    let (want_nodes, want_edges) = expected(&parents, root, depth);
    // A tree has one edge fewer than nodes; more edges mean ancestors reached along several paths.
    assert!(
        want_edges.len() > want_nodes.len() - 1,
        "no shared ancestor: the test shows nothing"
    );

    let database = analysis::db::Database::open(&db).await.unwrap();
    let tree = analysis::ancestry::load(&database, root, depth)
        .await
        .unwrap();
    database.close().await;
    let layout = analysis::ancestry::layout(&tree, None);
    let svg = analysis::ancestry::svg(&tree, &layout);
    let got = ids(&svg);
    assert_eq!(got.len(), want_nodes.len(), "each ancestor once");
    assert_eq!(got.iter().copied().collect::<BTreeSet<_>>(), want_nodes);
    assert_eq!(edges(&svg), want_edges);
    assert_eq!(
        layout.rows.len(),
        depth as usize + 1,
        "one row per generation"
    );
    // Rows from the oldest generation at the top down to the root at the bottom.
    let tops: Vec<f64> = layout.rows.iter().map(|r| r.1).collect();
    assert!(tops.windows(2).all(|w| w[0] < w[1]));
    assert_eq!(
        layout.rows.last().unwrap().0,
        run.generations.len() as u32 - 1
    );
    for (p, c) in &want_edges {
        assert!(
            layout.boxes[p][1] < layout.boxes[c][1],
            "#{p} above its child #{c}"
        );
    }
    // Boxes never overlap.
    let side = f64::from(layout.cell);
    let boxes: Vec<[f64; 2]> = layout.boxes.values().copied().collect();
    for (i, a) in boxes.iter().enumerate() {
        for b in &boxes[i + 1..] {
            assert!(
                (a[0] - b[0]).abs() >= side || (a[1] - b[1]).abs() >= side,
                "{a:?} and {b:?} overlap"
            );
        }
    }
    let pictures = attributes(&svg, "node", "data-picture");
    assert!(pictures.iter().all(|p| p == "no"), "{pictures:?}");
    assert_eq!(
        svg.matches("class=\"placeholder\"").count(),
        want_nodes.len()
    );
    assert_eq!(svg.matches("<svg").count(), 1);
    assert!(svg.contains("cannot draw:"), "a placeholder says why");
    assert!(svg.contains("config does not parse"), "the reason is given");
    // The oldest row has older ancestors beyond the depth: marked.
    assert!(svg.contains("class=\"more\""));
    // The PNG form draws too.
    let png = analysis::ancestry::png(&tree, &layout).unwrap();
    assert!(png.starts_with(b"\x89PNG"));

    // A member of generation 0 has no ancestors: itself alone, said so.
    let first = run.generations[0][0].id;
    let database = analysis::db::Database::open(&db).await.unwrap();
    let alone = analysis::ancestry::load(&database, first, 3).await.unwrap();
    database.close().await;
    assert_eq!(alone.nodes.keys().copied().collect::<Vec<_>>(), [first]);
    assert!(alone.edges.is_empty());
    let svg = analysis::ancestry::svg(&alone, &analysis::ancestry::layout(&alone, None));
    assert_eq!(ids(&svg), [first]);
    assert!(svg.contains("no ancestors"), "{}", alone.title());
}

fn names(dir: &Path) -> Vec<String> {
    let mut v: Vec<String> = std::fs::read_dir(dir)
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .collect();
    v.sort();
    v
}

#[test]
fn bad_input_is_named_and_nothing_is_written() {
    let db = schema1("tree");
    let before = std::fs::read(&db).unwrap();
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("tree.svg");
    let run = |id: &str, depth: &str, out: &Path| {
        analysis(&[
            "ancestry",
            "--db",
            db.to_str().unwrap(),
            "--id",
            id,
            "--depth",
            depth,
            "--out",
            out.to_str().unwrap(),
        ])
    };
    let cases: [(&str, &str, PathBuf, &str); 6] = [
        ("999999", "2", out.clone(), "no individual with id 999999"),
        ("15", "0", out.clone(), "at least 1"),
        ("15", "9", out.clone(), "at most 8"),
        ("15", "4000000000", out.clone(), "at most 8"),
        (
            "15",
            "2",
            dir.path().join("no/such/dir/tree.svg"),
            "cannot write",
        ),
        ("15", "2", dir.path().join("tree.gif"), ".svg or .png"),
    ];
    for (id, depth, out, says) in cases {
        let o = run(id, depth, &out);
        assert!(!o.status.success(), "{id} {depth} {}", out.display());
        assert_ne!(o.status.code(), Some(101), "a panic: {}", stderr(&o));
        assert!(stderr(&o).contains(says), "{says:?} not in {}", stderr(&o));
    }
    let missing = dir.path().join("missing.sqlite");
    let o = analysis(&[
        "ancestry",
        "--db",
        missing.to_str().unwrap(),
        "--id",
        "1",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(!o.status.success());
    assert!(stderr(&o).contains("missing.sqlite"), "{}", stderr(&o));
    assert!(names(dir.path()).is_empty(), "nothing half-written");
    assert_eq!(std::fs::read(&db).unwrap(), before);
}
