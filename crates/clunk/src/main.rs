//! `clunk`: simulate the torsional dynamics of geared drivetrains with backlash.
//!
//! Exit codes: 0 success, 1 the simulation (or writing its output) failed, 2 bad input or usage.

mod csv;
mod progress;
mod simulate;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Parser, Subcommand, ValueEnum};

/// Simulate geared drivetrains with backlash: clunk and rattle.
#[derive(Parser, Debug)]
#[command(name = "clunk", version, about)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand, Debug)]
enum Command {
    /// Integrate a model and write its time history (CSV) and a summary (JSON).
    Simulate(SimulateArgs),
}

/// Arguments of `clunk simulate`.
#[derive(clap::Args, Debug)]
struct SimulateArgs {
    /// The model file (JSON, see docs/model-format.md).
    model: PathBuf,
    /// Time history CSV; standard output if omitted.
    #[arg(long)]
    out: Option<PathBuf>,
    /// Summary JSON: run statistics, contact events per mesh and the energy balance.
    #[arg(long)]
    summary: Option<PathBuf>,
    /// Energy account CSV (J): kinetic, elastic, dissipated, external work and the balance
    /// residual, at the time history's points.
    #[arg(long)]
    energy: Option<PathBuf>,
    /// Override solver.dt (s).
    #[arg(long, allow_hyphen_values = true)]
    dt: Option<f64>,
    /// Override solver.t_end (s).
    #[arg(long = "t-end", allow_hyphen_values = true)]
    t_end: Option<f64>,
    /// Override solver.scheme.
    #[arg(long, value_enum)]
    scheme: Option<SchemeArg>,
    /// Switch contact states at step ends only (solver.locate_events = false).
    #[arg(long)]
    no_locate: bool,
}

#[derive(Clone, Copy, Debug, ValueEnum)]
enum SchemeArg {
    AverageAcceleration,
    LinearAcceleration,
}

/// How a command failed, and so the exit code.
#[derive(Debug)]
enum Failure {
    /// Bad input: exit 2.
    Input(String),
    /// The run failed: exit 1.
    Run(String),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Simulate(args) => simulate::run(&args),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(Failure::Input(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(2)
        }
        Err(Failure::Run(msg)) => {
            eprintln!("error: {msg}");
            ExitCode::from(1)
        }
    }
}
