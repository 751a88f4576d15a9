//! The options every subcommand takes.

use clap::Args;

/// Options every subcommand takes.
#[derive(Debug, Args)]
pub struct Common {
    /// Print JSON (one object on stdout) instead of the readable summary.
    #[arg(long)]
    pub json: bool,
}
