//! The `caustic` binary: the command line in `cli/`, one file per command.

mod cli;

use clap::Parser;

fn main() {
    // Like any Unix filter: a closed stdout (`caustic compare ... | head -1`)
    // ends the process quietly instead of panicking in `println!`.
    #[cfg(unix)]
    // SAFETY: called first, before any thread exists; SIG_DFL is the
    // signal's ordinary disposition.
    unsafe {
        libc::signal(libc::SIGPIPE, libc::SIG_DFL);
    }
    env_logger::Builder::from_env(env_logger::Env::default().default_filter_or("info"))
        .format_timestamp(None)
        .format_target(false)
        .init();
    match cli::run(cli::Cli::parse()) {
        Ok(code) => std::process::exit(code),
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::exit(1);
        }
    }
}
