//! `gyrocal fleet`: many units' noise records and calibrations in one table.

use anyhow::{bail, Result};
use clap::Args;
use std::path::PathBuf;

/// Compare many units: a table per unit and axis of the noise terms (and the calibration
/// where given), the fleet's median and spread, and the outliers.
#[derive(Args, Debug)]
#[command(
    after_help = "Examples:\n  gyrocal fleet units/sn001 units/sn002 units/sn003 --out fleet/\n  gyrocal fleet --manifest fleet.toml --spec requirements.toml --out fleet/\n  gyrocal fleet --logs logs/*.csv --out fleet/\n\nA unit folder holds noise.json (gyrocal noise --json) and, if there is one, cal.json (gyrocal fit);\nthe folder's name is the unit's. fleet.toml: [[unit]] tables of name, noise = \"noise.json\" and\ncal = \"cal.json\" (paths relative to the manifest). --logs characterizes raw logs on every core,\none unit per file. --out writes fleet.csv (a row per unit and axis), fleet.json and fleet.html.\nOutliers: the modified z-score 0.6745 (x - median) / MAD per metric and axis (log10 of scale\nterms), |z| > 3.5. A unit that cannot be read is named on stderr, the others are summarized,\nand the exit status is 1."
)]
pub struct FleetArgs {
    /// Unit folders (noise.json, optional cal.json).
    #[arg(value_name = "UNIT_DIR")]
    pub units: Vec<PathBuf>,
    /// A fleet manifest (fleet.toml).
    #[arg(long, value_name = "fleet.toml")]
    pub manifest: Option<PathBuf>,
    /// Raw logs to characterize, one unit each (named by the file's stem).
    #[arg(long, value_name = "LOG", num_args = 1..)]
    pub logs: Vec<PathBuf>,
    /// Requirements (the report's TOML): pass/fail per unit.
    #[arg(long, value_name = "requirements.toml")]
    pub spec: Option<PathBuf>,
    /// Where S(T) and B(T) and their slopes are read off the calibrations, degC.
    #[arg(long, value_name = "DEGC", default_value_t = 25.0, allow_hyphen_values = true, value_parser = crate::units::parse_operating_temp_c)]
    pub ref_temp_c: f64,
    /// Dead reckoning's bias window, s (default: each unit's recommended window).
    #[arg(long, value_name = "S", value_parser = crate::units::parse_positive_s)]
    pub bias_window_s: Option<f64>,
    /// Output folder for fleet.csv, fleet.json and fleet.html.
    #[arg(long, value_name = "DIR")]
    pub out: Option<PathBuf>,
}

pub fn run(a: FleetArgs) -> Result<()> {
    if a.units.is_empty() && a.manifest.is_none() && a.logs.is_empty() {
        bail!("no units: give unit folders, --manifest fleet.toml or --logs");
    }
    let spec = a
        .spec
        .as_deref()
        .map(crate::report::load_requirements)
        .transpose()?;
    let mut results: Vec<_> = a.units.iter().map(|d| gyrocal_fleet::load_dir(d)).collect();
    if let Some(m) = &a.manifest {
        results.extend(gyrocal_fleet::load_manifest(m)?);
    }
    if !a.logs.is_empty() {
        let settings = gyrocal_noise::Settings {
            bias_window_s: a.bias_window_s,
            ..gyrocal_noise::Settings::default()
        };
        results.extend(gyrocal_fleet::characterize_logs(&a.logs, &settings));
    }
    let (units, failed) = gyrocal_fleet::dedupe(results);
    for e in &failed {
        eprintln!("gyrocal: error: {e}");
    }
    if units.is_empty() {
        bail!("none of the {} units could be read", failed.len());
    }
    let s = gyrocal_fleet::summarize(
        &units,
        &failed,
        a.ref_temp_c,
        a.bias_window_s,
        spec.as_ref(),
    );
    print!("{}", gyrocal_fleet::text(&s, &failed));
    if let Some(dir) = &a.out {
        crate::write_text(&dir.join("fleet.csv"), &gyrocal_fleet::to_csv(&s))?;
        crate::write_text(
            &dir.join("fleet.json"),
            &(serde_json::to_string_pretty(&s)? + "\n"),
        )?;
        crate::write_text(&dir.join("fleet.html"), &gyrocal_fleet::page(&s, &units))?;
        eprintln!(
            "gyrocal: wrote {}/fleet.csv, fleet.json and fleet.html ({} units)",
            dir.display(),
            units.len()
        );
    }
    if !failed.is_empty() {
        bail!(
            "{} of {} units could not be read (named above); the others are summarized",
            failed.len(),
            failed.len() + units.len()
        );
    }
    Ok(())
}
