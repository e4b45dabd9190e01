//! # gyrocal-sim — a gyro close to the IIM-42652, with known truth
//!
//! Every later feature (noise terms, calibration fit, report) is tested against logs whose
//! true parameters are known. Per axis and per sample:
//!
//! `measured_dps = (true_dps + B(T)) / S(T) + noise_dps`, then quantized by the 16-bit ADC
//! at the full scale (`32768 / FS` LSB per deg/s);
//! `temp_c = TEMP_DATA / 132.48 + 25` with `TEMP_DATA = round((T + offset + noise − 25)·132.48)`.
//!
//! `S(T)` and `B(T)` are the calibration model of [`gyrocal_model`] (so `S·measured − B`
//! recovers the true rate), by default the lab procedure's equations (§3.2 tables). Noise is the
//! IEEE-952 set of [`noise`]; temperature follows a [`TempProfile`]; the platform a
//! [`Motion`].
#![deny(missing_docs)]

pub mod noise;
pub mod powerlaw;
pub mod rng;

use gyrocal_io::campaign::{CampaignKeys, SessionKeys, TruthKeys};
use gyrocal_model::{AxisCal, Poly};
pub use noise::{
    gauss_markov_avar, generator_avar, GaussMarkovParams, NoiseGen, NoiseParams, SignalPath,
};
pub use powerlaw::{kasdin_power_law, voss_pink, KasdinTheory};
pub use rng::Rng;
use serde::{Deserialize, Serialize};
use std::io::Write;
use std::path::Path;

/// Why a simulator configuration is refused.
#[derive(Clone, Debug, PartialEq)]
pub enum ConfigError {
    /// The TOML does not parse or has an unknown key (the parser's message names the line
    /// and column).
    Toml(String),
    /// A parameter outside its range (the message names it and the range).
    Parameter(String),
    /// A thermal-truth polynomial the calibration model refuses: which one, and why.
    Polynomial {
        /// Its key, e.g. `thermal.x.bias_dps`.
        which: String,
        /// What is wrong with it.
        message: String,
    },
}

impl ConfigError {
    /// The same error, its key placed under `prefix` (`bias_dps` as `thermal.x.bias_dps`).
    fn within(self, prefix: &str) -> ConfigError {
        match self {
            ConfigError::Polynomial { which, message } => ConfigError::Polynomial {
                which: format!("{prefix}.{which}"),
                message,
            },
            e => e,
        }
    }
}

impl std::fmt::Display for ConfigError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            ConfigError::Toml(m) | ConfigError::Parameter(m) => f.write_str(m),
            ConfigError::Polynomial { which, message } => write!(f, "{which}: {message}"),
        }
    }
}

impl std::error::Error for ConfigError {}

use iim42652::{GYRO_FULL_SCALES_DPS, TEMP_LSB_PER_C_F64 as TEMP_LSB_PER_C};

/// Axis names in order.
pub const AXES: [&str; 3] = ["x", "y", "z"];

/// Polynomials of one axis in ascending powers of °C (TOML/JSON form).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct AxisPolys {
    /// S(T), dimensionless.
    pub sensitivity: Vec<f64>,
    /// B(T), deg/s.
    pub bias_dps: Vec<f64>,
}

impl AxisPolys {
    /// As the shared model type.
    pub fn to_model(&self) -> Result<AxisCal, ConfigError> {
        let poly = |which: &str, c: &[f64]| {
            Poly::new(c).map_err(|e| ConfigError::Polynomial {
                which: which.into(),
                message: e.to_string(),
            })
        };
        Ok(AxisCal {
            sensitivity: poly("sensitivity", &self.sensitivity)?,
            bias_dps: poly("bias_dps", &self.bias_dps)?,
            cross: [0.0; 3],
        })
    }
}

/// The thermal truth per axis.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Thermal {
    /// x axis.
    pub x: AxisPolys,
    /// y axis.
    pub y: AxisPolys,
    /// z axis.
    pub z: AxisPolys,
}

impl Default for Thermal {
    /// The lab procedure's equations (§3.2): `X_sens = −0.0009231·T + 1.05`, `Bias_x = 0.01388·T −
    /// 0.1716`, and so on for Y and Z.
    fn default() -> Self {
        Self {
            x: AxisPolys {
                sensitivity: vec![1.05, -0.0009231],
                bias_dps: vec![-0.1716, 0.01388],
            },
            y: AxisPolys {
                sensitivity: vec![1.099, -0.0029],
                bias_dps: vec![-0.03862, 0.0005596],
            },
            z: AxisPolys {
                sensitivity: vec![1.093, 0.002056],
                bias_dps: vec![0.2535, 0.003362],
            },
        }
    }
}

impl Thermal {
    /// x, y, z as model axes.
    pub fn to_model(&self) -> Result<[AxisCal; 3], ConfigError> {
        Ok([
            self.x.to_model().map_err(|e| e.within("thermal.x"))?,
            self.y.to_model().map_err(|e| e.within("thermal.y"))?,
            self.z.to_model().map_err(|e| e.within("thermal.z"))?,
        ])
    }
}

/// The simulated sensor.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SensorConfig {
    /// Output data rate, Hz (the lab procedure logs at 10 Hz).
    pub rate_hz: f64,
    /// Gyro full scale, ±deg/s: one of [`iim42652::GYRO_FULL_SCALES_DPS`].
    pub full_scale_dps: f64,
    /// Noise terms, the same for the three axes.
    pub noise: NoiseParams,
    /// Gauss–Markov (exponentially correlated) rate terms, the same for the three axes.
    pub gauss_markov: Vec<GaussMarkovParams>,
    /// The digital filters the white noise passes through (none by default).
    pub signal_path: SignalPath,
    /// Bias and sensitivity against temperature.
    pub thermal: Thermal,
    /// White noise of the temperature reading, °C (1σ).
    pub temp_noise_c: f64,
    /// Offset of the temperature sensor from the true die temperature, °C (the lab procedure's §5:
    /// a sensor damaged by soldering).
    pub temp_sensor_offset_c: f64,
    /// Cross-axis coupling E (misalignment): the sensor sees `(I + E)·true`; row i, column j
    /// is the fraction of the true rate about j that axis i senses. Diagonal ignored.
    pub cross_axis: [[f64; 3]; 3],
}

impl Default for SensorConfig {
    fn default() -> Self {
        Self {
            rate_hz: 10.0,
            full_scale_dps: 250.0,
            noise: NoiseParams::default(),
            gauss_markov: Vec::new(),
            signal_path: SignalPath::default(),
            thermal: Thermal::default(),
            temp_noise_c: 0.05,
            temp_sensor_offset_c: 0.0,
            cross_axis: [[0.0; 3]; 3],
        }
    }
}

impl SensorConfig {
    /// Checks every parameter; the message names the one at fault.
    pub fn validate(&self) -> Result<(), ConfigError> {
        if !(self.rate_hz.is_finite() && self.rate_hz > 0.0 && self.rate_hz <= 32_000.0) {
            return Err(ConfigError::Parameter(format!(
                "rate_hz must be in (0, 32000] Hz, got {}",
                self.rate_hz
            )));
        }
        if !GYRO_FULL_SCALES_DPS.contains(&self.full_scale_dps) {
            return Err(ConfigError::Parameter(format!(
                "full_scale_dps must be one of {GYRO_FULL_SCALES_DPS:?} (IIM-42652 GYRO_FS_SEL), got {}",
                self.full_scale_dps
            )));
        }
        self.noise.validate()?;
        for g in &self.gauss_markov {
            g.validate()?;
        }
        self.signal_path.validate()?;
        self.thermal.to_model()?;
        for (name, v) in [
            ("temp_noise_c", self.temp_noise_c),
            ("temp_sensor_offset_c", self.temp_sensor_offset_c),
        ] {
            if !v.is_finite() {
                return Err(ConfigError::Parameter(format!(
                    "{name} must be finite, got {v}"
                )));
            }
        }
        if self
            .cross_axis
            .iter()
            .flatten()
            .any(|v| !v.is_finite() || v.abs() > 0.2)
        {
            return Err(ConfigError::Parameter(
                "cross_axis coefficients must be finite and within +/-0.2".into(),
            ));
        }
        if self.temp_noise_c < 0.0 {
            return Err(ConfigError::Parameter("temp_noise_c must be >= 0".into()));
        }
        Ok(())
    }

    /// One gyro LSB, deg/s.
    pub fn lsb_dps(&self) -> f64 {
        self.full_scale_dps / 32768.0
    }

    /// The angle random walk the output carries at long τ, deg/√h: the white noise times
    /// the signal path's aliasing gain ([`SignalPath::white_gain`]) plus the rounding to
    /// one LSB, `LSB²/12` per sample (white where the noise spans several LSB):
    /// `N_out² = g·N² + LSB²/(12·f_s)`.
    pub fn output_arw_deg_per_sqrt_h(&self) -> f64 {
        let n = self.noise.si().n_deg_per_sqrt_s;
        let lsb = self.lsb_dps();
        (self.signal_path.white_gain(self.rate_hz) * n * n + lsb * lsb / (12.0 * self.rate_hz))
            .sqrt()
            * 60.0
    }

    /// Parses a TOML configuration (all keys optional; defaults as [`Default`]).
    pub fn from_toml(text: &str) -> Result<Self, ConfigError> {
        let c: SensorConfig = toml::from_str(text).map_err(|e| ConfigError::Toml(e.to_string()))?;
        c.validate()?;
        Ok(c)
    }
}

/// The die temperature during a session.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum TempProfile {
    /// Settled at `temp_c`.
    Constant {
        /// °C.
        temp_c: f64,
    },
    /// Linear from `start_c` to `end_c` over the session.
    Drift {
        /// °C at the start.
        start_c: f64,
        /// °C at the end.
        end_c: f64,
    },
    /// Self-heating or thermal lag: `end + (start − end)·e^{−t/τ}`.
    WarmUp {
        /// °C at the start.
        start_c: f64,
        /// °C approached.
        end_c: f64,
        /// Time constant τ, s.
        time_constant_s: f64,
    },
}

impl TempProfile {
    /// True temperature at `t_s` into a session of `duration_s`, °C.
    pub fn at(&self, t_s: f64, duration_s: f64) -> f64 {
        match *self {
            TempProfile::Constant { temp_c } => temp_c,
            TempProfile::Drift { start_c, end_c } => {
                start_c + (end_c - start_c) * (t_s / duration_s.max(f64::MIN_POSITIVE))
            }
            TempProfile::WarmUp {
                start_c,
                end_c,
                time_constant_s,
            } => end_c + (start_c - end_c) * (-t_s / time_constant_s).exp(),
        }
    }
}

impl std::fmt::Display for TempProfile {
    /// For CSV comments and messages: `settled at 25.00 degC`, `drifting 25.27 -> 25.46
    /// degC`, `warming up 20.00 -> 25.00 degC (time constant 600 s)`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            TempProfile::Constant { temp_c } => write!(f, "settled at {temp_c:.2} degC"),
            TempProfile::Drift { start_c, end_c } => {
                write!(f, "drifting {start_c:.2} -> {end_c:.2} degC")
            }
            TempProfile::WarmUp {
                start_c,
                end_c,
                time_constant_s,
            } => write!(
                f,
                "warming up {start_c:.2} -> {end_c:.2} degC (time constant {time_constant_s} s)"
            ),
        }
    }
}

/// What the rotation platform does.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
pub enum Motion {
    /// At rest (Earth rate neglected: 0.004 deg/s, below the lab procedure's resolution).
    Static,
    /// Constant rate about one axis.
    Rotation {
        /// 0 = x, 1 = y, 2 = z.
        axis: usize,
        /// deg/s.
        rate_dps: f64,
    },
}

impl std::fmt::Display for Motion {
    /// For CSV comments and messages: `static`, `rotating 13.6 deg/s about x`.
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match *self {
            Motion::Static => f.write_str("static"),
            Motion::Rotation { axis, rate_dps } => write!(
                f,
                "rotating {rate_dps} deg/s about {}",
                AXES.get(axis).copied().unwrap_or("?")
            ),
        }
    }
}

impl Motion {
    /// True rate per axis, deg/s.
    pub fn true_rate_dps(&self) -> [f64; 3] {
        match *self {
            Motion::Static => [0.0; 3],
            Motion::Rotation { axis, rate_dps } => {
                let mut r = [0.0; 3];
                r[axis.min(2)] = rate_dps;
                r
            }
        }
    }
}

/// One session to simulate.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SessionSpec {
    /// File name inside a campaign directory.
    pub file: String,
    /// Number of samples.
    pub samples: usize,
    /// Die temperature.
    pub temp: TempProfile,
    /// Platform.
    pub motion: Motion,
    /// A verification session: in the manifest with `verify = true`, so the fit leaves it
    /// out and the report checks the calibration on it.
    #[serde(default)]
    pub verify: bool,
}

/// A simulated session: what the sensor reports, and the truth behind it.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionLog {
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Measured rate per axis, deg/s (ADC-quantized).
    pub rate_dps: [Vec<f64>; 3],
    /// Raw gyro counts per axis.
    pub raw: [Vec<i16>; 3],
    /// Temperature reported by the sensor, °C (quantized to 1/132.48 °C).
    pub temp_c: Vec<f64>,
    /// Raw TEMP_DATA counts.
    pub raw_temp: Vec<i16>,
    /// True die temperature, °C.
    pub true_temp_c: Vec<f64>,
    /// True rate per axis, deg/s.
    pub true_rate_dps: [f64; 3],
    /// Samples where the ADC saturated, per axis.
    pub saturated: [usize; 3],
}

/// Rounds to the nearest count of a 16-bit register, saturating at its limits.
pub fn quantize_i16(v: f64) -> i16 {
    v.round().clamp(-32768.0, 32767.0) as i16
}

/// Simulates one session. `rng` seeds three independent axis streams and the thermometer.
pub fn simulate_session(cfg: &SensorConfig, spec: &SessionSpec, rng: &mut Rng) -> SessionLog {
    let n = spec.samples;
    let tau0 = 1.0 / cfg.rate_hz;
    let duration_s = n as f64 * tau0;
    let thermal =
        cfg.thermal
            .to_model()
            .unwrap_or([AxisCal::IDENTITY, AxisCal::IDENTITY, AxisCal::IDENTITY]);
    let mut gens: Vec<NoiseGen> = (0..3)
        .map(|a| {
            NoiseGen::with_sensor(
                &cfg.noise,
                &cfg.gauss_markov,
                &cfg.signal_path,
                cfg.rate_hz,
                duration_s,
                rng.fork(a as u64),
            )
        })
        .collect();
    let mut trng = rng.fork(99);
    let truth = spec.motion.true_rate_dps();
    let counts_per_dps = 32768.0 / cfg.full_scale_dps;
    let mut log = SessionLog {
        rate_hz: cfg.rate_hz,
        rate_dps: [vec![], vec![], vec![]],
        raw: [vec![], vec![], vec![]],
        temp_c: Vec::with_capacity(n),
        raw_temp: Vec::with_capacity(n),
        true_temp_c: Vec::with_capacity(n),
        true_rate_dps: truth,
        saturated: [0; 3],
    };
    for k in 0..n {
        let t_s = k as f64 * tau0;
        let temp = spec.temp.at(t_s, duration_s);
        for a in 0..3 {
            let sensed: f64 = truth[a]
                + (0..3)
                    .filter(|&j| j != a)
                    .map(|j| cfg.cross_axis[a][j] * truth[j])
                    .sum::<f64>();
            let m = thermal[a].predict_measured(sensed, temp) + gens[a].next_dps();
            let c = (m * counts_per_dps).round();
            if !(-32768.0..=32767.0).contains(&c) {
                log.saturated[a] += 1;
            }
            let raw = quantize_i16(c);
            log.raw[a].push(raw);
            log.rate_dps[a].push(f64::from(raw) / counts_per_dps);
        }
        let read = temp + cfg.temp_sensor_offset_c + cfg.temp_noise_c * trng.normal();
        let raw_t = quantize_i16((read - 25.0) * TEMP_LSB_PER_C);
        log.raw_temp.push(raw_t);
        log.temp_c.push(f64::from(raw_t) / TEMP_LSB_PER_C + 25.0);
        log.true_temp_c.push(temp);
    }
    log
}

impl SessionLog {
    /// Number of samples.
    pub fn len(&self) -> usize {
        self.temp_c.len()
    }

    /// Whether the log has no sample.
    pub fn is_empty(&self) -> bool {
        self.temp_c.is_empty()
    }

    /// Writes the session CSV contract ([`gyrocal_io::SessionFormat::contract`]): `#`
    /// metadata lines, then `seq,time_s,gx_dps,gy_dps,gz_dps,temp_c`.
    pub fn write_csv<W: Write>(&self, w: W, metadata: &[String]) -> std::io::Result<W> {
        let format = gyrocal_io::SessionFormat::contract(gyrocal_io::time_decimals(self.rate_hz));
        let mut out = gyrocal_io::SessionWriter::new(w, format, metadata)?;
        for k in 0..self.len() {
            let rates = [
                self.rate_dps[0][k],
                self.rate_dps[1][k],
                self.rate_dps[2][k],
            ];
            out.row(
                k as u64,
                k as f64 / self.rate_hz,
                &rates,
                Some(self.temp_c[k]),
            )?;
        }
        out.finish()
    }

    /// Writes the CSV to `path`, creating the folders above it that do not exist yet.
    pub fn save(&self, path: &Path, metadata: &[String]) -> std::io::Result<()> {
        self.write_csv(gyrocal_io::create_file(path)?, metadata)?;
        Ok(())
    }
}

/// The lab procedure's test plan (§3.2): static at −16, 10, 25 and 40 °C; 13.6 deg/s about each
/// axis at 25 and 40 °C; `samples` each (the lab procedure asks for at least 1000). Each session's
/// die temperature sits a little off its nominal set-point and drifts slightly, as a
/// freezer or a lamp would; `rng` picks those offsets.
pub fn lab_campaign(samples: usize, rng: &mut Rng) -> Vec<SessionSpec> {
    let mut specs = Vec::new();
    let temp = |nominal: f64, rng: &mut Rng| {
        let start = nominal + (rng.uniform() - 0.5);
        TempProfile::Drift {
            start_c: start,
            end_c: start + 0.4 * (rng.uniform() - 0.5),
        }
    };
    for nominal in [-16.0, 10.0, 25.0, 40.0] {
        specs.push(SessionSpec {
            file: format!("static_{}c.csv", fmt_temp(nominal)),
            samples,
            temp: temp(nominal, rng),
            motion: Motion::Static,
            verify: false,
        });
    }
    for nominal in [25.0, 40.0] {
        for (axis, axis_name) in AXES.iter().enumerate() {
            specs.push(SessionSpec {
                file: format!("rot_{axis_name}_13.6dps_{}c.csv", fmt_temp(nominal)),
                samples,
                temp: temp(nominal, rng),
                motion: Motion::Rotation {
                    axis,
                    rate_dps: 13.6,
                },
                verify: false,
            });
        }
    }
    specs
}

/// Verification sessions beyond the lab procedure's plan, left out of the fit (`verify = true`):
/// rotations at other rates and temperatures (5 deg/s about x at 18 °C, −30 deg/s about y at
/// 32 °C, 60 deg/s about z at 0 °C) and a static session at 33 °C — the lab procedure's "different
/// velocities" check of the calibrated, averaged output.
pub fn verification_sessions(samples: usize) -> Vec<SessionSpec> {
    let rot = |axis: usize, rate: f64, t: f64, name: &str| SessionSpec {
        file: name.to_string(),
        samples,
        temp: TempProfile::Constant { temp_c: t },
        motion: Motion::Rotation {
            axis,
            rate_dps: rate,
        },
        verify: true,
    };
    vec![
        rot(0, 5.0, 18.0, "verify_rot_x_5dps_18c.csv"),
        rot(1, -30.0, 32.0, "verify_rot_y_m30dps_32c.csv"),
        rot(2, 60.0, 0.0, "verify_rot_z_60dps_0c.csv"),
        SessionSpec {
            file: "verify_static_33c.csv".into(),
            samples,
            temp: TempProfile::Constant { temp_c: 33.0 },
            motion: Motion::Static,
            verify: true,
        },
    ]
}

fn fmt_temp(t: f64) -> String {
    if t < 0.0 {
        format!("m{}", -t)
    } else {
        format!("{t}")
    }
}

/// What `truth.json` records for one session.
#[derive(Clone, Debug, Serialize)]
pub struct SessionTruth {
    /// File name.
    pub file: String,
    /// The spec it was simulated from.
    pub spec: SessionSpec,
    /// True rate per axis, deg/s.
    pub true_rate_dps: [f64; 3],
    /// Mean true die temperature, °C.
    pub mean_true_temp_c: f64,
    /// Mean reported temperature, °C.
    pub mean_reported_temp_c: f64,
}

/// Everything a campaign was simulated from.
#[derive(Clone, Debug, Serialize)]
pub struct CampaignTruth {
    /// Format tag.
    pub format: &'static str,
    /// `--seed`.
    pub seed: u64,
    /// The sensor.
    pub sensor: SensorConfig,
    /// `σ(τ)` minimum of white + rate random walk, √3·N/K, s.
    pub allan_minimum_tau_s: Option<f64>,
    /// Per session.
    pub sessions: Vec<SessionTruth>,
}

/// Writes a campaign: each session's CSV, `campaign.toml` (the calibration manifest) and
/// `truth.json`. Returns the truth.
pub fn write_campaign(
    dir: &Path,
    cfg: &SensorConfig,
    specs: &[SessionSpec],
    seed: u64,
    version: &str,
) -> std::io::Result<CampaignTruth> {
    std::fs::create_dir_all(dir)?;
    let mut rng = Rng::new(seed);
    let mut truth = CampaignTruth {
        format: "gyrocal-sim-truth/1",
        seed,
        sensor: cfg.clone(),
        allan_minimum_tau_s: cfg.noise.arw_rrw_minimum_tau_s(),
        sessions: Vec::new(),
    };
    let mut manifest = CampaignKeys {
        sensor: Some(format!(
            "simulated IIM-42652 (gyrocal simulate, seed {seed})"
        )),
        ..CampaignKeys::default()
    };
    for (i, spec) in specs.iter().enumerate() {
        let log = simulate_session(cfg, spec, &mut rng.fork(1000 + i as u64));
        let mean = |v: &[f64]| v.iter().sum::<f64>() / v.len().max(1) as f64;
        let mean_true = mean(&log.true_temp_c);
        let meta = vec![
            format!("gyrocal {version} simulate campaign, seed {seed}"),
            format!("session {}: {}, {}", spec.file, spec.motion, spec.temp),
            format!(
                "rate_hz {} full_scale_dps {}",
                cfg.rate_hz, cfg.full_scale_dps
            ),
        ];
        log.save(&dir.join(&spec.file), &meta)?;
        let r = log.true_rate_dps;
        manifest.session.push(SessionKeys {
            file: spec.file.clone(),
            truth: TruthKeys {
                true_rate_dps: Some(r.to_vec()),
                ..TruthKeys::default()
            },
            // an external thermometer reads to 0.01 degC
            ref_temp_c: Some((mean_true * 100.0).round() / 100.0),
            verify: spec.verify,
            ..SessionKeys::default()
        });
        truth.sessions.push(SessionTruth {
            file: spec.file.clone(),
            spec: spec.clone(),
            true_rate_dps: r,
            mean_true_temp_c: mean_true,
            mean_reported_temp_c: mean(&log.temp_c),
        });
    }
    let manifest = toml::to_string(&manifest).map_err(std::io::Error::other)?;
    std::fs::write(
        dir.join("campaign.toml"),
        format!(
            "# Calibration campaign simulated by gyrocal {version} (seed {seed}).\n\
             # The lab procedure's test plan: static at four temperatures, 13.6 deg/s about each axis at two.\n\
             {manifest}"
        ),
    )?;
    let json = serde_json::to_string_pretty(&truth).map_err(std::io::Error::other)?;
    std::fs::write(dir.join("truth.json"), json + "\n")?;
    Ok(truth)
}
