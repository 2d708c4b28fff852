//! `exp`: the command line of the experience-based push-manipulation workspace.
//!
//! Argument parsing, files and printing only; the work happens in the library crates.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// Experience-based mobile push-manipulation: learn how caster-wheeled objects move when
/// pushed, plan pushes with those experiences, and carry them out.
#[derive(Debug, Parser)]
#[command(name = "exp", version, about, long_about = None)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Debug, Subcommand)]
enum Command {}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        None => {
            use clap::CommandFactory;
            Cli::command().print_help()?;
            Ok(())
        }
        Some(c) => match c {},
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
