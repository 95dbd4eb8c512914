//! `mountsim disorder` (placeholder, being written).

use clap::Args;

use crate::error::{Error, Result};

/// Arguments of `mountsim disorder`.
#[derive(Debug, Args)]
pub struct DisorderArgs {}

/// Runs `mountsim disorder`.
pub fn run(_args: &DisorderArgs) -> Result<()> {
    Err(Error::argument("disorder", "not written yet"))
}
