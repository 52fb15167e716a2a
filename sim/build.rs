//! Computes the engine identity (`sim::ENGINE`): a hash of every source that decides what a simulation
//! returns, so that workers built from different code can never serve one experiment unnoticed.
//!
//! No tool can tell which code edits change results, so every edit of a token counts; comments, docs and
//! whitespace do not (`build/code_only.rs`), so a doc fix does not make a user's database refuse to resume.

use std::path::{Path, PathBuf};
use std::process::Command;

#[path = "build/code_only.rs"]
mod code_only;

/// FNV-1a, 64 bits: stable across Rust versions and platforms, unlike `DefaultHasher`.
struct Fnv(u64);

impl Fnv {
    fn write(&mut self, bytes: &[u8]) {
        for &b in bytes {
            self.0 = (self.0 ^ u64::from(b)).wrapping_mul(0x0100_0000_01b3);
        }
    }
}

/// Every `.rs` file under `dir`, sorted, so the hash does not depend on the file system's order.
fn sources(dir: &Path, out: &mut Vec<PathBuf>) {
    let Ok(entries) = std::fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let p = e.path();
        if p.is_dir() {
            sources(&p, out);
        } else if p.extension().is_some_and(|x| x == "rs") {
            out.push(p);
        }
    }
}

fn main() {
    let here = PathBuf::from(std::env::var("CARGO_MANIFEST_DIR").expect("cargo sets it"));
    let root = here
        .parent()
        .expect("sim sits in the workspace")
        .to_path_buf();
    // What decodes a genotype, the settings' defaults and the traits' definitions, what simulates the
    // phenotype, the patched engine, and the exact versions of every other dependency (parry, nalgebra)
    // through the lock file.
    let trees = [
        "robot/src",
        "evaluation/src",
        "sim/src",
        "vendor/rapier3d/src",
    ];
    let mut files = Vec::new();
    for t in trees {
        let dir = root.join(t);
        println!("cargo:rerun-if-changed={}", dir.display());
        sources(&dir, &mut files);
    }
    // The exporters write models of a robot for other simulators; no evaluation runs them, so editing
    // them leaves every result, and the identity, as it was.
    let export = root.join("sim/src/export");
    files.retain(|f| !f.starts_with(&export));
    // The config reader decides which settings an experiment has; they are stored with it and sent with
    // every evaluation, so what a worker returns for given settings does not depend on it.
    let config = root.join("sim/src/config.rs");
    files.retain(|f| *f != config);
    let lock = root.join("Cargo.lock");
    println!("cargo:rerun-if-changed={}", lock.display());
    files.push(lock);
    files.sort();

    println!("cargo:rerun-if-changed={}", here.join("build").display());

    let mut h = Fnv(0xcbf2_9ce4_8422_2325);
    for f in &files {
        // The path relative to the workspace, so the same checkout anywhere gives the same identity.
        let rel = f.strip_prefix(&root).unwrap_or(f);
        h.write(rel.to_string_lossy().as_bytes());
        let bytes = std::fs::read(f).unwrap_or_default();
        match (
            f.extension().is_some_and(|x| x == "rs"),
            String::from_utf8(bytes),
        ) {
            (true, Ok(text)) => h.write(code_only::code_only(&text).as_bytes()),
            (_, Ok(text)) => h.write(text.as_bytes()),
            (_, Err(e)) => h.write(e.as_bytes()),
        }
    }
    // The compiler may compile the same source to other arithmetic.
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let version = Command::new(rustc)
        .arg("-V")
        .output()
        .map(|o| String::from_utf8_lossy(&o.stdout).trim().to_string())
        .unwrap_or_default();
    h.write(version.as_bytes());
    // Without rapier's enhanced determinism, results are only equal on the same target with the same CPU
    // features (`-C target-cpu=native` may select other SIMD arithmetic).
    let cross_platform = std::env::var_os("CARGO_FEATURE_ENHANCED_DETERMINISM").is_some();
    let target = if cross_platform {
        "cross-platform".to_string()
    } else {
        let features = std::env::var("CARGO_CFG_TARGET_FEATURE").unwrap_or_default();
        h.write(features.as_bytes());
        std::env::var("TARGET").unwrap_or_default()
    };
    h.write(target.as_bytes());
    let engine = format!(
        "sim {} {:016x} {target}",
        std::env::var("CARGO_PKG_VERSION").unwrap_or_default(),
        h.0
    );
    println!("cargo:rustc-env=HEREDITY_ENGINE={engine}");
}
