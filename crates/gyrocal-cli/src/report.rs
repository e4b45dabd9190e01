//! `gyrocal report` and `gyrocal demo`.

use anyhow::{Context, Result};
use clap::Args;
use gyrocal_cal::export::{export, Format};
use gyrocal_cal::{
    calibrate, load_sessions, session_reports, CalFile, CalResult, FitOptions, Manifest, Method,
    Session,
};
use gyrocal_io::ReadOptions;
use gyrocal_noise::Term;
use gyrocal_report::{write_report, AxisNoise, ReportInput, ReportOutput, Requirements};
use gyrocal_sim::{
    lab_campaign, simulate_session, write_campaign, Motion, Rng, SensorConfig, SessionSpec,
    TempProfile, Thermal,
};
use std::path::{Path, PathBuf};
use std::time::Instant;

const REPORT_HELP: &str = "\
Examples:
  gyrocal report campaign.toml --static static_4h.csv --out report/
  gyrocal report campaign.toml --cal cal.json --out report/ --requirements req.toml

Writes DIR/report.html (one self-contained file: inline SVG and CSS, prints to PDF),
DIR/figures/*.svg (and *.png) and DIR/tables/*.csv.
Sections follow the lab procedure: set-up, Allan characterization, temperature
characterization, calibration tables (chosen method and the lab procedure's side by side),
verification, anomalies, conclusions.
Requirements (TOML, all optional): max_static_bias_dps = 0.05, max_rate_error_pct = 0.5,
max_arw_deg_per_sqrt_h = 0.5, max_bias_instability_deg_per_h = 10.0,
temp_range_c = [-15.0, 40.0].";

/// Write the test report (HTML with figures and tables) for a calibration campaign.
#[derive(Args, Debug)]
#[command(after_help = REPORT_HELP)]
pub struct ReportArgs {
    /// Campaign manifest (TOML).
    pub campaign: PathBuf,
    /// Calibration to report (default: fit the campaign with the joint method).
    #[arg(long, value_name = "cal.json")]
    pub cal: Option<PathBuf>,
    /// A long static log for the Allan characterization and noise terms.
    #[arg(long = "static", value_name = "LONG_LOG")]
    pub static_log: Option<PathBuf>,
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    /// Pass/fail thresholds (TOML).
    #[arg(long, value_name = "TOML")]
    pub requirements: Option<PathBuf>,
    /// Do not render PNG copies of the figures.
    #[arg(long)]
    pub no_png: bool,
}

/// Noise terms of each axis of a long static log (rows lost from the capture are missing
/// samples, as `gyrocal noise` takes them).
pub fn load_noise(path: &Path) -> Result<Vec<AxisNoise>> {
    use gyrocal_noise::log::{characterize_log, LogOptions, Progress};
    let opts = LogOptions {
        read: ReadOptions {
            allow_time_gaps: true,
            ..ReadOptions::default()
        },
        ..LogOptions::default()
    };
    let progress = |p: Progress<'_>| {
        if let Progress::Warning(w) = p {
            eprintln!("gyrocal: warning: {}", crate::noise::warning_text(path, w));
        }
    };
    let log =
        characterize_log(path, &opts, &progress).map_err(|e| crate::noise::log_error(path, e))?;
    Ok(log
        .axes
        .into_iter()
        .map(|x| AxisNoise {
            column: x.column,
            samples: x.samples,
            rate_hz: log.rate_hz,
            rows: x.rows,
            fit: x.fit,
        })
        .collect())
}

struct Fitted {
    manifest: Manifest,
    sessions: Vec<Session>,
    joint: CalResult,
    lab: Option<CalResult>,
}

fn fit_both(campaign: &Path) -> Result<Fitted> {
    let manifest = Manifest::load(campaign)?;
    let sessions = load_sessions(&manifest)?;
    let joint = calibrate(&manifest, &sessions, &FitOptions::default())?;
    for w in &joint.warnings {
        eprintln!("gyrocal: warning: {w}");
    }
    let lab = calibrate(
        &manifest,
        &sessions,
        &FitOptions {
            method: Method::LabProcedure,
            ..FitOptions::default()
        },
    )
    .ok();
    Ok(Fitted {
        manifest,
        sessions,
        joint,
        lab,
    })
}

/// Where and how to write a report.
struct Target<'a> {
    dir: &'a Path,
    png: bool,
    generator: String,
    /// The thresholds' file, if any.
    requirements_source: Option<String>,
}

fn report(
    f: &Fitted,
    cal: &CalFile,
    noise: &[AxisNoise],
    noise_source: Option<String>,
    req: &Requirements,
    target: Target,
) -> Result<ReportOutput> {
    let (out, png, generator) = (target.dir, target.png, target.generator.clone());
    let input = ReportInput {
        manifest: &f.manifest,
        sessions: &f.sessions,
        cal,
        joint: &f.joint,
        lab: f.lab.as_ref(),
        noise,
        noise_source,
        requirements: req,
        requirements_source: target.requirements_source,
        generator,
    };
    let o = write_report(&input, out, png)
        .with_context(|| format!("{}: cannot write the report", out.display()))?;
    for n in &o.notes {
        eprintln!("gyrocal: note: {n}");
    }
    Ok(o)
}

/// A requirements file (the report's and the fleet's), its parser's error with the path.
pub fn load_requirements(p: &std::path::Path) -> Result<Requirements> {
    let t = std::fs::read_to_string(p).with_context(|| format!("{}: cannot read", p.display()))?;
    Requirements::from_toml(&t).map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))
}

pub fn run_report(a: ReportArgs) -> Result<()> {
    let t0 = Instant::now();
    let req = match &a.requirements {
        Some(p) => load_requirements(p)?,
        None => Requirements::default(),
    };
    crate::step("report", &t0, "reading and fitting the campaign");
    let f = fit_both(&a.campaign)?;
    let cal = match &a.cal {
        Some(p) => {
            let text = std::fs::read_to_string(p)
                .with_context(|| format!("{}: cannot read the calibration file", p.display()))?;
            let mut c = CalFile::parse(&text, &p.display().to_string())?;
            let model = c.model()?;
            c.sessions = session_reports(&f.sessions, &model, &gyrocal_cal::CheckLimits::default());
            if c.lab_slopes.is_empty() {
                c.lab_slopes = f.joint.file.lab_slopes.clone();
            }
            c
        }
        None => f.joint.file.clone(),
    };
    let noise = match &a.static_log {
        Some(p) => {
            crate::step("report", &t0, "Allan characterization of the static log");
            load_noise(p)?
        }
        None => Vec::new(),
    };
    crate::step(
        "report",
        &t0,
        if a.no_png {
            "writing the report"
        } else {
            "writing the report (and its PNG figures)"
        },
    );
    let o = report(
        &f,
        &cal,
        &noise,
        a.static_log.as_ref().map(|p| p.display().to_string()),
        &req,
        Target {
            dir: &a.out,
            png: !a.no_png,
            generator: format!("gyrocal {} report", env!("CARGO_PKG_VERSION")),
            requirements_source: a.requirements.as_ref().map(|p| p.display().to_string()),
        },
    )?;
    crate::step("report", &t0, "done");
    print_outcome(&o);
    Ok(())
}

fn print_outcome(o: &ReportOutput) {
    let pass = o.verdicts.iter().filter(|v| v.pass).count();
    let not_evaluated = o.verdicts.iter().filter(|v| !v.evaluated).count();
    println!("report: {}", o.html.display());
    println!(
        "figures: {} files, tables: {} CSV files",
        o.figures.len(),
        o.tables.len()
    );
    println!(
        "requirements: {pass} of {} pass{}{}",
        o.verdicts.len(),
        if not_evaluated > 0 {
            format!(", {not_evaluated} not evaluated (incomplete)")
        } else {
            String::new()
        },
        if o.anomalies.is_empty() {
            ", no anomalies".to_string()
        } else {
            format!(", {} anomalies", o.anomalies.len())
        }
    );
    for v in o.verdicts.iter().filter(|v| !v.pass) {
        let what = if v.evaluated { "FAIL" } else { "NOT EVALUATED" };
        println!("  {what} {}: {}", v.requirement, v.measured);
    }
}

/// The main job with nothing but the binary: simulate the lab procedure's campaign and a long static
/// log, characterize, fit, verify and write the report.
#[derive(Args, Debug)]
#[command(
    after_help = "Example:\n  gyrocal demo --out gyrocal-demo\n\nSimulates an IIM-42652 with the lab procedure's equations as truth: the lab procedure's test plan (static at\n-16, 10, 25, 40 degC; 13.6 deg/s about each axis at 25 and 40 degC) and a 4 h static log at\n100 Hz; then noise terms, the joint and the lab procedure's fits, exports (C header, Rust const) and the report.\nPrints recovered against true values."
)]
pub struct DemoArgs {
    /// Output directory.
    #[arg(long, value_name = "DIR", default_value = "gyrocal-demo")]
    pub out: PathBuf,
    /// Random seed.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Hours of the long static log (at 100 Hz).
    #[arg(long, value_name = "H", default_value_t = 4.0, allow_hyphen_values = true, value_parser = parse_static_hours)]
    pub static_hours: f64,
    /// Do not render PNG copies of the figures.
    #[arg(long)]
    pub no_png: bool,
}

/// `--static-hours` of `demo`: more than 0 and at most [`MAX_STATIC_HOURS`].
fn parse_static_hours(s: &str) -> Result<f64, String> {
    match s.trim().parse::<f64>() {
        Ok(v) if v > 0.0 && v <= MAX_STATIC_HOURS => Ok(v),
        _ => Err(format!(
            "must be a number of hours in (0, {MAX_STATIC_HOURS}], got {s}"
        )),
    }
}

/// The longest static log `demo` simulates, h (48 h at 100 Hz is 17 million samples).
const MAX_STATIC_HOURS: f64 = 48.0;

pub fn run_demo(a: DemoArgs) -> Result<()> {
    let t0 = Instant::now();
    let out = &a.out;
    std::fs::create_dir_all(out).with_context(|| format!("{}: cannot create", out.display()))?;
    let cfg = demo_sensor();
    let version = env!("CARGO_PKG_VERSION");
    crate::step(
        "demo",
        &t0,
        "simulating the lab procedure's campaign (10 sessions, 1200 samples at 10 Hz each)",
    );
    let camp = out.join("campaign");
    let mut specs = lab_campaign(1200, &mut Rng::new(a.seed ^ 0xC0FFEE));
    specs.extend(gyrocal_sim::verification_sessions(1200));
    write_campaign(&camp, &cfg, &specs, a.seed, version)
        .with_context(|| format!("{}: cannot write", camp.display()))?;
    let samples = (a.static_hours * 3600.0 * 100.0).round() as usize;
    crate::step(
        "demo",
        &t0,
        &format!(
            "simulating a {} h static log at 100 Hz ({samples} samples)",
            a.static_hours
        ),
    );
    let long_cfg = SensorConfig {
        rate_hz: 100.0,
        ..cfg.clone()
    };
    let long_spec = SessionSpec {
        file: "static_long.csv".into(),
        samples,
        temp: TempProfile::Constant { temp_c: 25.0 },
        motion: Motion::Static,
        verify: false,
    };
    let log = simulate_session(
        &long_cfg,
        &long_spec,
        &mut Rng::new(a.seed.wrapping_add(77)),
    );
    let long_path = out.join("static_long.csv");
    log.save(
        &long_path,
        &[format!(
            "gyrocal {version} demo: long static log, 25 degC, seed {}",
            a.seed
        )],
    )
    .with_context(|| format!("{}: cannot write", long_path.display()))?;
    crate::step("demo", &t0, "Allan characterization and noise terms");
    let noise = load_noise(&long_path)?;
    crate::step(
        "demo",
        &t0,
        "fitting the calibration (joint and the lab procedure's method)",
    );
    let f = fit_both(&camp.join("campaign.toml"))?;
    std::fs::write(
        out.join("cal.json"),
        serde_json::to_string_pretty(&f.joint.file)? + "\n",
    )?;
    if let Some(s) = &f.lab {
        std::fs::write(
            out.join("cal_lab.json"),
            serde_json::to_string_pretty(&s.file)? + "\n",
        )?;
    }
    std::fs::write(out.join("gyro_cal.h"), export(&f.joint.file, Format::C))?;
    std::fs::write(out.join("gyro_cal.rs"), export(&f.joint.file, Format::Rust))?;
    crate::step("demo", &t0, "writing the report");
    let o = report(
        &f,
        &f.joint.file,
        &noise,
        Some(long_path.display().to_string()),
        &Requirements::default(),
        Target {
            dir: &out.join("report"),
            png: !a.no_png,
            generator: format!(
                "gyrocal {version} demo (simulated IIM-42652, seed {})",
                a.seed
            ),
            requirements_source: None,
        },
    )?;
    crate::step("demo", &t0, "done");
    print!("{}", gyrocal_cal::lab_tables(&f.joint.file));
    println!();
    println!("{}", recovered_vs_true(&f, &noise, &cfg));
    print_outcome(&o);
    println!("files: {}/ (campaign/, static_long.csv, cal.json, cal_lab.json, gyro_cal.h, gyro_cal.rs, report/)", out.display());
    Ok(())
}

/// The demo's sensor: the default IIM-42652 model with a real sensor's signal path (AAF and
/// a second-order UI filter at ODR/4 band-limit the white noise) and a correlated
/// (Gauss-Markov) term of 2 s, as real MEMS logs show beside the IEEE-952 terms.
fn demo_sensor() -> SensorConfig {
    SensorConfig {
        signal_path: gyrocal_sim::SignalPath::LOW_NOISE,
        gauss_markov: vec![gyrocal_sim::GaussMarkovParams {
            sigma_dps: 0.002,
            tau_c_s: 2.0,
        }],
        ..SensorConfig::default()
    }
}

fn recovered_vs_true(f: &Fitted, noise: &[AxisNoise], cfg: &SensorConfig) -> String {
    use std::fmt::Write;
    let truth = Thermal::default()
        .to_model()
        .unwrap_or([gyrocal_model::AxisCal::IDENTITY; 3]);
    let mut s =
        String::from("recovered vs true (simulated truth = the lab procedure's equations):\n");
    let _ = writeln!(
        s,
        "{:<5} {:<12} {:>12} {:>22} {:>12}",
        "axis", "coefficient", "true", "joint ± stderr", "lab procedure"
    );
    for (axis, name) in gyrocal_cal::AXES.iter().enumerate() {
        let j = &f.joint.axes[axis];
        let sd = f.lab.as_ref().map(|s| &s.axes[axis]);
        let rows = [
            (
                "S0",
                truth[axis].sensitivity.coeffs().first(),
                j.sensitivity.first(),
                j.sensitivity_stderr.first(),
                sd.and_then(|a| a.sensitivity.first()),
            ),
            (
                "S1 (/degC)",
                truth[axis].sensitivity.coeffs().get(1),
                j.sensitivity.get(1),
                j.sensitivity_stderr.get(1),
                sd.and_then(|a| a.sensitivity.get(1)),
            ),
            (
                "B0 (deg/s)",
                truth[axis].bias_dps.coeffs().first(),
                j.bias_dps.first(),
                j.bias_stderr_dps.first(),
                sd.and_then(|a| a.bias_dps.first()),
            ),
            (
                "B1",
                truth[axis].bias_dps.coeffs().get(1),
                j.bias_dps.get(1),
                j.bias_stderr_dps.get(1),
                sd.and_then(|a| a.bias_dps.get(1)),
            ),
        ];
        for (label, t, v, e, sv) in rows {
            let g = |x: Option<&f64>| x.map_or("-".to_string(), |v| format!("{v:.6}"));
            let je = match (v, e) {
                (Some(v), Some(e)) => gyrocal_cal::fmt_pm(*v, *e),
                _ => "-".into(),
            };
            let _ = writeln!(
                s,
                "{:<5} {:<12} {:>12} {:>22} {:>12}",
                name.to_uppercase(),
                label,
                g(t),
                je,
                g(sv)
            );
        }
    }
    let n = &cfg.noise;
    let gm_true: Vec<String> = cfg
        .gauss_markov
        .iter()
        .map(|g| format!("Gauss-Markov {} deg/s, {} s", g.sigma_dps, g.tau_c_s))
        .collect();
    let _ = writeln!(
        s,
        "\nnoise terms (true: N {} deg/sqrt(h), B {} deg/h, K {} deg/h/sqrt(h){}{}; Allan minimum of N and K sqrt(3)N/K = {:.1} s):",
        n.arw_deg_per_sqrt_h,
        n.bias_instability_deg_per_h,
        n.rrw_deg_per_h_per_sqrt_h,
        gm_true.iter().map(|g| format!(", {g}")).collect::<String>(),
        if cfg.signal_path.is_active() {
            format!(
                ", white noise through AAF {} Hz and a UI filter of order {} at ODR/{}",
                cfg.signal_path.aaf_bandwidth_hz,
                cfg.signal_path.ui_filter_order,
                cfg.signal_path.ui_filter_divisor
            )
        } else {
            String::new()
        },
        n.arw_rrw_minimum_tau_s().unwrap_or(f64::NAN)
    );
    for a in noise {
        let v = |t: Term| {
            a.fit
                .get(t)
                .value
                .map_or("n/a".to_string(), |v| format!("{v:.4}"))
        };
        let gm: String = a
            .fit
            .gauss_markov
            .iter()
            .map(|g| {
                format!(
                    "  GM {:.4} deg/s, {:.3} s{}",
                    g.sigma_dps,
                    g.tau_c_s,
                    gyrocal_noise::counted_in_words(g.counted_in)
                )
            })
            .collect();
        let _ = writeln!(
            s,
            "  {}: N {}  B {}  K {}  window {:.1} s{gm}",
            a.column,
            v(Term::AngleRandomWalk),
            v(Term::BiasInstability),
            v(Term::RateRandomWalk),
            a.fit.window.tau_s
        );
    }
    s
}
