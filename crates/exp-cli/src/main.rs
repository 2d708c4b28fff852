//! `exp`: the command line of the experience-based push-manipulation workspace.
//!
//! Argument parsing, files and printing only; the work happens in the library crates.
//! Each subcommand lives in its own module (`cmd_*.rs`) with its clap `Args` and a `run`.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

/// `println!` that ends the program quietly (exit code 0) when standard output is closed
/// early, as in `exp inspect lib.mcap | head`, instead of panicking like `println!`.
macro_rules! outln {
    ($($arg:tt)*) => {{
        use std::io::Write as _;
        if let Err(e) = writeln!(std::io::stdout().lock(), $($arg)*) {
            $crate::stdout_failed(&e);
        }
    }};
}

/// What [`outln!`] does when writing to standard output fails.
pub(crate) fn stdout_failed(e: &std::io::Error) {
    if e.kind() == std::io::ErrorKind::BrokenPipe {
        std::process::exit(0);
    }
    eprintln!("error: cannot write to standard output: {e}");
    std::process::exit(1);
}

mod args;
mod cmd_bench;
mod cmd_demo;
mod cmd_learn;
mod cmd_map;
mod cmd_plan;
mod cmd_run;
mod cmd_sim;
mod cmd_store;
mod progress;

/// Experience-based mobile push-manipulation: learn how caster-wheeled objects move when
/// pushed, plan pushes with those experiences, and carry them out.
#[derive(Debug, Parser)]
#[command(name = "exp", version, about, long_about = None)]
struct Cli {
    /// More log output on stderr (-v info, -vv debug, -vvv trace). `RUST_LOG` overrides.
    #[arg(short, long, action = clap::ArgAction::Count, global = true)]
    verbose: u8,

    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    Demo(cmd_demo::DemoArgs),
    Learn(cmd_learn::LearnArgs),
    Run(cmd_run::RunArgs),
    Bench(cmd_bench::BenchArgs),
    /// Validate and summarise map files.
    Map(cmd_map::MapArgs),
    /// Run the caster-dynamics simulator: single pushes and its speed benchmark.
    Sim(cmd_sim::SimArgs),
    /// Convert a recorded log (ROS 2 bag or Foxglove JSON MCAP) into an experience library.
    Import(cmd_store::ImportArgs),
    /// Summarise an experience library.
    Inspect(cmd_store::InspectArgs),
    /// Export an experience library with full trajectories (JSON).
    Export(cmd_store::ExportArgs),
    /// Plan pushes with Exp-RRT from an experience library on a map.
    Plan(cmd_plan::PlanArgs),
}

fn run(cli: Cli) -> anyhow::Result<()> {
    match cli.command {
        Command::Demo(a) => cmd_demo::run(&a),
        Command::Learn(a) => cmd_learn::run(&a),
        Command::Run(a) => cmd_run::run(&a),
        Command::Bench(a) => cmd_bench::run(a),
        Command::Map(a) => cmd_map::run(a),
        Command::Sim(a) => cmd_sim::run(a),
        Command::Import(a) => cmd_store::run_import(a),
        Command::Inspect(a) => cmd_store::run_inspect(a),
        Command::Export(a) => cmd_store::run_export(a),
        Command::Plan(a) => cmd_plan::run(&a),
    }
}

fn init_tracing(verbose: u8) {
    let level = match verbose {
        0 => "warn",
        1 => "info",
        2 => "debug",
        _ => "trace",
    };
    let filter = tracing_subscriber::EnvFilter::try_from_default_env()
        .unwrap_or_else(|_| tracing_subscriber::EnvFilter::new(level));
    tracing_subscriber::fmt()
        .with_env_filter(filter)
        .with_writer(std::io::stderr)
        .init();
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    init_tracing(cli.verbose);
    match run(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            ExitCode::FAILURE
        }
    }
}
