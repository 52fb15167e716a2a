//! The `worker` command; see the library for what it does.

fn main() -> std::process::ExitCode {
    worker::run_cli(std::env::args_os())
}
