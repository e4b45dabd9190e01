//! The campaign manifest (TOML) and loading its sessions.
//!
//! ```toml
//! sensor = "IIM-42652 SN 0042"          # optional metadata
//! [[session]]
//! file = "static_25c.csv"                # relative to the manifest; session CSV contract
//! true_rate_dps = [0.0, 0.0, 0.0]        # platform truth per axis (x, y, z)
//! ref_temp_c = 25.0                      # optional: an external thermometer's reading
//! verify = false                         # optional: true keeps it out of the fit (a check)
//!
//! [[session]]                            # a hand turn: the angle is known, the rate is not
//! file = "turn_x.csv"
//! true_angle_deg = [360.0, 0.0, 0.0]
//! angle_uncertainty_deg = 1.0            # optional: how well the turn's end was hit
//!
//! [[session]]                            # one file, cut into static and turned segments
//! file = "ferraris.csv"                  # rows: data rows, 0-based, end exclusive
//! rate_unit = "counts"                   # dps (default), rad/s, mrad/s or counts
//! counts_per_dps = 16.4
//! columns = ["gyr_x", "gyr_y", "gyr_z"]  # the x, y, z rate columns
//! rate_hz = 204.8                        # needed when the file has no time_s column
//! segments = [
//!   { rows = [0, 1061], true_rate_dps = [0.0, 0.0, 0.0] },
//!   { rows = [2089, 3394], true_angle_deg = [360.0, 0.0, 0.0] },
//! ]
//! ```
//!
//! `rate_unit`, `counts_per_dps`, `columns`, `temp_column`, `time_column` and `rate_hz` may
//! also be given at the top of the manifest, for every session. A static session whose
//! temperature spans [`RAMP_SPAN_C`] or more is a temperature ramp: it is cut into
//! temperature bins of [`RAMP_BIN_C`], each a fit unit of its own, so that one warm-up log
//! can be cross-validated by temperature band.

pub use crate::error::CalError;
use crate::error::{manifest, session};
use gyrocal_io::campaign::{CampaignKeys, ReadKeys, TruthKeys};
pub use gyrocal_io::RateUnit;
use gyrocal_io::{read, ReadOptions};
use std::path::{Path, PathBuf};

/// A static session whose temperature spans this much, °C (see `temp_span_c`), is a
/// temperature ramp and is cut into bins.
pub const RAMP_SPAN_C: f64 = 3.0;

/// Width of a ramp's temperature bins, °C: a bin ends where the temperature has moved this
/// far from the bin's first sample.
pub const RAMP_BIN_C: f64 = 0.5;

/// Fewest samples in a ramp bin; a shorter bin joins the next one.
pub const RAMP_MIN_BIN_SAMPLES: usize = 20;

/// The windows a thermal-hysteresis term is tried with, s: the [`gyrocal_model::TempRate`]
/// over 1, 3, 10, 30 and 90 minutes (the thermal time constants of a board in a chamber).
pub const RATE_WINDOWS_S: [f64; 5] = [60.0, 180.0, 600.0, 1800.0, 5400.0];

/// What the platform did during a session or segment.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Truth {
    /// A known constant rate per axis, deg/s (zeros: static).
    Rate([f64; 3]),
    /// A turn by a known angle per axis, deg, at whatever rate; the angle is known to
    /// `uncertainty_deg` (one standard deviation).
    Angle {
        /// Angle turned about x, y, z, deg (right-hand rule about the sensor's axes).
        deg: [f64; 3],
        /// Standard uncertainty of the angle, deg.
        uncertainty_deg: f64,
    },
}

/// A row range of a session file with its truth.
#[derive(Clone, Debug, PartialEq)]
pub struct Segment {
    /// Data rows `[start, end)`, 0-based over the data rows; `None`: the whole file.
    pub rows: Option<[usize; 2]>,
    /// What the platform did.
    pub truth: Truth,
    /// Optional label.
    pub label: Option<String>,
}

/// How to read a session file.
#[derive(Clone, Debug, PartialEq)]
pub struct ReadSpec {
    /// Unit of the rate columns (default: from the names' suffix, else deg/s).
    pub unit: Option<RateUnit>,
    /// The x, y, z rate columns (default `gx_dps, gy_dps, gz_dps`).
    pub columns: Option<[String; 3]>,
    /// Temperature column, °C (default `temp_c`).
    pub temp_column: Option<String>,
    /// Time column, s (default `time_s`).
    pub time_column: Option<String>,
    /// Sample rate, Hz (default: from the time column).
    pub rate_hz: Option<f64>,
}

/// The checked reading keys.
fn read_spec(keys: &ReadKeys) -> Result<ReadSpec, String> {
    let unit = match (&keys.rate_unit, keys.counts_per_dps) {
        (None, None) => None,
        (u, c) => Some(RateUnit::parse(u.as_deref().unwrap_or("dps"), c)?),
    };
    let columns = match &keys.columns {
        None => None,
        Some(c) if c.len() == 3 => Some([c[0].clone(), c[1].clone(), c[2].clone()]),
        Some(c) => {
            return Err(format!(
                "columns must name the x, y and z rate columns, got {} names",
                c.len()
            ))
        }
    };
    if let Some(r) = keys.rate_hz {
        if !(r.is_finite() && r > 0.0) {
            return Err(format!("rate_hz must be a positive number of Hz, got {r}"));
        }
    }
    Ok(ReadSpec {
        unit,
        columns,
        temp_column: keys.temp_column.clone(),
        time_column: keys.time_column.clone(),
        rate_hz: keys.rate_hz,
    })
}

/// The checked truth keys (`None`: none given).
fn truth_of(keys: &TruthKeys) -> Result<Option<Truth>, String> {
    let three = |v: &Vec<f64>, key: &str, unit: &str| -> Result<[f64; 3], String> {
        if v.len() != 3 || v.iter().any(|x| !x.is_finite()) {
            return Err(format!(
                "{key} must be three finite numbers [x, y, z] in {unit}, got {v:?}"
            ));
        }
        Ok([v[0], v[1], v[2]])
    };
    match (&keys.true_rate_dps, &keys.true_angle_deg) {
        (Some(_), Some(_)) => Err(
            "give true_rate_dps (a constant rate) or true_angle_deg (a turn by a known angle), not both"
                .into(),
        ),
        (Some(r), None) => {
            if keys.angle_uncertainty_deg.is_some() {
                return Err("angle_uncertainty_deg goes with true_angle_deg".into());
            }
            Ok(Some(Truth::Rate(three(r, "true_rate_dps", "deg/s")?)))
        }
        (None, Some(a)) => {
            let u = keys.angle_uncertainty_deg.unwrap_or(0.0);
            if !(u.is_finite() && u >= 0.0) {
                return Err(format!(
                    "angle_uncertainty_deg must be a number of deg, 0 or more, got {u}"
                ));
            }
            let deg = three(a, "true_angle_deg", "deg")?;
            if deg.iter().all(|&d| d == 0.0) {
                return Err("true_angle_deg is zero on every axis: a static segment takes true_rate_dps = [0.0, 0.0, 0.0]".into());
            }
            Ok(Some(Truth::Angle {
                deg,
                uncertainty_deg: u,
            }))
        }
        (None, None) => Ok(None),
    }
}

/// One session's entry in the manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct SessionEntry {
    /// `file` as written.
    pub file: String,
    /// Resolved path.
    pub path: PathBuf,
    /// The session's segments: one without rows for a whole-file session.
    pub segments: Vec<Segment>,
    /// External thermometer, °C.
    pub ref_temp_c: Option<f64>,
    /// Optional label.
    pub label: Option<String>,
    /// `verify = true`: left out of the fit, used to check the calibration.
    pub verify: bool,
    /// How to read the file.
    pub read: ReadSpec,
}

/// The parsed manifest.
#[derive(Clone, Debug, PartialEq)]
pub struct Manifest {
    /// Path of the manifest.
    pub path: PathBuf,
    /// `sensor`.
    pub sensor: Option<String>,
    /// `operator`, `date`, `notes` if given.
    pub metadata: Vec<(String, String)>,
    /// Sessions in file order.
    pub sessions: Vec<SessionEntry>,
}

impl Manifest {
    /// Reads and checks a manifest; session paths are resolved against its directory.
    pub fn load(path: &Path) -> Result<Manifest, CalError> {
        let text = std::fs::read_to_string(path).map_err(|e| CalError::Manifest {
            at: path.display().to_string(),
            problem: format!("cannot read the campaign manifest: {e}"),
        })?;
        Self::parse(&text, path)
    }

    /// Parses manifest text; `path` names it in messages and anchors relative files.
    pub fn parse(text: &str, path: &Path) -> Result<Manifest, CalError> {
        let raw: CampaignKeys = toml::from_str(text).map_err(|e| CalError::Manifest {
            at: path.display().to_string(),
            problem: e.to_string().trim_end().to_string(),
        })?;
        let dir = path.parent().unwrap_or(Path::new("."));
        if raw.session.is_empty() {
            return manifest(
                path.display().to_string(),
                "no [[session]] entries: list each session file with its true_rate_dps",
            );
        }
        let mut sessions = Vec::new();
        for (i, s) in raw.session.iter().enumerate() {
            let which = format!("{}: session {} ('{}')", path.display(), i + 1, s.file);
            let read = read_spec(&s.read.or(&raw.read)).or_else(|e| manifest(&which, e))?;
            let whole = truth_of(&s.truth).or_else(|e| manifest(&which, e))?;
            let segments = match (&s.segments, whole) {
                (Some(_), Some(_)) => {
                    return manifest(
                        which,
                        "give the truth per segment, or for the whole session without segments, not both",
                    )
                }
                (None, None) => {
                    return manifest(
                        which,
                        "no true_rate_dps: give the platform rate per axis, e.g. true_rate_dps = [0.0, 0.0, 0.0] for a static session, or true_angle_deg = [360.0, 0.0, 0.0] for a turn by a known angle",
                    )
                }
                (None, Some(t)) => vec![Segment {
                    rows: None,
                    truth: t,
                    label: None,
                }],
                (Some(segs), None) => {
                    if segs.is_empty() {
                        return manifest(which, "segments is empty");
                    }
                    let mut out: Vec<Segment> = Vec::new();
                    for (k, g) in segs.iter().enumerate() {
                        let at = format!("{which}: segment {}", k + 1);
                        let rows = match g.rows[..] {
                            [a, b] if a < b => [a, b],
                            _ => {
                                return manifest(at, format!(
                                    "rows must be [start, end] with start < end (data rows, 0-based, end exclusive), got {:?}",
                                    g.rows
                                ))
                            }
                        };
                        if let Some(o) = out
                            .iter()
                            .position(|p| p.rows.is_some_and(|r| r[0] < rows[1] && rows[0] < r[1]))
                        {
                            return manifest(at, format!(
                                "rows {rows:?} overlap segment {}",
                                o + 1
                            ));
                        }
                        let Some(truth) =
                            truth_of(&g.truth).or_else(|e| manifest(&at, e))?
                        else {
                            return manifest(at, "give true_rate_dps or true_angle_deg");
                        };
                        out.push(Segment {
                            rows: Some(rows),
                            truth,
                            label: g.label.clone(),
                        });
                    }
                    out
                }
            };
            if let Some(r) = s.ref_temp_c {
                if !r.is_finite() {
                    return manifest(which, "ref_temp_c must be a finite number of degC");
                }
            }
            sessions.push(SessionEntry {
                file: s.file.clone(),
                path: dir.join(&s.file),
                segments,
                ref_temp_c: s.ref_temp_c,
                label: s.label.clone(),
                verify: s.verify,
                read,
            });
        }
        let mut metadata = Vec::new();
        for (k, v) in [
            ("operator", &raw.operator),
            ("date", &raw.date),
            ("notes", &raw.notes),
        ] {
            if let Some(v) = v {
                metadata.push((k.to_string(), v.clone()));
            }
        }
        Ok(Manifest {
            path: path.to_path_buf(),
            sensor: raw.sensor,
            metadata,
            sessions,
        })
    }
}

/// Where a fit unit sits on a temperature ramp.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RampBin {
    /// Index of the manifest session the ramp is.
    pub session: usize,
    /// Time of the bin's first sample from the session's start, s.
    pub start_s: f64,
    /// +1 warming, −1 cooling, 0 steady (moved less than half a bin).
    pub direction: i8,
}

/// A fit unit: a session, one of its segments, or a bin of a temperature ramp.
#[derive(Clone, Debug, PartialEq)]
pub struct Session {
    /// Manifest entry of the file.
    pub entry: SessionEntry,
    /// What the platform did.
    pub truth: Truth,
    /// Which part of the file, for messages and tables ("rows 540..1271",
    /// "ramp bin 12.0 .. 12.5 degC"); `None` for a whole file.
    pub part: Option<String>,
    /// Data rows of the file `[start, end)`.
    pub rows: [usize; 2],
    /// Set for the bins of a temperature ramp.
    pub ramp: Option<RampBin>,
    /// Sample rate, Hz.
    pub rate_hz: f64,
    /// Measured rate per axis, deg/s.
    pub rate_dps: [Vec<f64>; 3],
    /// Sensor temperature per sample, °C (zeros when the file has none).
    pub temp_c: Vec<f64>,
    /// The temperature's rate of change per sample, °C/min, for each of [`RATE_WINDOWS_S`]:
    /// [`gyrocal_model::TempRate`] run over the whole file from its first row, as `apply`
    /// and the firmware run it (zeros when the file has no temperature).
    pub temp_rate_c_per_min: Vec<[f64; RATE_WINDOWS_S.len()]>,
    /// Whether the file has a temperature column.
    pub has_temp: bool,
    /// Reader warnings.
    pub warnings: Vec<String>,
}

impl Session {
    /// Samples.
    pub fn len(&self) -> usize {
        self.temp_c.len()
    }

    /// No samples.
    pub fn is_empty(&self) -> bool {
        self.temp_c.is_empty()
    }

    /// The file, with the part of it when it is a segment or a ramp bin.
    pub fn name(&self) -> String {
        part_name(&self.entry.file, self.part.as_deref())
    }

    /// Duration, s.
    pub fn duration_s(&self) -> f64 {
        self.len() as f64 / self.rate_hz
    }

    /// Mean sensor temperature, °C.
    pub fn mean_temp_c(&self) -> f64 {
        mean(&self.temp_c)
    }

    /// The true rate per axis, deg/s: the platform's, or for a turn its mean rate
    /// (angle / duration).
    pub fn true_rate_dps(&self) -> [f64; 3] {
        match self.truth {
            Truth::Rate(r) => r,
            Truth::Angle { deg, .. } => deg.map(|d| d / self.duration_s()),
        }
    }

    /// The turn's true angle per axis, deg, for a known-angle segment.
    pub fn true_angle_deg(&self) -> Option<[f64; 3]> {
        match self.truth {
            Truth::Angle { deg, .. } => Some(deg),
            Truth::Rate(_) => None,
        }
    }

    /// Whether this is a turn by a known angle (only its integral is known).
    pub fn is_turn(&self) -> bool {
        matches!(self.truth, Truth::Angle { .. })
    }

    /// Whether the platform turns about `axis` during the session.
    pub fn rotates_about(&self, axis: usize) -> bool {
        match self.truth {
            Truth::Rate(r) => r[axis] != 0.0,
            Truth::Angle { deg, .. } => deg[axis] != 0.0,
        }
    }

    /// Whether the session rotates about `axis` and about no other axis.
    pub fn rotates_about_only(&self, axis: usize) -> bool {
        (0..3).all(|j| self.rotates_about(j) == (j == axis))
    }

    /// Whether all true rates are zero.
    pub fn is_static(&self) -> bool {
        self.truth == Truth::Rate([0.0; 3])
    }

    /// The measured angle per axis over the session, deg: Σ rate · (1 / rate_hz).
    pub fn measured_angle_deg(&self) -> [f64; 3] {
        [0, 1, 2].map(|a| self.rate_dps[a].iter().sum::<f64>() / self.rate_hz)
    }
}

/// Arithmetic mean (NaN for an empty slice).
pub fn mean(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

/// Sample variance, `Σ (x − mean)² / (n − 1)` (over 1 for a single value).
pub fn variance(v: &[f64]) -> f64 {
    let m = mean(v);
    v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (v.len().max(2) - 1) as f64
}

/// A file with the part of it a fit unit is (`ferraris.csv [rows 540..1271]`).
pub fn part_name(file: &str, part: Option<&str>) -> String {
    match part {
        Some(p) => format!("{file} [{p}]"),
        None => file.to_string(),
    }
}

/// Loads every session of a manifest as fit units: whole files, their segments, and the
/// temperature bins of static ramps.
pub fn load_sessions(m: &Manifest) -> Result<Vec<Session>, CalError> {
    let mut out = Vec::new();
    for (i, e) in m.sessions.iter().enumerate() {
        if !e.path.exists() {
            return session(
                format!("{}: session {}", m.path.display(), i + 1),
                format!(
                    "file '{}' not found (looked for {})",
                    e.file,
                    e.path.display()
                ),
            );
        }
        let columns: Vec<String> = match &e.read.columns {
            Some(c) => c.to_vec(),
            None => gyrocal_io::DEFAULT_RATE_COLUMNS
                .iter()
                .map(|s| s.to_string())
                .collect(),
        };
        // rows lost from a capture are no error: the fit is sample by sample, so the
        // missing samples are left out
        let mut ds = read(
            &e.path,
            &ReadOptions {
                allow_time_gaps: true,
                rate_hz: e.read.rate_hz,
                columns,
                time_column: e.read.time_column.clone(),
                temp_column: e.read.temp_column.clone(),
                rate_unit: e.read.unit,
                ..ReadOptions::default()
            },
        )?;
        // positions of the data rows in the gap-filled series
        let gap = ds.gap_mask();
        let lost = ds.drop_gap_rows();
        if lost > 0 {
            ds.warnings.push(format!(
                "{}: the {lost} samples missing in time gaps are left out of the fit",
                e.path.display()
            ));
        }
        let gaps_before: Vec<usize> = {
            let mut v = Vec::with_capacity(gap.len() - lost + 1);
            let mut run = 0;
            for g in &gap {
                if *g {
                    run += 1;
                } else {
                    v.push(run);
                }
            }
            v.push(run);
            v
        };
        let has_temp = ds.temp_c.is_some();
        let n = ds.series.first().map_or(0, |s| s.values.len());
        let temp = ds.temp_c.clone().unwrap_or_else(|| vec![0.0; n]);
        if let Some(k) = temp.iter().position(|t| !t.is_finite()) {
            return session(
                e.path.display().to_string(),
                format!("the temperature of data row {} is not a number", k + 1),
            );
        }
        let temp_rate = temp_rates(&temp, 1.0 / ds.rate_hz);
        let mut it = ds.series.into_iter().map(|s| s.values);
        let (Some(x), Some(y), Some(z)) = (it.next(), it.next(), it.next()) else {
            return session(
                e.path.display().to_string(),
                "needs the x, y and z rate columns",
            );
        };
        for (k, seg) in e.segments.iter().enumerate() {
            let [a, b] = seg.rows.unwrap_or([0, n]);
            let at = if seg.rows.is_some() {
                format!(
                    "{}: session {} ('{}') segment {}",
                    m.path.display(),
                    i + 1,
                    e.file,
                    k + 1
                )
            } else {
                e.path.display().to_string()
            };
            if b > n {
                return session(
                    at,
                    format!("rows [{a}, {b}) run past the file's {n} data rows"),
                );
            }
            if matches!(seg.truth, Truth::Angle { .. }) && gaps_before[b - 1] != gaps_before[a] {
                return session(at, format!(
                    "{} samples are missing inside rows [{a}, {b}) (time gaps): a turn's angle needs every sample",
                    gaps_before[b - 1] - gaps_before[a]
                ));
            }
            let part = seg.rows.map(|_| {
                let mut p = format!("rows {a}..{b}");
                if let Some(l) = &seg.label {
                    p = format!("{l}, {p}");
                }
                p
            });
            let unit = Session {
                entry: e.clone(),
                truth: seg.truth,
                part,
                rows: [a, b],
                ramp: None,
                rate_hz: ds.rate_hz,
                rate_dps: [x[a..b].to_vec(), y[a..b].to_vec(), z[a..b].to_vec()],
                temp_c: temp[a..b].to_vec(),
                temp_rate_c_per_min: temp_rate[a..b].to_vec(),
                has_temp,
                warnings: if k == 0 {
                    ds.warnings.clone()
                } else {
                    Vec::new()
                },
            };
            if has_temp && unit.is_static() && temp_span_c(&unit.temp_c) >= RAMP_SPAN_C {
                out.extend(ramp_bins(&unit, i));
            } else {
                out.push(unit);
            }
        }
    }
    Ok(out)
}

/// The temperature span of a session, °C: largest minus smallest median of blocks of
/// [`SPAN_BLOCK`] samples, so a single spike of the thermometer does not make a ramp but a
/// fast swing of a few minutes does.
fn temp_span_c(t: &[f64]) -> f64 {
    let medians: Vec<f64> = t
        .chunks(SPAN_BLOCK)
        .map(|c| {
            let mut c = c.to_vec();
            c.sort_by(f64::total_cmp);
            c[c.len() / 2]
        })
        .collect();
    let lo = medians.iter().copied().fold(f64::INFINITY, f64::min);
    let hi = medians.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    if medians.is_empty() {
        0.0
    } else {
        hi - lo
    }
}

/// The index in [`RATE_WINDOWS_S`] of the window nearest `window_s` in ratio: the
/// reading's rates ([`Session::temp_rate_c_per_min`], the filter run over the whole file
/// as `apply` runs it) for a hysteresis term. A calibration file the fit did not write may
/// name another window; a session (a ramp bin can be shorter than the window) has not the
/// file's history to run that filter, and on a steady ramp every window gives the ramp's
/// rate.
pub fn nearest_rate_window(window_s: f64) -> usize {
    let ratio = |w: f64| (w / window_s).ln().abs();
    (0..RATE_WINDOWS_S.len())
        .min_by(|&a, &b| ratio(RATE_WINDOWS_S[a]).total_cmp(&ratio(RATE_WINDOWS_S[b])))
        .unwrap_or(0)
}

/// The temperature's rate of change at every sample for each of [`RATE_WINDOWS_S`], °C/min,
/// samples `dt_s` apart.
fn temp_rates(temp_c: &[f64], dt_s: f64) -> Vec<[f64; RATE_WINDOWS_S.len()]> {
    let mut filters = RATE_WINDOWS_S.map(gyrocal_model::TempRate::new);
    temp_c
        .iter()
        .map(|&t| {
            let mut r = [0.0; RATE_WINDOWS_S.len()];
            for (out, f) in r.iter_mut().zip(filters.iter_mut()) {
                *out = f.update(t, dt_s);
            }
            r
        })
        .collect()
}

/// Samples per block of [`temp_span_c`].
const SPAN_BLOCK: usize = 16;

/// Cuts a static ramp into consecutive temperature bins of [`RAMP_BIN_C`].
fn ramp_bins(u: &Session, session: usize) -> Vec<Session> {
    let n = u.len();
    let mut cuts = vec![0];
    let mut start = 0;
    for k in 0..n {
        if (u.temp_c[k] - u.temp_c[start]).abs() > RAMP_BIN_C && k - start >= RAMP_MIN_BIN_SAMPLES {
            cuts.push(k);
            start = k;
        }
    }
    if n - start < RAMP_MIN_BIN_SAMPLES && cuts.len() > 1 {
        cuts.pop();
    }
    cuts.push(n);
    cuts.windows(2)
        .enumerate()
        .map(|(j, w)| {
            let (a, b) = (w[0], w[1]);
            let t = &u.temp_c[a..b];
            let (t0, t1) = (t[0], t[t.len() - 1]);
            let moved = t1 - t0;
            let direction = if moved >= 0.5 * RAMP_BIN_C {
                1
            } else if moved <= -0.5 * RAMP_BIN_C {
                -1
            } else {
                0
            };
            let lo = t.iter().copied().fold(f64::INFINITY, f64::min);
            let hi = t.iter().copied().fold(f64::NEG_INFINITY, f64::max);
            let base = u.rows[0];
            Session {
                entry: u.entry.clone(),
                truth: u.truth,
                part: Some(format!(
                    "ramp bin {}: {lo:.2} .. {hi:.2} degC, {}, rows {}..{}",
                    j + 1,
                    ["cooling", "steady", "warming"][(direction + 1) as usize],
                    base + a,
                    base + b
                )),
                rows: [base + a, base + b],
                ramp: Some(RampBin {
                    session,
                    start_s: a as f64 / u.rate_hz,
                    direction,
                }),
                rate_hz: u.rate_hz,
                rate_dps: [0, 1, 2].map(|ax| u.rate_dps[ax][a..b].to_vec()),
                temp_c: t.to_vec(),
                temp_rate_c_per_min: u.temp_rate_c_per_min[a..b].to_vec(),
                has_temp: true,
                warnings: if j == 0 {
                    u.warnings.clone()
                } else {
                    Vec::new()
                },
            }
        })
        .collect()
}
