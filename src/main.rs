//! The `mountsim` binary: parses the command line and hands it to the library.

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    let cli = mountsim::cli::Cli::parse();
    match mountsim::cli::run(cli) {
        Ok(code) => code,
        // The reader of a pipe has gone (`mountsim bands ... | head`): stop quietly, as
        // other command-line tools do.
        Err(e) if broken_pipe(&e) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::FAILURE
        }
    }
}

fn broken_pipe(e: &anyhow::Error) -> bool {
    matches!(
        e.downcast_ref::<mountsim::Error>(),
        Some(mountsim::Error::Stdout(io)) if io.kind() == std::io::ErrorKind::BrokenPipe
    )
}
