//! The `dentlab` command line.

use clap::{Parser, Subcommand};
use dentlab::{calibrate::calibration_report, demo::run_demo};
use dentlab_components::config::SimulationConfiguration;

/// dentlab: playtest block-grid deformation.
#[derive(Parser)]
#[command(version, about)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
}

#[derive(Subcommand)]
enum Command {
    /// Run the built-in headless demo: destroy blocks and print what moved (the default).
    Demo {
        /// Scenario seed for the random pass.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// Print the deformation table beside its fit, and how all 16 corner positions look.
    Calibrate {
        /// A configuration file (RON) whose table to report; the defaults if omitted.
        #[arg(long)]
        config: Option<std::path::PathBuf>,
    },
}

fn main() -> anyhow::Result<()> {
    let cli = Cli::parse();
    match cli.command.unwrap_or(Command::Demo { seed: 1 }) {
        Command::Demo { seed } => print!("{}", run_demo(seed)),
        Command::Calibrate { config } => {
            let cfg = match config {
                Some(path) => {
                    let text = std::fs::read_to_string(&path)
                        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?;
                    SimulationConfiguration::from_ron_str(&text)
                        .map_err(|e| anyhow::anyhow!("{}: {e}", path.display()))?
                }
                None => SimulationConfiguration::standard(),
            };
            print!("{}", calibration_report(&cfg.cube_grid_deformation));
        }
    }
    Ok(())
}
