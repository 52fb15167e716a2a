//! Finding (and if need be building) a workspace binary of the same profile as the running test.
//!
//! Cargo gives `CARGO_BIN_EXE_<name>` only to the tests of the package that owns the binary, and a
//! dependency on a package builds its library, never its binaries. `cargo test --workspace` does build
//! `target/<profile>/worker`, because the worker package has integration tests of its own; a narrower run
//! (`cargo test -p heredity-tests`) may find it missing or older than the sources, and then this module
//! runs `cargo build` for it (cargo releases its build lock while tests run, so this does not deadlock).

use std::collections::HashMap;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::Mutex;
use std::time::SystemTime;

/// Binaries already checked by this test process.
static CHECKED: Mutex<Option<HashMap<String, PathBuf>>> = Mutex::new(None);

/// The path of binary `bin` of workspace package `package`, built for this test's profile if it is
/// missing or older than any source file of the workspace. `HEREDITY_<BIN>_BIN` (e.g.
/// `HEREDITY_WORKER_BIN`) points the tests at another build instead.
///
/// # Panics
/// If the binary cannot be found or built: a test cannot go on without it.
pub fn workspace_binary(package: &str, bin: &str) -> PathBuf {
    let var = format!("HEREDITY_{}_BIN", bin.to_uppercase().replace('-', "_"));
    if let Some(p) = std::env::var_os(&var) {
        return PathBuf::from(p);
    }
    let mut checked = CHECKED.lock().unwrap_or_else(|e| e.into_inner());
    let checked = checked.get_or_insert_with(HashMap::new);
    if let Some(p) = checked.get(bin) {
        return p.clone();
    }
    let profile_dir = profile_dir();
    let path = profile_dir.join(format!("{bin}{}", std::env::consts::EXE_SUFFIX));
    let built = modified(&path);
    let stale = built.is_none_or(|b| newest_source(&workspace_root()).is_some_and(|s| s > b));
    if stale {
        build(package, bin, &profile_dir);
    }
    assert!(
        path.exists(),
        "{} is missing after cargo build",
        path.display()
    );
    checked.insert(bin.to_string(), path.clone());
    path
}

/// The workspace root (this crate sits one level below it).
pub fn workspace_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ sits in the workspace")
        .to_path_buf()
}

/// `target/<profile>`: test executables run from `target/<profile>/deps`.
fn profile_dir() -> PathBuf {
    let exe = std::env::current_exe().expect("path of the test executable");
    exe.parent()
        .and_then(Path::parent)
        .expect("the test executable lives in target/<profile>/deps")
        .to_path_buf()
}

fn build(package: &str, bin: &str, profile_dir: &Path) {
    let cargo = std::env::var_os("CARGO").unwrap_or_else(|| "cargo".into());
    let target_dir = profile_dir.parent().expect("target/<profile> has a parent");
    let mut cmd = Command::new(cargo);
    cmd.args([
        "build",
        "--quiet",
        "-p",
        package,
        "--bin",
        bin,
        "--target-dir",
    ])
    .arg(target_dir)
    .current_dir(workspace_root());
    match profile_dir.file_name().and_then(|n| n.to_str()) {
        Some("debug") => {}
        Some("release") => {
            cmd.arg("--release");
        }
        Some(other) => {
            cmd.args(["--profile", other]);
        }
        None => panic!("unexpected target layout {}", profile_dir.display()),
    }
    let out = cmd.output().expect("run cargo build");
    assert!(
        out.status.success(),
        "cargo build -p {package} --bin {bin} failed:\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

fn modified(path: &Path) -> Option<SystemTime> {
    std::fs::metadata(path).and_then(|m| m.modified()).ok()
}

/// Newest modification time of the files cargo builds from: sources, manifests, protos, the lock file.
fn newest_source(root: &Path) -> Option<SystemTime> {
    let mut newest = modified(&root.join("Cargo.lock"));
    let mut dirs = vec![root.to_path_buf()];
    while let Some(dir) = dirs.pop() {
        let Ok(entries) = std::fs::read_dir(&dir) else {
            continue;
        };
        for entry in entries.flatten() {
            let path = entry.path();
            let name = entry.file_name();
            let name = name.to_string_lossy();
            if path.is_dir() {
                if !name.starts_with('.') && name != "target" {
                    dirs.push(path);
                }
            } else if matches!(
                path.extension().and_then(|e| e.to_str()),
                Some("rs" | "toml" | "proto" | "sql")
            ) {
                newest = newest.max(modified(&path));
            }
        }
    }
    newest
}
