//! `gyrocal simulate session|campaign`: logs from a gyro model with known truth.

use anyhow::{bail, Context, Result};
use clap::{Args, Subcommand};
use gyrocal_sim::{
    lab_campaign, simulate_session, write_campaign, Motion, Rng, SensorConfig, SessionSpec,
    TempProfile, AXES,
};
use std::path::PathBuf;

const AFTER_HELP: &str = "\
Examples:
  gyrocal simulate session --out static.csv --duration-s 14400 --rate-hz 100 --seed 1
  gyrocal simulate session --out rot.csv --samples 1200 --temp-c 40 --rotate x --rate-dps 13.6
  gyrocal simulate campaign --out campaign/ --seed 7

The model (defaults close to an IIM-42652, thermal truth = the lab procedure's equations):
  measured_dps = (true_dps + B(T)) / S(T) + noise, quantized to FS/32768 deg/s;
  temp_c = TEMP_DATA/132.48 + 25.
Noise terms (IEEE 952): --quantization-deg, --arw-deg-per-sqrt-h, --bias-instability-deg-per-h,
--rrw-deg-per-h-per-sqrt-h, --rate-ramp-deg-per-h2; correlated terms: --gauss-markov; the
sensor's filters on the white noise: --signal-path (none by default: ideal white noise).
All parameters can also come from a TOML file (--config) with the keys rate_hz,
full_scale_dps, temp_noise_c, temp_sensor_offset_c, [noise] (the five terms above),
gauss_markov = [{ sigma_dps = .., tau_c_s = .. }], [signal_path] (aaf_bandwidth_hz,
ui_filter_order, ui_filter_divisor) and [thermal.x|y|z] (sensitivity = [..],
bias_dps = [..], ascending powers of temp_c); flags override the file.
  gyrocal simulate session --out real.csv --duration-s 14400 --rate-hz 100 \\
      --signal-path low-noise --gauss-markov 0.002,60";

/// Simulate gyro logs with known truth: one session, or the lab procedure's whole campaign.
#[derive(Args, Debug)]
#[command(after_help = AFTER_HELP)]
pub struct SimulateArgs {
    #[command(subcommand)]
    pub what: What,
}

#[derive(Subcommand, Debug)]
pub enum What {
    /// One session CSV (seq,time_s,gx_dps,gy_dps,gz_dps,temp_c).
    Session(SessionArgs),
    /// The lab procedure's test plan: static at -16/10/25/40 degC, 13.6 deg/s about each axis at
    /// 25 and 40 degC, plus campaign.toml and truth.json.
    Campaign(CampaignArgs),
}

/// Sensor parameters shared by both forms.
#[derive(Args, Debug, Clone)]
pub struct SensorArgs {
    /// TOML file with sensor parameters (see --help).
    #[arg(long, value_name = "TOML")]
    pub config: Option<PathBuf>,
    /// Random seed: the same seed gives the same files.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output data rate, Hz.
    #[arg(long, value_name = "HZ")]
    pub rate_hz: Option<f64>,
    /// Gyro full scale, +/- deg/s (2000, 1000, 500, 250, 125, 62.5, 31.25, 15.625).
    #[arg(long, value_name = "DPS", visible_alias = "fs-dps", allow_hyphen_values = true, value_parser = crate::units::parse_full_scale_dps)]
    pub full_scale_dps: Option<iim42652::GyroFs>,
    /// Angle quantization Q, deg.
    #[arg(long, value_name = "DEG")]
    pub quantization_deg: Option<f64>,
    /// Angle random walk N, deg/sqrt(h).
    #[arg(long, value_name = "N")]
    pub arw_deg_per_sqrt_h: Option<f64>,
    /// Bias instability B, deg/h.
    #[arg(long, value_name = "B")]
    pub bias_instability_deg_per_h: Option<f64>,
    /// Rate random walk K, deg/h/sqrt(h).
    #[arg(long, value_name = "K")]
    pub rrw_deg_per_h_per_sqrt_h: Option<f64>,
    /// Rate ramp R, deg/h^2.
    #[arg(long, value_name = "R")]
    pub rate_ramp_deg_per_h2: Option<f64>,
    /// Temperature sensor offset from the die temperature, degC (a damaged sensor).
    #[arg(long, value_name = "DEGC", allow_hyphen_values = true)]
    pub temp_offset_c: Option<f64>,
    /// A Gauss-Markov (exponentially correlated) rate term: sigma in deg/s and correlation
    /// time in s, e.g. 0.002,60 (repeatable; replaces the file's terms).
    #[arg(long = "gauss-markov", value_name = "SIGMA_DPS,TAU_C_S", value_parser = parse_gauss_markov)]
    pub gauss_markov: Vec<gyrocal_sim::GaussMarkovParams>,
    /// The IIM-42652 signal path for the white noise: "none", "low-noise" (AAF 258 Hz, UI
    /// filter 2nd order at ODR/4), or AAF_HZ,ORDER,DIVISOR (e.g. 536,3,10; 0 turns a filter off).
    #[arg(long, value_name = "PATH", value_parser = parse_signal_path)]
    pub signal_path: Option<gyrocal_sim::SignalPath>,
}

fn parse_numbers(s: &str, n: usize, what: &str) -> Result<Vec<f64>, String> {
    let v: Vec<f64> = s
        .split(',')
        .map(|x| x.trim().parse::<f64>())
        .collect::<Result<_, _>>()
        .map_err(|_| format!("expected {what}, got '{s}'"))?;
    if v.len() != n {
        return Err(format!("expected {what}, got '{s}'"));
    }
    Ok(v)
}

fn parse_gauss_markov(s: &str) -> Result<gyrocal_sim::GaussMarkovParams, String> {
    let v = parse_numbers(s, 2, "SIGMA_DPS,TAU_C_S such as 0.002,60")?;
    let g = gyrocal_sim::GaussMarkovParams {
        sigma_dps: v[0],
        tau_c_s: v[1],
    };
    g.validate().map_err(|e| e.to_string())?;
    Ok(g)
}

fn parse_signal_path(s: &str) -> Result<gyrocal_sim::SignalPath, String> {
    let p = match s {
        "none" => gyrocal_sim::SignalPath::default(),
        "low-noise" => gyrocal_sim::SignalPath::LOW_NOISE,
        _ => {
            let v = parse_numbers(
                s,
                3,
                "none, low-noise or AAF_HZ,ORDER,DIVISOR such as 536,3,10",
            )?;
            if v[1].fract() != 0.0 || !(0.0..=3.0).contains(&v[1]) {
                return Err(format!(
                    "the UI filter order must be 0, 1, 2 or 3, got {}",
                    v[1]
                ));
            }
            gyrocal_sim::SignalPath {
                aaf_bandwidth_hz: v[0],
                ui_filter_order: v[1] as u8,
                ui_filter_divisor: v[2],
            }
        }
    };
    p.validate().map_err(|e| e.to_string())?;
    Ok(p)
}

impl SensorArgs {
    pub fn config(&self) -> Result<SensorConfig> {
        let mut c = match &self.config {
            Some(p) => {
                let text = std::fs::read_to_string(p)
                    .with_context(|| format!("{}: cannot read", p.display()))?;
                SensorConfig::from_toml(&text)
                    .map_err(|e| anyhow::anyhow!("{}: {e}", p.display()))?
            }
            None => SensorConfig::default(),
        };
        let n = &mut c.noise;
        let set = |dst: &mut f64, v: Option<f64>| {
            if let Some(v) = v {
                *dst = v;
            }
        };
        set(&mut c.rate_hz, self.rate_hz);
        set(
            &mut c.full_scale_dps,
            self.full_scale_dps.map(|fs| f64::from(fs.dps())),
        );
        set(&mut n.quantization_deg, self.quantization_deg);
        set(&mut n.arw_deg_per_sqrt_h, self.arw_deg_per_sqrt_h);
        set(
            &mut n.bias_instability_deg_per_h,
            self.bias_instability_deg_per_h,
        );
        set(
            &mut n.rrw_deg_per_h_per_sqrt_h,
            self.rrw_deg_per_h_per_sqrt_h,
        );
        set(&mut n.rate_ramp_deg_per_h2, self.rate_ramp_deg_per_h2);
        set(&mut c.temp_sensor_offset_c, self.temp_offset_c);
        if !self.gauss_markov.is_empty() {
            c.gauss_markov = self.gauss_markov.clone();
        }
        if let Some(p) = self.signal_path {
            c.signal_path = p;
        }
        c.validate().map_err(|e| anyhow::anyhow!("{e}"))?;
        Ok(c)
    }
}

#[derive(Args, Debug)]
pub struct SessionArgs {
    /// Output session CSV.
    #[arg(long, value_name = "FILE.csv")]
    pub out: PathBuf,
    #[command(flatten)]
    pub sensor: SensorArgs,
    /// Number of samples.
    #[arg(long, conflicts_with = "duration_s", allow_hyphen_values = true, value_parser = crate::units::parse_session_samples)]
    pub samples: Option<usize>,
    /// Duration, s (default 1200 samples).
    #[arg(long, value_name = "S", visible_alias = "duration", allow_hyphen_values = true, value_parser = crate::units::parse_positive_s)]
    pub duration_s: Option<f64>,
    /// Constant die temperature, degC (default 25).
    #[arg(long, value_name = "DEGC", allow_hyphen_values = true, value_parser = crate::units::parse_operating_temp_c)]
    pub temp_c: Option<f64>,
    /// Temperature at the end, degC: a linear drift from --temp-c.
    #[arg(long, value_name = "DEGC", allow_hyphen_values = true, value_parser = crate::units::parse_operating_temp_c)]
    pub temp_end_c: Option<f64>,
    /// With --temp-end-c: approach it exponentially with this time constant, s (warm-up).
    #[arg(long, value_name = "S", requires = "temp_end_c", allow_hyphen_values = true, value_parser = crate::units::parse_positive_s)]
    pub warmup_tau_s: Option<f64>,
    /// Rotation platform axis (x, y or z); static without it.
    #[arg(long, value_name = "AXIS", requires = "rate_dps", value_parser = ["x", "y", "z"])]
    pub rotate: Option<String>,
    /// Platform rate, deg/s.
    #[arg(
        long,
        value_name = "DPS",
        allow_hyphen_values = true,
        requires = "rotate"
    )]
    pub rate_dps: Option<f64>,
    /// Also write the truth (parameters, true rate and temperatures) as JSON.
    #[arg(long, value_name = "PATH")]
    pub truth: Option<PathBuf>,
}

#[derive(Args, Debug)]
pub struct CampaignArgs {
    /// Output directory.
    #[arg(long, value_name = "DIR")]
    pub out: PathBuf,
    #[command(flatten)]
    pub sensor: SensorArgs,
    /// Samples per session (the lab procedure asks for at least 1000).
    #[arg(long, default_value_t = 1200, allow_hyphen_values = true, value_parser = crate::units::parse_session_samples)]
    pub samples: usize,
    /// Also write 4 verification sessions (other rates and temperatures, `verify = true`:
    /// left out of the fit, checked in the report).
    #[arg(long)]
    pub verify: bool,
}

pub fn run(a: SimulateArgs) -> Result<()> {
    match a.what {
        What::Session(s) => run_session(s),
        What::Campaign(c) => run_campaign(c),
    }
}

fn run_session(a: SessionArgs) -> Result<()> {
    let cfg = a.sensor.config()?;
    let samples = match (a.samples, a.duration_s) {
        (Some(n), _) => n,
        (None, Some(d)) => (d * cfg.rate_hz).round() as usize,
        (None, None) => 1200,
    };
    if samples < 2 {
        bail!("a session needs at least 2 samples, got {samples}");
    }
    let t0 = a.temp_c.unwrap_or(25.0);
    let temp = match (a.temp_end_c, a.warmup_tau_s) {
        (None, _) => TempProfile::Constant { temp_c: t0 },
        (Some(end), None) => TempProfile::Drift {
            start_c: t0,
            end_c: end,
        },
        (Some(end), Some(tau)) => TempProfile::WarmUp {
            start_c: t0,
            end_c: end,
            time_constant_s: tau,
        },
    };
    let motion = match (&a.rotate, a.rate_dps) {
        (Some(axis), Some(rate)) => {
            let Some(i) = AXES.iter().position(|n| n.eq_ignore_ascii_case(axis)) else {
                bail!("--rotate must be x, y or z, got '{axis}'");
            };
            if !rate.is_finite() || rate.abs() >= cfg.full_scale_dps {
                bail!(
                    "--rate-dps {rate} must be finite and within the full scale +/-{} deg/s",
                    cfg.full_scale_dps
                );
            }
            Motion::Rotation {
                axis: i,
                rate_dps: rate,
            }
        }
        _ => Motion::Static,
    };
    let spec = SessionSpec {
        file: a
            .out
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_default(),
        samples,
        temp,
        motion,
        verify: false,
    };
    let log = simulate_session(&cfg, &spec, &mut Rng::new(a.sensor.seed));
    let meta = vec![
        format!(
            "gyrocal {} simulate session, seed {}",
            env!("CARGO_PKG_VERSION"),
            a.sensor.seed
        ),
        format!("{}, {}", spec.motion, spec.temp),
        format!(
            "rate_hz {} full_scale_dps {}, noise: {}{}{}",
            cfg.rate_hz,
            cfg.full_scale_dps,
            cfg.noise,
            cfg.gauss_markov
                .iter()
                .map(|g| format!(", Gauss-Markov {} deg/s {} s", g.sigma_dps, g.tau_c_s))
                .collect::<String>(),
            if cfg.signal_path.is_active() {
                format!(
                    ", signal path AAF {} Hz, UI filter order {} at ODR/{}",
                    cfg.signal_path.aaf_bandwidth_hz,
                    cfg.signal_path.ui_filter_order,
                    cfg.signal_path.ui_filter_divisor
                )
            } else {
                String::new()
            }
        ),
    ];
    log.save(&a.out, &meta)
        .with_context(|| format!("{}: cannot write", a.out.display()))?;
    for (ax, &n) in AXES.iter().zip(&log.saturated) {
        if n > 0 {
            eprintln!(
                "gyrocal: warning: {n} {ax} samples saturated at +/-{} deg/s",
                cfg.full_scale_dps
            );
        }
    }
    if let Some(t) = &a.truth {
        let truth = serde_json::json!({
            "format": "gyrocal-sim-truth/1",
            "seed": a.sensor.seed,
            "sensor": cfg,
            "session": spec,
            "true_rate_dps": log.true_rate_dps,
            "allan_minimum_tau_s": cfg.noise.arw_rrw_minimum_tau_s(),
            "output_arw_deg_per_sqrt_h": cfg.output_arw_deg_per_sqrt_h(),
        });
        std::fs::write(t, serde_json::to_string_pretty(&truth)? + "\n")
            .with_context(|| format!("{}: cannot write", t.display()))?;
    }
    eprintln!(
        "gyrocal: wrote {} ({} samples at {} Hz, {:.1} s)",
        a.out.display(),
        samples,
        cfg.rate_hz,
        samples as f64 / cfg.rate_hz
    );
    Ok(())
}

fn run_campaign(a: CampaignArgs) -> Result<()> {
    let cfg = a.sensor.config()?;
    let mut rng = Rng::new(a.sensor.seed ^ 0xC0FFEE);
    let mut specs = lab_campaign(a.samples, &mut rng);
    if a.verify {
        specs.extend(gyrocal_sim::verification_sessions(a.samples));
    }
    let truth = write_campaign(
        &a.out,
        &cfg,
        &specs,
        a.sensor.seed,
        env!("CARGO_PKG_VERSION"),
    )
    .with_context(|| format!("{}: cannot write the campaign", a.out.display()))?;
    eprintln!(
        "gyrocal: wrote {} sessions, campaign.toml and truth.json to {}",
        truth.sessions.len(),
        a.out.display()
    );
    Ok(())
}
