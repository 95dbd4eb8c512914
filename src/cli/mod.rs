//! The command line: one file per subcommand. Each parses its arguments into checked
//! values, calls the library and formats the result (a table, JSON or CSV, and plots).

mod args;
mod bands;
mod frf;
mod output;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub use args::{DampingArg, EndArg};
pub use output::OutputFile;

/// mountsim: periodic engine mounts, from transfer matrices to the engine on its mounts.
#[derive(Debug, Parser)]
#[command(name = "mountsim", version, about, long_about = None)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Propagation constant (alpha, beta) and stop bands of a mount's cell.
    Bands(bands::BandsArgs),
    /// Transmissibility of finite mounts, several overlaid.
    Frf(frf::FrfArgs),
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Bands(args) => bands::run(&args)?,
        Command::Frf(args) => frf::run(&args)?,
    }
    Ok(ExitCode::SUCCESS)
}
