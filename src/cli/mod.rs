//! The command line: one file per subcommand. Each parses its arguments into checked
//! values, calls the library and formats the result (a table, JSON or CSV, and plots).

mod args;
mod bands;
mod campbell;
mod check;
mod compare;
mod design;
mod disorder;
mod frf;
mod material;
mod merge;
mod modes;
mod orders;
mod output;
mod placement;
mod progress;
mod run;
pub mod signals;
mod steady;

use std::process::ExitCode;

use clap::{Parser, Subcommand};

pub use args::{DampingArg, EndArg, RerunTarget};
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
    /// Simulate a scene in the time domain and report what reaches the receiver.
    Run(run::RunArgs),
    /// The scene's steady state per rotor order, from the linearised model.
    Steady(steady::SteadyArgs),
    /// Natural frequencies, damping ratios and dominant motions of a scene.
    Modes(modes::ModesArgs),
    /// Run scenes in parallel and compare what reaches the receiver (insertion loss).
    Compare(compare::CompareArgs),
    /// Run a scene and check its RMS metrics against a baseline (exit 1 on a regression).
    Check(check::CheckArgs),
    /// Search mount designs for a scene under constraints, from the steady solve or the
    /// stop bands.
    Design(design::DesignArgs),
    /// Combine the outputs of a study run in shards (`--shard I/N`).
    Merge(merge::MergeArgs),
    /// Randomly perturbed mounts: transmissibility percentiles and the localisation factor.
    Disorder(disorder::DisorderArgs),
    /// The material laws of a mount: Prony terms, E'(f) and eta(f) against the fit's target.
    Material(material::MaterialArgs),
    /// Order cuts of one or more runs, tracked on the crank angle, beside the steady solve's.
    Orders(orders::OrdersArgs),
    /// The Campbell diagram of a run: short-time spectra against rpm, orders and modes over it.
    Campbell(campbell::CampbellArgs),
}

/// Runs a parsed command line.
pub fn run(cli: Cli) -> anyhow::Result<ExitCode> {
    signals::install();
    match dispatch(cli) {
        // A run stopped by a signal finished its recordings; it exits as the signal's
        // default action would (128 + signal), after saying where it stopped.
        Err(e) => match (e.downcast_ref::<crate::Error>(), signals::received()) {
            (Some(crate::Error::Interrupted { .. }), Some(signal)) => {
                eprintln!("mountsim: {e}");
                Ok(ExitCode::from(signals::exit_code(signal)))
            }
            _ => Err(e),
        },
        ok => ok,
    }
}

fn dispatch(cli: Cli) -> anyhow::Result<ExitCode> {
    match cli.command {
        Command::Bands(args) => bands::run(&args)?,
        Command::Frf(args) => frf::run(&args)?,
        Command::Run(args) => {
            run::run(&args)?;
        }
        Command::Steady(args) => steady::run(&args)?,
        Command::Modes(args) => modes::run(&args)?,
        Command::Compare(args) => compare::run_compare(&args)?,
        Command::Check(args) => return Ok(check::run_check(&args)?),
        Command::Design(args) => design::run(&args)?,
        Command::Merge(args) => merge::run(&args)?,
        Command::Disorder(args) => disorder::run(&args)?,
        Command::Material(args) => material::run(&args)?,
        Command::Orders(args) => {
            orders::run(&args)?;
        }
        Command::Campbell(args) => {
            campbell::run(&args)?;
        }
    }
    Ok(ExitCode::SUCCESS)
}
