//! How a master starts local worker processes and learns their address: the arguments that make a worker
//! serve on a free loopback port, the line it announces the port with, and the environment it must not
//! inherit.

/// What a serving worker prints on stdout, followed by its bound address.
pub const LISTENING: &str = "listening on ";

/// `worker` arguments (after the program name) that serve plaintext on a free loopback port with
/// `concurrency` slots and exit when stdin closes.
pub fn serve_args(concurrency: usize) -> Vec<String> {
    let concurrency = concurrency.to_string();
    [
        "serve",
        "--listen",
        "127.0.0.1:0",
        "--exit-with-parent",
        "--concurrency",
        &concurrency,
    ]
    .map(String::from)
    .to_vec()
}

/// The address a worker announced on this line of its stdout, if the line is the announcement.
pub fn announced_address(line: &str) -> Option<&str> {
    line.strip_prefix(LISTENING).map(str::trim)
}

/// Environment variables a local worker must not inherit from its master (see [`crate::env::REMOTE_ONLY`]).
pub fn remote_only_env() -> &'static [&'static str] {
    &crate::env::REMOTE_ONLY
}
