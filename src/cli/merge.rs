//! `mountsim merge`: shard outputs of a design study combined into the whole study's starts
//! ([`crate::design::merge`]).

use std::path::PathBuf;

use clap::Args;

use super::output::OutputFile;
use crate::design::{merge, Candidates, MergeError};
use crate::error::{Error, Result};
use crate::scene::read_json;

/// Arguments of `mountsim merge`.
#[derive(Debug, Args)]
pub struct MergeArgs {
    /// The shard outputs (`design --shard I/N --candidates-out FILE`).
    #[arg(required = true)]
    pub files: Vec<PathBuf>,
    /// The merged file.
    #[arg(long, value_name = "FILE")]
    pub out: PathBuf,
    /// Replace the output if it exists.
    #[arg(long)]
    pub force: bool,
}

/// Runs `mountsim merge`.
pub fn run(args: &MergeArgs) -> Result<()> {
    let out = OutputFile::prepare(&args.out, args.force)?;
    let mut parts = Vec::new();
    for f in &args.files {
        // The starts are merged as they are, whatever kind of study they belong to.
        let c: Candidates<serde_json::Value> = read_json(f)?;
        parts.push((f.display().to_string(), c));
    }
    let merged = merge(parts).map_err(|e| match e {
        MergeError::File(e) => e,
        other => Error::argument("merge", other.to_string()),
    })?;
    out.write_json(&merged)?;
    let path = out.commit()?;
    eprintln!(
        "wrote {} ({} starts from {} shards)",
        path.display(),
        merged.starts.len(),
        merged.shard_count
    );
    Ok(())
}
