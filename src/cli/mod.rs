//! Command-line interface: one subcommand per task. New subcommands (e.g. `align`,
//! `simulate`, `allan`, `observability`) go in their own module and a variant of
//! [`Command`].

use clap::{Parser, Subcommand};

pub mod align;
pub mod align_output;
pub mod align_stream;
pub mod allan;
pub mod calibrate;
pub mod cli_error;
pub mod common;
pub mod log_args;
pub mod montecarlo;
pub mod observability;
pub mod outputs;
pub mod plot;
pub mod reproduce;
pub mod simulate;

/// Strapdown-INS static alignment and sensor-bias calibration.
#[derive(Debug, Parser)]
#[command(name = "taraz", version, about)]
pub struct Cli {
    /// Subcommand (default: `reproduce`).
    #[command(subcommand)]
    pub command: Option<Command>,
}

/// Subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Reproduce the paper's Tables 2 and 3 with one seeded run of both aligners.
    Reproduce(reproduce::ReproduceArgs),
    /// Seeded Monte-Carlo of both aligners (parallel).
    MonteCarlo(montecarlo::MonteCarloArgs),
    /// Align and calibrate from a recorded IMU log (attitude, biases, observability).
    Align(Box<align::AlignArgs>),
    /// Simulate a static IMU log from a TOML scenario.
    Simulate(simulate::SimulateArgs),
    /// Allan deviation of a log per axis with the fitted noise terms.
    Allan(allan::AllanArgs),
    /// Multi-position accelerometer and gyro calibration without a turntable.
    Calibrate(calibrate::CalibrateArgs),
    /// Rank and unobservable directions of the static error model.
    Observability(observability::ObservabilityArgs),
}

/// The scenario options of `reproduce` / `monte-carlo` (e.g. an unknown `--grade`) are
/// bad input (exit 2), checked before anything runs.
fn check_scenario(s: &common::ScenarioArgs) -> Result<(), cli_error::CliError> {
    s.scenario().map(drop).map_err(cli_error::CliError::usage)
}

/// A command-line error as one line on stderr (`taraz: …`, like every other bad input),
/// exit 2; `--help` and `--version` are printed as clap renders them (exit 0).
fn usage_exit(e: clap::Error) -> ! {
    use clap::error::ErrorKind;
    if matches!(
        e.kind(),
        ErrorKind::DisplayHelp
            | ErrorKind::DisplayVersion
            | ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand
    ) {
        e.exit()
    }
    eprintln!("taraz: {}", one_line(&e.to_string()));
    std::process::exit(2)
}

/// clap's rendering joined into one line: the `error:` prefix, blank lines, the usage
/// block and the `--help` hint dropped; tips and listed arguments kept (`; ` between
/// sentences, a space after a colon).
fn one_line(rendered: &str) -> String {
    let mut out = String::new();
    let mut in_usage = false;
    for line in rendered.lines() {
        let t = line.trim();
        if t.is_empty() {
            in_usage = false;
            continue;
        }
        if t.starts_with("Usage:") {
            in_usage = true;
        }
        if in_usage || t.starts_with("For more information") {
            continue;
        }
        if !out.is_empty() {
            out.push_str(if out.ends_with(':') { " " } else { "; " });
        }
        out.push_str(t.strip_prefix("error: ").unwrap_or(t));
    }
    out
}

/// Parse the command line and run.
pub fn run() -> Result<(), String> {
    let cli = Cli::try_parse().unwrap_or_else(|e| usage_exit(e));
    match cli.command {
        None => reproduce::run(&reproduce::ReproduceArgs::default()),
        Some(Command::Reproduce(a)) => {
            cli_error::exit_on_error(check_scenario(&a.scenario))?;
            reproduce::run(&a)
        }
        Some(Command::MonteCarlo(a)) => {
            cli_error::exit_on_error(check_scenario(&a.scenario))?;
            cli_error::exit_on_error(montecarlo::check_args(&a))?;
            if let Some(p) = &a.plot {
                cli_error::exit_on_error(outputs::check_directory("--plot", p))?;
            }
            montecarlo::run(&a)
        }
        Some(Command::Align(a)) => cli_error::exit_on_error(align::run(&a)),
        Some(Command::Simulate(a)) => cli_error::exit_on_error(simulate::run(&a)),
        Some(Command::Allan(a)) => cli_error::exit_on_error(allan::run(&a)),
        Some(Command::Calibrate(a)) => cli_error::exit_on_error(calibrate::run(&a)),
        Some(Command::Observability(a)) => cli_error::exit_on_error(observability::run(&a)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn clap_errors_become_one_line_with_their_tips() {
        let e = Cli::try_parse_from(["taraz", "align", "x.csv", "--latt", "3"]).unwrap_err();
        let line = one_line(&e.to_string());
        assert!(!line.contains('\n'));
        assert!(
            line.starts_with("unexpected argument '--latt' found; tip:"),
            "{line}"
        );
        assert!(
            !line.contains("Usage:") && !line.contains("--help"),
            "{line}"
        );
        let e = Cli::try_parse_from(["taraz", "align", "x.csv"]).unwrap_err();
        let line = one_line(&e.to_string());
        assert!(
            line.contains("not provided: --lat <LAT>; --lon <LON>; --height <HEIGHT>"),
            "{line}"
        );
        let e = Cli::try_parse_from(["taraz", "reproduce", "--duration", "1e9"]).unwrap_err();
        let line = one_line(&e.to_string());
        assert!(
            line.contains(
                "'1e9' for '--duration <DURATION>': not in the accepted range [10, 86400] s"
            ),
            "{line}"
        );
    }
}
