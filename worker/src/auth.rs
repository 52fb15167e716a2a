//! The shared token: read from a file or the `HEREDITY_TOKEN` environment variable (never from the command
//! line, where `ps` shows it), sent by the master as `authorization: Bearer TOKEN` on every call, and checked
//! here in constant time. The master reads its token with the same function; a token file that users
//! other than its owner may read is refused (`crate::secret`).

use crate::env::TOKEN as TOKEN_ENV;
use crate::secret::{SecretError, read_secret};
use std::path::Path;
use std::sync::Arc;
use subtle::ConstantTimeEq;
use tonic::{Request, Status};

/// The fewest characters a token may have: a guessable token protects nothing.
pub const MIN_TOKEN_CHARS: usize = 16;
/// The most characters a token may have (it travels in a header).
pub const MAX_TOKEN_CHARS: usize = 4096;

/// A token that cannot be used, and why; never shows the token itself.
#[derive(Debug, thiserror::Error)]
pub enum TokenError {
    /// The token file cannot be read, or users other than its owner may read it.
    #[error(transparent)]
    File(#[from] SecretError),
    /// Both a file and the environment variable give a token.
    #[error("both --token-file and {TOKEN_ENV} give a token: use one")]
    Both,
    /// The token is not usable.
    #[error("the token from {origin} {why}")]
    Invalid {
        /// Where it came from (a file name or the variable).
        origin: String,
        /// What is wrong with it.
        why: String,
    },
}

/// A shared secret. Debug output hides it.
#[derive(Clone, PartialEq, Eq)]
pub struct Token(Arc<str>);

impl std::fmt::Debug for Token {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("Token(hidden)")
    }
}

impl Token {
    /// Checks a token's text (surrounding whitespace, such as a file's final newline, is dropped).
    pub fn new(text: &str, origin: &str) -> Result<Token, TokenError> {
        let t = text.trim();
        let invalid = |why: String| TokenError::Invalid {
            origin: origin.to_string(),
            why,
        };
        if t.chars().count() < MIN_TOKEN_CHARS {
            return Err(invalid(format!(
                "has {} characters, fewer than {MIN_TOKEN_CHARS} (make one with: head -c 32 /dev/urandom | base64)",
                t.chars().count()
            )));
        }
        if t.len() > MAX_TOKEN_CHARS {
            return Err(invalid(format!(
                "is longer than {MAX_TOKEN_CHARS} characters"
            )));
        }
        if !t.bytes().all(|b| b.is_ascii_graphic()) {
            return Err(invalid(
                "holds characters other than visible ASCII (letters, digits, punctuation; no spaces)".into(),
            ));
        }
        Ok(Token(t.into()))
    }

    /// The `authorization` header value that carries it.
    pub fn header_value(&self) -> String {
        format!("Bearer {}", self.0)
    }
}

/// The token from `file`, or else from `HEREDITY_TOKEN`; none if neither gives one.
pub fn load_token(file: Option<&Path>) -> Result<Option<Token>, TokenError> {
    let env = std::env::var(TOKEN_ENV).ok().filter(|v| !v.is_empty());
    match (file, env) {
        (Some(_), Some(_)) => Err(TokenError::Both),
        (Some(path), None) => {
            let bytes = read_secret(path, "the token file")?;
            // Not UTF-8 is not visible ASCII either: `Token::new` names the problem.
            let text = String::from_utf8_lossy(&bytes);
            Token::new(&text, &path.display().to_string()).map(Some)
        }
        (None, Some(v)) => Token::new(&v, TOKEN_ENV).map(Some),
        (None, None) => Ok(None),
    }
}

/// Lets a call through only if it carries the token (when there is one): a tonic interceptor in front of
/// the worker service. The health service stays open, for probes.
#[derive(Debug, Clone)]
pub struct RequireToken {
    expected: Option<Arc<[u8]>>,
}

impl RequireToken {
    /// Checks for `token`; with none, every call passes.
    pub fn new(token: Option<&Token>) -> RequireToken {
        RequireToken {
            expected: token.map(|t| t.header_value().into_bytes().into()),
        }
    }
}

impl tonic::service::Interceptor for RequireToken {
    fn call(&mut self, request: Request<()>) -> Result<Request<()>, Status> {
        let Some(expected) = &self.expected else {
            return Ok(request);
        };
        let reason = match request.metadata().get("authorization") {
            None => "no token",
            // Constant time in the value, so that timing does not tell how much of a guess was right.
            Some(v) if bool::from(v.as_bytes().ct_eq(expected)) => return Ok(request),
            Some(_) => "wrong token",
        };
        let peer = request
            .remote_addr()
            .map_or_else(|| "unknown".to_string(), |a| a.to_string());
        tracing::warn!(%peer, reason, "refused a call: UNAUTHENTICATED");
        Err(Status::unauthenticated(format!(
            "{reason}: this worker needs the shared token (authorization: Bearer ...)"
        )))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use tonic::service::Interceptor;

    fn call(check: &mut RequireToken, header: Option<&str>) -> Result<(), Status> {
        let mut r = Request::new(());
        if let Some(h) = header {
            r.metadata_mut().insert("authorization", h.parse().unwrap());
        }
        check.call(r).map(|_| ())
    }

    #[test]
    fn only_the_right_token_passes() {
        let t = Token::new("0123456789abcdef-secret\n", "test").unwrap();
        let mut check = RequireToken::new(Some(&t));
        assert!(call(&mut check, Some("Bearer 0123456789abcdef-secret")).is_ok());
        for bad in [
            None,
            Some("Bearer 0123456789abcdef-secreT"),
            Some("0123456789abcdef-secret"),
            Some("Bearer "),
        ] {
            let e = call(&mut check, bad).unwrap_err();
            assert_eq!(e.code(), tonic::Code::Unauthenticated, "{bad:?}");
            assert!(!e.message().contains("secret"), "{}", e.message());
        }
        assert!(call(&mut RequireToken::new(None), None).is_ok());
    }

    #[test]
    fn weak_or_odd_tokens_are_refused_without_showing_them() {
        for bad in ["short", "has a space in it ok?", "tab\tinside-0123456789"] {
            let e = Token::new(bad, "f").unwrap_err().to_string();
            assert!(!e.contains(bad), "{e}");
        }
        assert_eq!(
            format!("{:?}", Token::new("0123456789abcdefgh", "f").unwrap()),
            "Token(hidden)"
        );
    }

    /// Sets the mode of `f` (a no-op where files have no Unix modes).
    fn private(f: &Path, mode: u32) {
        #[cfg(unix)]
        {
            use std::os::unix::fs::PermissionsExt;
            std::fs::set_permissions(f, std::fs::Permissions::from_mode(mode)).unwrap();
        }
        #[cfg(not(unix))]
        let _ = (f, mode);
    }

    #[test]
    fn a_token_file_is_read_and_trimmed() {
        let dir = tempfile::tempdir().unwrap();
        let f = dir.path().join("token");
        std::fs::write(&f, "  abcdefghijklmnopqrstuvwxyz\n").unwrap();
        private(&f, 0o600);
        // The environment is shared by the tests of this binary: only the file path is used here.
        if std::env::var_os(TOKEN_ENV).is_none() {
            let t = load_token(Some(&f)).unwrap().unwrap();
            assert_eq!(t.header_value(), "Bearer abcdefghijklmnopqrstuvwxyz");
            let missing = load_token(Some(&dir.path().join("nope")))
                .unwrap_err()
                .to_string();
            assert!(missing.contains("nope"), "{missing}");
            // Readable by others: refused, saying so and how to fix it.
            if !cfg!(unix) {
                return;
            }
            private(&f, 0o644);
            let loose = load_token(Some(&f)).unwrap_err().to_string();
            assert!(
                loose.contains("is readable by group or others (mode 0644)"),
                "{loose}"
            );
            assert!(loose.contains("chmod 600"), "{loose}");
            assert!(!loose.contains("abcdefghijklmnopqrstuvwxyz"), "{loose}");
        }
    }
}
