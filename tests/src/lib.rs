//! Helpers for the end-to-end tests in `tests/`: the workspace's binaries, and worker processes started on
//! loopback and stopped when dropped.

pub mod binaries;
pub mod worker_process;

pub use binaries::workspace_binary;
pub use worker_process::WorkerProcess;

/// Writes a secret file (a token, a private key) readable by its owner only, as the worker and the master
/// require of one (`worker::secret`).
///
/// # Panics
/// If the file cannot be written.
pub fn write_secret(path: &std::path::Path, contents: impl AsRef<[u8]>) {
    use std::io::Write;
    let mut options = std::fs::OpenOptions::new();
    options.write(true).create(true).truncate(true);
    #[cfg(unix)]
    std::os::unix::fs::OpenOptionsExt::mode(&mut options, 0o600);
    let mut file = options
        .open(path)
        .unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
    file.write_all(contents.as_ref())
        .unwrap_or_else(|e| panic!("cannot write {}: {e}", path.display()));
    // An existing file keeps its mode through `open`: set it.
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        std::fs::set_permissions(path, std::fs::Permissions::from_mode(0o600))
            .unwrap_or_else(|e| panic!("cannot chmod {}: {e}", path.display()));
    }
}
