//! `mountsim design` and `mountsim merge` (placeholder, being written).

use clap::Args;

use crate::error::{Error, Result};

/// Arguments of `mountsim design`.
#[derive(Debug, Args)]
pub struct DesignArgs {}

/// Arguments of `mountsim merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {}

/// Runs `mountsim design`.
pub fn run(_args: &DesignArgs) -> Result<()> {
    Err(Error::argument("design", "not written yet"))
}

/// Runs `mountsim merge`.
pub fn run_merge(_args: &MergeArgs) -> Result<()> {
    Err(Error::argument("merge", "not written yet"))
}
