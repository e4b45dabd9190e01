//! `gyrocal` — from MEMS gyroscope lab data to noise terms and calibration.
//!
//! Exit codes: 0 success, 1 bad input or a failed operation (the message says what and
//! where), 2 usage error (from the argument parser).

mod allan;
mod average;
mod cal;
mod capture;
mod fleet;
mod input;
mod live;
mod noise;
mod plan;
mod report;
mod simulate;
mod temperature;
mod units;

use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// gyrocal: characterize and calibrate a MEMS gyroscope.
#[derive(Parser)]
#[command(name = "gyrocal", version, about, long_about = None, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    Allan(allan::AllanArgs),
    Average(average::AverageArgs),
    Noise(noise::NoiseArgs),
    Plan(plan::PlanArgs),
    Fit(cal::FitArgs),
    Apply(cal::ApplyArgs),
    Export(cal::ExportArgs),
    Report(report::ReportArgs),
    Demo(report::DemoArgs),
    Emulate(capture::EmulateArgs),
    Capture(capture::CaptureArgs),
    Simulate(simulate::SimulateArgs),
    Fleet(fleet::FleetArgs),
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Allan(a) => allan::run(a),
        Command::Average(a) => average::run(a),
        Command::Noise(a) => noise::run(a),
        Command::Plan(a) => plan::run(a),
        Command::Fit(a) => cal::run_fit(a),
        Command::Apply(a) => cal::run_apply(a),
        Command::Export(a) => cal::run_export(a),
        Command::Report(a) => report::run_report(a),
        Command::Demo(a) => report::run_demo(a),
        Command::Emulate(a) => capture::run_emulate(a),
        Command::Capture(a) => capture::run_capture(a),
        Command::Simulate(a) => simulate::run(a),
        Command::Fleet(a) => fleet::run(a),
    };
    match result {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            // A closed stdout (e.g. `| head`) is not an error worth a message.
            if e.chain().any(|c| {
                c.downcast_ref::<std::io::Error>()
                    .is_some_and(|io| io.kind() == std::io::ErrorKind::BrokenPipe)
            }) {
                return ExitCode::SUCCESS;
            }
            match input::remedy_of(&e) {
                Some(remedy) => eprintln!("gyrocal: error: {e:#} ({remedy})"),
                None => eprintln!("gyrocal: error: {e:#}"),
            }
            ExitCode::from(1)
        }
    }
}

/// A progress line on stderr: `gyrocal report [  3.2 s] writing the report`.
pub fn step(command: &str, t0: &std::time::Instant, what: &str) {
    eprintln!(
        "gyrocal {command} [{:5.1} s] {what}",
        t0.elapsed().as_secs_f64()
    );
}

/// Writes `text` to `path`, or to stdout when `path` is "-".
pub fn write_text(path: &std::path::Path, text: &str) -> anyhow::Result<()> {
    use anyhow::Context;
    use std::io::Write;
    if path.as_os_str() == "-" {
        std::io::stdout().write_all(text.as_bytes())?;
        Ok(())
    } else {
        let mut f = create_file(path)?;
        f.write_all(text.as_bytes())
            .with_context(|| format!("cannot write {}", path.display()))
    }
}

/// Creates an output file, and the folders above it that do not exist yet (an export into
/// `Core/Inc/` of a fresh project); the error names the path and the reason.
pub fn create_file(path: &std::path::Path) -> anyhow::Result<std::fs::File> {
    use anyhow::Context;
    gyrocal_io::create_file(path).with_context(|| path.display().to_string())
}
