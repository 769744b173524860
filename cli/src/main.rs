//! `pathsnap`: the command line of the pathsnap co-simulation toolkit.

use std::process::ExitCode;

use clap::{Parser, Subcommand};

use crate::out::errln;

mod fmu_cmd;
mod identify_cmd;
mod live;
mod model_cmd;
mod out;
mod run_cmd;
mod urdf_cmd;

#[derive(Parser)]
#[command(
    name = "pathsnap",
    version,
    about = "Path Snap-In / Path Switch co-simulation toolkit for the KUKA LBR iiwa 14 R820"
)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Print the robot model at one state (FK, Jacobian, M, C, g, inverse dynamics).
    Model(model_cmd::ModelArgs),
    /// Build the FMI 2.0 Co-Simulation FMUs into a directory: pathsnap_plant.fmu (the robot),
    /// pathsnap_controller.fmu (the controller) and pathsnap_cell.fmu (plant, controller,
    /// operator and drill driven by a scenario).
    Fmu(fmu_cmd::FmuArgs),
    /// Run a scenario: writes DIR/run.mcap, DIR/summary.json and DIR/plots/; exit 0 when every
    /// expectation held, 1 when one failed, 2 for an invalid script or parameter, an error or a
    /// limit, 130 when interrupted (Ctrl-C, SIGTERM).
    #[command(after_help = run_cmd::RUN_EXIT_CODES)]
    Run(run_cmd::RunArgs),
    /// Compile and validate a scenario (and --set overrides) without running it.
    Check(run_cmd::CheckArgs),
    /// Draw the figures (PNG or SVG) of a recording.
    Plot(run_cmd::PlotArgs),
    /// Print the URDF of the iiwa 14 (with the drill), generated from the robot model.
    Urdf(urdf_cmd::UrdfArgs),
    /// Identify the drill's load data and the gravity model in the cell of the settings and
    /// write the identified model as JSON.
    Identify(identify_cmd::IdentifyArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Model(args) => model_cmd::run(&args),
        Command::Fmu(args) => fmu_cmd::run(&args),
        Command::Run(args) => run_cmd::run(&args),
        Command::Check(args) => run_cmd::check(&args),
        Command::Plot(args) => run_cmd::plot(&args),
        Command::Urdf(args) => urdf_cmd::run(&args),
        Command::Identify(args) => identify_cmd::run(&args),
    };
    match result {
        Ok(code) => code,
        Err(e) => {
            errln!("error: {e:#}");
            ExitCode::from(2)
        }
    }
}
