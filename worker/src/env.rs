//! The environment variables a worker reads: one home for their names, used by its command line and by a
//! master that starts local workers.

/// `--listen`.
pub const LISTEN: &str = "WORKER_LISTEN";
/// `--concurrency`.
pub const CONCURRENCY: &str = "WORKER_CONCURRENCY";
/// `--max-message-bytes`.
pub const MAX_MESSAGE_BYTES: &str = "WORKER_MAX_MESSAGE_BYTES";
/// `--grace-seconds`.
pub const GRACE_SECONDS: &str = "WORKER_GRACE_SECONDS";
/// `--metrics`.
pub const METRICS: &str = "WORKER_METRICS";
/// `--tls-cert`.
pub const TLS_CERT: &str = "WORKER_TLS_CERT";
/// `--tls-key`.
pub const TLS_KEY: &str = "WORKER_TLS_KEY";
/// `--client-ca`.
pub const CLIENT_CA: &str = "WORKER_CLIENT_CA";
/// `--token-file`.
pub const TOKEN_FILE: &str = "WORKER_TOKEN_FILE";
/// The shared token itself (never a command-line flag, which any user could read in the process list).
pub const TOKEN: &str = "HEREDITY_TOKEN";

/// What only a worker serving other machines uses: TLS, the token, and the metrics address (which every
/// local worker would try to bind at once).
pub const REMOTE_ONLY: [&str; 6] = [TLS_CERT, TLS_KEY, CLIENT_CA, TOKEN_FILE, TOKEN, METRICS];
