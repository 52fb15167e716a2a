//! Reading a secret file (the shared token, a TLS private key) the way ssh reads a private key: a file of
//! this user's that its group or other users may read (or write, or run) is refused, with the `chmod`
//! that fixes it. The worker and the master read every such file through [`read_secret`].
//!
//! As in ssh, the group bits of a file that another user owns are that owner's decision, which this user
//! could not change anyway: a Kubernetes Secret volume with an `fsGroup` is `root:GROUP` and mode 0440
//! whatever its `defaultMode`, and is how a non-root container reads it. Bits for every other user are
//! refused whoever owns the file.

use std::io::Read;
use std::path::{Path, PathBuf};

/// A secret file that cannot be used, and why.
#[derive(Debug, thiserror::Error)]
pub enum SecretError {
    /// The file cannot be opened or read.
    #[error("cannot read {what} {}: {source}", path.display())]
    Read {
        /// What the file is for (`the token file`, `--tls-key`).
        what: String,
        /// The file.
        path: PathBuf,
        /// Why.
        source: std::io::Error,
    },
    /// Users other than its owner may read it.
    #[error(
        "{what} {} is readable by {who} (mode {mode:04o}){owner}: a secret must be readable by its owner \
         only; run chmod 600 {}",
        path.display(),
        path.display()
    )]
    Exposed {
        /// What the file is for.
        what: String,
        /// The file.
        path: PathBuf,
        /// Its permission bits.
        mode: u32,
        /// Who else may read it: "group or others", or "others".
        who: &'static str,
        /// Who owns it, when it is not this user (its owner is the one who can run the `chmod`).
        owner: String,
    },
}

/// The bytes of the secret file `path` (for `what`, named in errors), refused if users other than its
/// owner may read it. The mode is read from the opened file, so the bytes are those of the file checked.
pub fn read_secret(path: &Path, what: &str) -> Result<Vec<u8>, SecretError> {
    let read_error = |source| SecretError::Read {
        what: what.to_string(),
        path: path.to_path_buf(),
        source,
    };
    let mut file = std::fs::File::open(path).map_err(read_error)?;
    let metadata = file.metadata().map_err(read_error)?;
    check_mode(path, what, &metadata)?;
    let mut bytes = Vec::new();
    file.read_to_end(&mut bytes).map_err(read_error)?;
    Ok(bytes)
}

#[cfg(unix)]
fn check_mode(path: &Path, what: &str, metadata: &std::fs::Metadata) -> Result<(), SecretError> {
    use std::os::unix::fs::MetadataExt;
    let mode = metadata.mode() & 0o7777;
    let me = rustix::process::geteuid().as_raw();
    let mine = metadata.uid() == me;
    let (loose, who) = if mine {
        (mode & 0o077, "group or others")
    } else {
        (mode & 0o007, "others")
    };
    if loose == 0 {
        return Ok(());
    }
    Err(SecretError::Exposed {
        what: what.to_string(),
        path: path.to_path_buf(),
        mode,
        who,
        owner: if mine {
            String::new()
        } else {
            format!(", owned by uid {}, not this user", metadata.uid())
        },
    })
}

/// Other platforms have no Unix permission bits to check.
#[cfg(not(unix))]
fn check_mode(_: &Path, _: &str, _: &std::fs::Metadata) -> Result<(), SecretError> {
    Ok(())
}

#[cfg(all(test, unix))]
mod tests {
    use super::*;
    use std::os::unix::fs::PermissionsExt;

    fn with_mode(dir: &Path, mode: u32) -> PathBuf {
        let f = dir.join(format!("secret-{mode:o}"));
        std::fs::write(&f, "0123456789abcdef-secret\n").unwrap();
        std::fs::set_permissions(&f, std::fs::Permissions::from_mode(mode)).unwrap();
        f
    }

    #[test]
    fn a_file_only_its_owner_can_read_is_read() {
        let dir = tempfile::tempdir().unwrap();
        for mode in [0o600, 0o400, 0o700] {
            let f = with_mode(dir.path(), mode);
            assert_eq!(
                read_secret(&f, "the token file").unwrap(),
                b"0123456789abcdef-secret\n"
            );
        }
    }

    #[test]
    fn a_file_group_or_others_can_use_is_refused_with_the_chmod_that_fixes_it() {
        let dir = tempfile::tempdir().unwrap();
        for mode in [0o644, 0o640, 0o604, 0o660, 0o610, 0o601, 0o666] {
            let f = with_mode(dir.path(), mode);
            let e = read_secret(&f, "--tls-key").unwrap_err().to_string();
            let path = f.display().to_string();
            assert!(
                e.starts_with(&format!("--tls-key {path} is readable by group or others")),
                "{e}"
            );
            assert!(e.contains(&format!("(mode {mode:04o})")), "{e}");
            assert!(e.ends_with(&format!("run chmod 600 {path}")), "{e}");
            // The contents are never part of the message.
            assert!(!e.contains("abcdef"), "{e}");
        }
    }

    #[test]
    fn a_file_another_user_owns_may_be_shared_with_its_group_but_not_with_others() {
        // Only root can give a file away; elsewhere the rule for one's own files above is all there is.
        if rustix::process::geteuid().as_raw() != 0 {
            return;
        }
        let dir = tempfile::tempdir().unwrap();
        let nobody = 65534;
        // What a Kubernetes Secret volume with an fsGroup looks like: root:GROUP 0440, here nobody's.
        let shared = with_mode(dir.path(), 0o440);
        std::os::unix::fs::chown(&shared, Some(nobody), Some(nobody)).unwrap();
        assert!(read_secret(&shared, "the token file").is_ok());
        let open = with_mode(dir.path(), 0o644);
        std::os::unix::fs::chown(&open, Some(nobody), Some(nobody)).unwrap();
        let e = read_secret(&open, "the token file")
            .unwrap_err()
            .to_string();
        assert!(
            e.contains("is readable by others (mode 0644), owned by uid 65534, not this user"),
            "{e}"
        );
        assert!(
            e.ends_with(&format!("run chmod 600 {}", open.display())),
            "{e}"
        );
    }

    #[test]
    fn a_missing_file_is_named() {
        let dir = tempfile::tempdir().unwrap();
        let e = read_secret(&dir.path().join("nope"), "the token file")
            .unwrap_err()
            .to_string();
        assert!(e.starts_with("cannot read the token file "), "{e}");
        assert!(e.contains("nope"), "{e}");
    }
}
