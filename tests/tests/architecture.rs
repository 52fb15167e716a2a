//! The layering ARCHITECTURE.md promises, checked on the source tree: `robot` and `sim` know nothing of gRPC,
//! SQL or async IO; the wire and the database do not compile the engine, nor the master the plotting code; only `lineage` speaks SQL; domain-proto conversion lives in `proto/src/convert`; encoding
//! names are spelled only by the encodings themselves.

use std::path::{Path, PathBuf};

fn root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("..")
}

/// The `[dependencies]` names of a crate's manifest.
fn dependencies(krate: &str) -> Vec<String> {
    let text = std::fs::read_to_string(root().join(krate).join("Cargo.toml")).unwrap();
    let manifest: toml::Table = text.parse().unwrap();
    manifest
        .get("dependencies")
        .and_then(|d| d.as_table())
        .map(|d| d.keys().cloned().collect())
        .unwrap_or_default()
}

/// Every `.rs` file under `dir`.
fn sources(dir: &Path) -> Vec<PathBuf> {
    let mut out = Vec::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for entry in std::fs::read_dir(&d).unwrap() {
            let p = entry.unwrap().path();
            if p.is_dir() {
                stack.push(p);
            } else if p.extension().is_some_and(|e| e == "rs") {
                out.push(p);
            }
        }
    }
    out
}

/// The workspace's crates (the vendored rapier is not ours).
const CRATES: [&str; 11] = [
    "robot",
    "evaluation",
    "sim",
    "proto",
    "lineage",
    "worker",
    "master",
    "analysis",
    "tests",
    "metrics",
    "bench-rows",
];

/// A source file without its unit-test module (`#[cfg(test)] mod ...`, which may spell anything and by
/// convention ends the file); other `#[cfg(test)]` items are kept.
fn production_code(p: &Path) -> String {
    let text = std::fs::read_to_string(p).unwrap();
    // A test module other modules' tests share is `pub(crate)`.
    let start = ["#[cfg(test)]\nmod ", "#[cfg(test)]\npub(crate) mod "]
        .iter()
        .filter_map(|m| text.find(m))
        .min();
    match start {
        Some(k) => text[..k].to_string(),
        None => text,
    }
}

#[test]
fn robot_and_sim_know_nothing_of_grpc_sql_or_async_io() {
    let forbidden = [
        "tonic",
        "prost",
        "sqlx",
        "tokio",
        "heredity-proto",
        "lineage",
    ];
    for krate in ["robot", "evaluation", "sim"] {
        let deps = dependencies(krate);
        for f in forbidden {
            assert!(!deps.iter().any(|d| d == f), "{krate} depends on {f}");
        }
    }
}

/// Every package in `package`'s normal dependency tree, as `cargo tree` resolves it.
fn dependency_tree(package: &str) -> Vec<String> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let out = std::process::Command::new(cargo)
        .args([
            "tree",
            "--offline",
            "-e",
            "normal",
            "--prefix",
            "none",
            "-p",
            package,
        ])
        .current_dir(root())
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout)
        .lines()
        .filter_map(|l| l.split_whitespace().next().map(String::from))
        .collect()
}

#[test]
fn the_wire_and_the_database_do_not_compile_the_engine() {
    for package in ["lineage", "heredity-proto", "evaluation"] {
        let tree = dependency_tree(package);
        assert!(tree.iter().any(|p| p == "serde"), "{package}: {tree:?}");
        for engine in ["sim", "rapier3d", "parry3d", "nalgebra"] {
            assert!(
                !tree.iter().any(|p| p == engine),
                "{package} depends on {engine}"
            );
        }
    }
}

#[test]
fn the_master_does_not_carry_the_plotting_code() {
    let tree = dependency_tree("master");
    for heavy in ["analysis", "plotters", "gif", "png"] {
        assert!(
            !tree.iter().any(|p| p == heavy),
            "master depends on {heavy}"
        );
    }
}

#[test]
fn only_the_lineage_crate_speaks_sql() {
    for krate in CRATES {
        if krate != "lineage" {
            assert!(
                !dependencies(krate).iter().any(|d| d == "sqlx"),
                "{krate} depends on sqlx"
            );
            for file in sources(&root().join(krate)) {
                let text = std::fs::read_to_string(&file).unwrap();
                assert!(
                    !text.contains(concat!("sqlx", "::")),
                    "{} uses sqlx",
                    file.display()
                );
            }
        }
    }
}

#[test]
fn domain_proto_conversion_lives_in_one_module() {
    for krate in CRATES {
        for file in sources(&root().join(krate).join("src")) {
            if file.starts_with(root().join("proto/src/convert"))
                || file.ends_with("proto/src/convert.rs")
            {
                continue;
            }
            let text = production_code(&file);
            for marker in ["_to_proto(", "_from_proto("] {
                assert!(
                    !text
                        .lines()
                        .any(|l| l.trim_start().starts_with("pub fn") && l.contains(marker)),
                    "{} defines a proto conversion",
                    file.display()
                );
            }
        }
    }
}

#[test]
fn encoding_names_are_spelled_only_by_the_encodings() {
    let names = robot::EncodingKind::ALL.map(|k| format!("\"{}\"", k.name()));
    for krate in CRATES {
        for file in sources(&root().join(krate).join("src")) {
            if file.starts_with(root().join("robot/src/encoding")) {
                continue;
            }
            let text = production_code(&file);
            for name in &names {
                assert!(
                    !text.contains(name.as_str()),
                    "{} spells the encoding name {name}",
                    file.display()
                );
            }
        }
    }
}
