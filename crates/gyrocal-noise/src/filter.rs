//! The noise parameters an attitude filter (an MEKF with the Farrenkopf gyro model) takes,
//! from a `gyrocal noise` record.
//!
//! The gyro model (Farrenkopf 1978; Markley & Crassidis 2014, §4.7 and ch. 6):
//! `ω_meas = ω + β + η_v`, `β̇ = η_u`, with `η_v`, `η_u` white of spectral densities σ_v²
//! and σ_u²; Gauss–Markov bias states `ḃ = −b/τ_c + w`, `E[w²] = q = 2σ²/τ_c`.
//!
//! * `σ_v` (rad/√s = rad/s/√Hz) is the white-noise level N of the Allan curve's −½ region
//!   (deg/√h ÷ 60 · π/180), band-limit tails included: what a filter reading slower than
//!   the sensor's bandwidth sees.
//! * `σ_u` (rad/s/√s = rad/s²/√Hz) is the rate random walk K (deg/h/√h ÷ 216 000 · π/180).
//! * The flicker floor B has no finite-state model; it is given as the first-order
//!   Gauss–Markov state whose Allan deviation peaks where the measured floor is
//!   (`bias_instability_tau_s`) at the floor's height `0.664 B`: `τ_c = τ_B / 1.893`,
//!   `σ² = 0.4413 B² / g(1.893)` with `g` the Gauss–Markov Allan variance of unit σ
//!   (an approximation, marked so).
//!
//! Discrete at `Δt = 1/F` for the state `x = [θ, β]` with `θ̇ = β + η_v` (θ the angle the
//! gyro's error integrates to, β its bias):
//! `Q = [[σ_v²Δt + σ_u²Δt³/3, σ_u²Δt²/2], [σ_u²Δt²/2, σ_u²Δt]]`. With the MEKF's error
//! state (`δθ̇ = −δβ − η_v`, Markley & Crassidis 2014 eq. 6.93) the off-diagonal is
//! negative; both are given. Each Gauss–Markov state: `φ = e^{−Δt/τ_c}`,
//! `q_d = σ²(1 − φ²)`. Angle quantization Q is white angle noise of variance Q² on the
//! integrated angle (Allan `3Q²/τ²`), a measurement-side variance.
//!
//! The overbound is a model whose Allan variance lies at or above the measured curve's
//! upper 68 % bound at every fitted τ and at or above the nominal model everywhere (in the
//! spirit of Lethander & Taylor, NAVIGATION 2023): every fitted term raised by `k` of its
//! standard errors, the smallest `k ≥ 0` that covers the bounds (bisection); where no
//! `k ≤ 20` does, every term is scaled by the largest remaining ratio too. A rate random
//! walk the log cannot show enters at its upper bound ([`crate::plan::rrw_upper_bound_dps`]).

use crate::model::{gauss_markov_avar, Model, FLICKER_FLOOR};
use crate::record::SeriesIn;
use crate::Term;
use serde::Serialize;

const DEG: f64 = std::f64::consts::PI / 180.0;

/// `τ/τ_c` where a Gauss–Markov term's Allan variance peaks, and the peak `g` (unit σ²).
pub fn gauss_markov_peak() -> (f64, f64) {
    let (mut a, mut b) = (0.5f64, 5.0f64);
    let g = (5f64.sqrt() - 1.0) / 2.0;
    for _ in 0..100 {
        let x1 = b - g * (b - a);
        let x2 = a + g * (b - a);
        if gauss_markov_avar(x1, 1.0) > gauss_markov_avar(x2, 1.0) {
            b = x2;
        } else {
            a = x1;
        }
    }
    let x = 0.5 * (a + b);
    (x, gauss_markov_avar(x, 1.0))
}

/// A Gauss–Markov state in continuous time.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GmContinuous {
    /// σ, rad/s.
    pub sigma_rad_per_s: f64,
    /// Correlation time, s.
    pub tau_c_s: f64,
    /// Driving noise density `q = 2σ²/τ_c`, rad²/s³.
    pub q_rad2_per_s3: f64,
    /// Where it comes from: `"fitted"` or `"bias instability (approximation)"`.
    pub source: &'static str,
}

/// A Gauss–Markov state at the filter's step.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct GmDiscrete {
    /// Correlation time, s.
    pub tau_c_s: f64,
    /// `φ = e^{−Δt/τ_c}`.
    pub phi: f64,
    /// `σ²(1 − φ²)`, rad²/s².
    pub q_rad2_per_s2: f64,
    /// As in [`GmContinuous::source`].
    pub source: &'static str,
}

/// Continuous-time parameters.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Continuous {
    /// σ_v, rad/√s (rad/s/√Hz).
    pub sigma_v_rad_per_sqrt_s: f64,
    /// σ_u, rad/s/√s (rad/s²/√Hz); 0 when the log cannot show K.
    pub sigma_u_rad_per_s_per_sqrt_s: f64,
    /// The largest σ_u the measured curve allows, rad/s/√s (where K is not identified).
    pub sigma_u_upper_bound_rad_per_s_per_sqrt_s: Option<f64>,
    /// The Gauss–Markov states.
    pub gauss_markov: Vec<GmContinuous>,
    /// Angle quantization Q, rad (where identified).
    pub quantization_rad: Option<f64>,
}

/// Discrete parameters at `Δt`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Discrete {
    /// The step, s.
    pub dt_s: f64,
    /// `σ_v²Δt + σ_u²Δt³/3`, rad².
    pub q_angle_rad2: f64,
    /// `σ_u²Δt²/2`, rad²/s, for `θ̇ = β + η_v`.
    pub q_angle_bias_rad2_per_s: f64,
    /// `−σ_u²Δt²/2`, rad²/s, for the MEKF's error state `δθ̇ = −δβ − η_v`.
    pub q_angle_bias_mekf_rad2_per_s: f64,
    /// `σ_u²Δt`, rad²/s².
    pub q_bias_rad2_per_s2: f64,
    /// The Gauss–Markov states.
    pub gauss_markov: Vec<GmDiscrete>,
    /// Q², rad²: white angle noise on the integrated angle (measurement side).
    pub r_angle_quantization_rad2: Option<f64>,
}

/// The overbound model.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Overbound {
    /// How it was built.
    pub method: String,
    /// Standard errors added to every term.
    pub k_sigma: f64,
    /// Factor on every variance beyond that (1 when the standard errors suffice).
    pub variance_scale: f64,
    /// The smallest ratio of the overbound's Allan variance to the measured upper bound
    /// squared over the fitted τ (at least 1; none without bounds).
    pub min_cover_ratio: Option<f64>,
    /// Its continuous parameters.
    pub continuous: Continuous,
    /// Its discrete parameters.
    pub discrete: Discrete,
}

/// What a board's moving average does to the stream the filter reads.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BoardWindow {
    /// Samples averaged.
    pub samples: usize,
    /// The window, s.
    pub window_s: f64,
    /// The delay the average adds, `(W − 1)/(2 f_s)`, s.
    pub delay_s: f64,
    /// Variance of the white noise on one averaged reading, `σ_v²/T_w`, rad²/s².
    pub reading_white_variance_rad2_per_s2: f64,
    /// What it means for the filter.
    pub note: String,
}

/// The parameters of one axis.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisParams {
    /// The series' column.
    pub column: String,
    /// Continuous time.
    pub continuous: Continuous,
    /// At the filter's step.
    pub discrete: Discrete,
    /// The overbound.
    pub overbound: Overbound,
    /// The board's moving average, if given.
    pub board_window: Option<BoardWindow>,
    /// The bias state's initial uncertainty from a calibration, if one is given.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub initial_bias: Option<InitialBias>,
    /// Remarks (missing terms, approximations).
    pub notes: Vec<String>,
}

/// The bias state's initial 1σ: what the calibration leaves of the bias after it is
/// removed (the calibrated bias's uncertainty at the operating temperature), so
/// `P0_bias = sigma_rad_per_s²`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct InitialBias {
    /// 1σ, rad/s.
    pub sigma_rad_per_s: f64,
    /// The same, deg/s.
    pub sigma_dps: f64,
    /// The temperature it was evaluated at, °C.
    pub temp_c: f64,
    /// The calibration it comes from.
    pub source: String,
}

impl FilterParams {
    /// Sets each axis's initial bias 1σ (deg/s, axes in the order of the series) from a
    /// calibration `source` evaluated at `temp_c`.
    pub fn set_initial_bias(&mut self, sigma_dps: &[f64], temp_c: f64, source: &str) {
        for (a, &s) in self.axes.iter_mut().zip(sigma_dps) {
            a.initial_bias = Some(InitialBias {
                sigma_rad_per_s: s.to_radians(),
                sigma_dps: s,
                temp_c,
                source: source.to_string(),
            });
        }
    }
}

/// The whole export.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct FilterParams {
    /// `"gyrocal-filter"`.
    pub format: &'static str,
    /// 1.
    pub format_version: u32,
    /// The rate the filter reads the gyro, Hz.
    pub filter_rate_hz: f64,
    /// The state convention and equations.
    pub convention: &'static str,
    /// Per axis.
    pub axes: Vec<AxisParams>,
}

/// The convention text (JSON, C and YAML carry it).
pub const CONVENTION: &str = "Farrenkopf gyro model: w_meas = w + beta + eta_v, d(beta)/dt = eta_u; sigma_v^2, sigma_u^2 the spectral densities of eta_v, eta_u. Discrete process noise at dt = 1/filter_rate_hz for x = [theta, beta] with d(theta)/dt = beta + eta_v: Q = [[sigma_v^2 dt + sigma_u^2 dt^3/3, sigma_u^2 dt^2/2], [sigma_u^2 dt^2/2, sigma_u^2 dt]]; with the MEKF error state d(dtheta)/dt = -dbeta - eta_v (Markley & Crassidis 2014, eq. 6.93) the off-diagonal is negative (q_angle_bias_mekf). Gauss-Markov state b: db/dt = -b/tau_c + w, q = 2 sigma^2/tau_c; discrete phi = exp(-dt/tau_c), q_d = sigma^2 (1 - phi^2). Quantization: white angle noise of variance Q^2 on the integrated angle.";

/// Why the parameters cannot be made.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum FilterError {
    /// The filter rate is not a positive number of Hz.
    BadFilterRate(f64),
    /// The board window is zero.
    BadBoardWindow,
    /// The record has no white noise N to give σ_v.
    NoWhiteNoise(String),
}

impl std::fmt::Display for FilterError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            FilterError::BadFilterRate(r) => write!(f, "the filter rate must be a positive number of Hz, got {r}"),
            FilterError::BadBoardWindow => f.write_str("the board's averaging window must be at least 1 sample"),
            FilterError::NoWhiteNoise(c) => write!(f, "series '{c}': the record has no angle random walk N, so there is no sigma_v for the filter"),
        }
    }
}

impl std::error::Error for FilterError {}

/// The terms a parameter set is built from, in deg/s units: the white level (tails of
/// the band limits included), the filter's Gauss–Markov states, K, Q.
struct Terms {
    n2: f64,
    k2: f64,
    q2: f64,
    gm: Vec<(f64, f64, &'static str)>,
}

fn continuous(t: &Terms, k_upper: Option<f64>) -> Continuous {
    Continuous {
        sigma_v_rad_per_sqrt_s: t.n2.sqrt() * DEG,
        sigma_u_rad_per_s_per_sqrt_s: t.k2.sqrt() * DEG,
        sigma_u_upper_bound_rad_per_s_per_sqrt_s: k_upper.map(|k| k * DEG),
        gauss_markov: t
            .gm
            .iter()
            .map(|&(s2, tc, source)| GmContinuous {
                sigma_rad_per_s: s2.sqrt() * DEG,
                tau_c_s: tc,
                q_rad2_per_s3: 2.0 * s2 * DEG * DEG / tc,
                source,
            })
            .collect(),
        quantization_rad: (t.q2 > 0.0).then(|| t.q2.sqrt() * DEG),
    }
}

fn discrete(c: &Continuous, dt: f64) -> Discrete {
    let (sv2, su2) = (
        c.sigma_v_rad_per_sqrt_s.powi(2),
        c.sigma_u_rad_per_s_per_sqrt_s.powi(2),
    );
    Discrete {
        dt_s: dt,
        q_angle_rad2: sv2 * dt + su2 * dt.powi(3) / 3.0,
        q_angle_bias_rad2_per_s: su2 * dt * dt / 2.0,
        q_angle_bias_mekf_rad2_per_s: -su2 * dt * dt / 2.0,
        q_bias_rad2_per_s2: su2 * dt,
        gauss_markov: c
            .gauss_markov
            .iter()
            .map(|g| {
                let phi = (-dt / g.tau_c_s).exp();
                GmDiscrete {
                    tau_c_s: g.tau_c_s,
                    phi,
                    q_rad2_per_s2: g.sigma_rad_per_s.powi(2) * -(-2.0 * dt / g.tau_c_s).exp_m1(),
                    source: g.source,
                }
            })
            .collect(),
        r_angle_quantization_rad2: c.quantization_rad.map(|q| q * q),
    }
}

/// The Allan-variance model of a parameter set: white, K, Q and the fitted states, with
/// the flicker floor `flicker_b2` itself where the set has its approximate state (the
/// overbound is checked against the measured curve, which the floor describes).
fn allan_model(t: &Terms, flicker_b2: f64) -> Model {
    let mut ieee = [0.0; crate::N_TERMS];
    ieee[Term::Quantization.index()] = t.q2;
    ieee[Term::AngleRandomWalk.index()] = t.n2;
    ieee[Term::BiasInstability.index()] = flicker_b2;
    ieee[Term::RateRandomWalk.index()] = t.k2;
    Model {
        ieee,
        gauss_markov: t
            .gm
            .iter()
            .filter(|g| g.2 == "fitted")
            .map(|&(s2, tc, _)| (s2, tc))
            .collect(),
    }
}

/// The filter parameters of one noise record at `filter_rate_hz`, with the board's
/// moving average of `board_window` samples if given.
pub fn axis_params(
    s: &SeriesIn,
    filter_rate_hz: f64,
    board_window: Option<usize>,
) -> Result<AxisParams, FilterError> {
    if !(filter_rate_hz > 0.0 && filter_rate_hz.is_finite()) {
        return Err(FilterError::BadFilterRate(filter_rate_hz));
    }
    if board_window == Some(0) {
        return Err(FilterError::BadBoardWindow);
    }
    let dt = 1.0 / filter_rate_hz;
    let model: Model = s.fitted_model.model();
    let mut notes = Vec::new();
    let n_rep = s
        .arw_deg_per_sqrt_h
        .ok_or_else(|| FilterError::NoWhiteNoise(s.column.clone()))?;
    let rel = |v: Option<f64>, e: Option<f64>| match (v, e) {
        (Some(v), Some(e)) if v > 0.0 => e / v,
        _ => 0.0,
    };
    // the Gauss–Markov terms the reported N holds are the band limits: their tails are in
    // σ_v, not states
    let in_n = |tc: f64| {
        s.gauss_markov.iter().any(|g| {
            g.counted_in.as_deref() == Some(Term::AngleRandomWalk.key())
                && (g.tau_c_s / tc - 1.0).abs() < 1e-6
        })
    };
    let gm_rel = |tc: f64| {
        s.gauss_markov
            .iter()
            .find(|g| (g.tau_c_s / tc - 1.0).abs() < 1e-6)
            .map_or(0.0, |g| rel(Some(g.sigma_dps), g.sigma_dps_stderr))
    };
    let coef = |t: Term| model.ieee[t.index()];
    let flicker_b2 = coef(Term::BiasInstability);
    let (x_peak, g_peak) = gauss_markov_peak();
    let bi_state = |b2: f64| -> Option<(f64, f64, &'static str)> {
        (b2 > 0.0 && s.bias_instability_tau_s > 0.0).then(|| {
            (
                FLICKER_FLOOR * b2 / g_peak,
                s.bias_instability_tau_s / x_peak,
                "bias instability (approximation)",
            )
        })
    };
    let k_identified = s.rrw_deg_per_h_per_sqrt_h.is_some();
    let k_upper = if k_identified {
        None
    } else {
        crate::plan::rrw_allowed_dps(&model, &s.rows())
    };
    let build = |k: f64, scale: f64, with_k_bound: bool| -> (Terms, f64) {
        let up = |c: f64, r: f64| c * (1.0 + k * r).powi(2) * scale;
        let n_rel = rel(Some(n_rep), s.arw_deg_per_sqrt_h_stderr);
        let mut n2 = up(coef(Term::AngleRandomWalk), n_rel);
        let mut gm = Vec::new();
        for &(s2, tc) in &model.gauss_markov {
            let s2 = up(s2, gm_rel(tc));
            if in_n(tc) {
                n2 += 2.0 * s2 * tc;
            } else {
                gm.push((s2, tc, "fitted"));
            }
        }
        let fb2 = up(
            flicker_b2,
            rel(
                s.bias_instability_deg_per_h,
                s.bias_instability_deg_per_h_stderr,
            ),
        );
        gm.extend(bi_state(fb2));
        let k2 = if k_identified {
            up(
                coef(Term::RateRandomWalk),
                rel(
                    s.rrw_deg_per_h_per_sqrt_h,
                    s.rrw_deg_per_h_per_sqrt_h_stderr,
                ),
            )
        } else if with_k_bound {
            k_upper.map_or(0.0, |k| k * k * scale)
        } else {
            0.0
        };
        let q2 = if s.quantization_deg.is_some() {
            up(
                coef(Term::Quantization),
                rel(s.quantization_deg, s.quantization_deg_stderr),
            )
        } else {
            0.0
        };
        (Terms { n2, k2, q2, gm }, fb2)
    };
    let (nominal, _) = build(0.0, 1.0, false);
    let nominal_c = continuous(&nominal, k_upper);
    if !k_identified {
        notes.push(match k_upper {
            Some(k) => format!(
                "rate random walk K is not identifiable in this log: sigma_u is 0 in the nominal set; the measured curve allows K up to {:.4} deg/h/sqrt(h) (sigma_u {:.3e} rad/s/sqrt(s)), which the overbound carries",
                k * Term::RateRandomWalk.to_reported(),
                k * DEG
            ),
            None => "rate random walk K is not identifiable in this log: sigma_u is 0".into(),
        });
    }
    if flicker_b2 > 0.0 {
        notes.push(format!(
            "the bias instability (flicker floor) has no finite-state model: it is given as a first-order Gauss-Markov state with tau_c = {:.4} s, the one whose Allan deviation peaks at the measured floor (tau {:.4} s) with the floor's height (an approximation)",
            s.bias_instability_tau_s / x_peak,
            s.bias_instability_tau_s
        ));
    }
    // the overbound: the fitted τ with upper bounds
    let checks: Vec<(f64, f64)> = s
        .allan
        .tau_s
        .iter()
        .zip(&s.allan.ci_high_dps)
        .filter(|(&t, _)| {
            t >= s.fit_tau_range_s[0] * (1.0 - 1e-9) && t <= s.fit_tau_range_s[1] * (1.0 + 1e-9)
        })
        .filter_map(|(&t, hi)| hi.map(|h| (t, h * h)))
        .collect();
    let covers = |k: f64, scale: f64| {
        let (t, fb2) = build(k, scale, true);
        let m = allan_model(&t, fb2);
        checks.iter().all(|&(tau, hi2)| m.avar(tau) >= hi2)
    };
    let (k, scale) = if covers(0.0, 1.0) {
        (0.0, 1.0)
    } else if covers(20.0, 1.0) {
        let (mut lo, mut hi) = (0.0, 20.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if covers(mid, 1.0) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        (hi, 1.0)
    } else {
        let (t, fb2) = build(20.0, 1.0, true);
        let m = allan_model(&t, fb2);
        let s = checks
            .iter()
            .map(|&(tau, hi2)| hi2 / m.avar(tau))
            .fold(1.0, f64::max);
        (20.0, s * (1.0 + 1e-12))
    };
    let (over, over_fb2) = build(k, scale, true);
    let over_c = continuous(&over, None);
    let over_model = allan_model(&over, over_fb2);
    let min_cover_ratio = checks
        .iter()
        .map(|&(tau, hi2)| over_model.avar(tau) / hi2)
        .reduce(f64::min);
    let method = format!(
        "every fitted term raised by {k:.3} of its standard errors{}{}, the smallest raise whose Allan variance is at or above the upper 68 % bound of the measured OADEV at all {} fitted tau ({:.4} .. {:.4} s); at or above the nominal model everywhere by construction",
        if scale > 1.0 { format!(", then every variance scaled by {scale:.3}") } else { String::new() },
        if k_upper.is_some() && !k_identified { ", rate random walk at the curve's upper bound" } else { "" },
        checks.len(),
        s.fit_tau_range_s[0],
        s.fit_tau_range_s[1]
    );
    let board = board_window.map(|w| {
        let tw = w as f64 / s.rate_hz;
        let sv2 = nominal_c.sigma_v_rad_per_sqrt_s.powi(2);
        BoardWindow {
            samples: w,
            window_s: tw,
            delay_s: (w as f64 - 1.0) / (2.0 * s.rate_hz),
            reading_white_variance_rad2_per_s2: sv2 / tw,
            note: if dt >= tw * (1.0 - 1e-9) {
                format!(
                    "the filter reads the board's {w}-sample moving average ({tw} s) every {dt} s: the readings are averages of separate samples{}, so the white noise integrates to the same angle random walk and sigma_v, sigma_u and the states above hold for the averaged stream; the average delays the rate by {:.4} s",
                    if dt > tw * (1.0 + 1e-9) { " (samples between them are skipped: the averaged stream is undersampled, and its noise per reading is sigma_v^2/T_w, not sigma_v^2/dt)" } else { "" },
                    (w as f64 - 1.0) / (2.0 * s.rate_hz)
                )
            } else {
                format!(
                    "the filter reads the board's {w}-sample moving average ({tw} s) every {dt} s, faster than the window: successive readings share samples, so their noise is correlated over {tw} s and is not white at the filter's step; the long-term angle random walk is still sigma_v (averaging does not remove it), the per-reading variance is sigma_v^2/T_w; read at 1/T_w or model the average as a state"
                )
            },
        }
    });
    Ok(AxisParams {
        column: s.column.clone(),
        initial_bias: None,
        discrete: discrete(&nominal_c, dt),
        continuous: nominal_c,
        overbound: Overbound {
            method,
            k_sigma: k,
            variance_scale: scale,
            min_cover_ratio,
            discrete: discrete(&over_c, dt),
            continuous: over_c,
        },
        board_window: board,
        notes,
    })
}

/// The filter parameters of every series of a noise file.
pub fn filter_params(
    series: &[SeriesIn],
    filter_rate_hz: f64,
    board_window: Option<usize>,
) -> Result<FilterParams, FilterError> {
    Ok(FilterParams {
        format: "gyrocal-filter",
        format_version: 1,
        filter_rate_hz,
        convention: CONVENTION,
        axes: series
            .iter()
            .map(|s| axis_params(s, filter_rate_hz, board_window))
            .collect::<Result<_, _>>()?,
    })
}

/// The same parameters as a C header: `static const double` values, units in the names,
/// the convention and equations in a comment (C99; `-Wall -Wextra -Werror` clean).
pub fn to_c(p: &FilterParams, source: &str) -> String {
    use std::fmt::Write as _;
    let mut h = String::new();
    let _ = writeln!(h, "/* Attitude-filter gyro noise parameters from gyrocal (`gyrocal export --noise {source}`).");
    for line in wrap(CONVENTION, 86) {
        let _ = writeln!(h, " * {line}");
    }
    let _ = writeln!(
        h,
        " * Values in SI units (rad, s); NOMINAL as measured, OVERBOUND as described per axis. */"
    );
    let _ = writeln!(
        h,
        "#ifndef GYROCAL_FILTER_PARAMS_H\n#define GYROCAL_FILTER_PARAMS_H\n"
    );
    let _ = writeln!(
        h,
        "static const double GYRO_FILTER_RATE_HZ = {:e};",
        p.filter_rate_hz
    );
    let _ = writeln!(
        h,
        "static const double GYRO_FILTER_DT_S = {:e};\n",
        1.0 / p.filter_rate_hz
    );
    for a in &p.axes {
        let axis = c_name(&a.column);
        for note in &a.notes {
            for line in wrap(note, 86) {
                let _ = writeln!(h, "/* {line} */");
            }
        }
        for line in wrap(&format!("overbound: {}", a.overbound.method), 86) {
            let _ = writeln!(h, "/* {line} */");
        }
        for (set, c, d) in [
            ("NOMINAL", &a.continuous, &a.discrete),
            ("OVERBOUND", &a.overbound.continuous, &a.overbound.discrete),
        ] {
            let pre = format!("GYRO_{axis}_{set}");
            let mut put = |name: &str, v: f64| {
                let _ = writeln!(h, "static const double {pre}_{name} = {v:e};");
            };
            put("SIGMA_V_RAD_PER_SQRT_S", c.sigma_v_rad_per_sqrt_s);
            put(
                "SIGMA_U_RAD_PER_S_PER_SQRT_S",
                c.sigma_u_rad_per_s_per_sqrt_s,
            );
            put("Q_ANGLE_RAD2", d.q_angle_rad2);
            put("Q_ANGLE_BIAS_RAD2_PER_S", d.q_angle_bias_rad2_per_s);
            put(
                "Q_ANGLE_BIAS_MEKF_RAD2_PER_S",
                d.q_angle_bias_mekf_rad2_per_s,
            );
            put("Q_BIAS_RAD2_PER_S2", d.q_bias_rad2_per_s2);
            if let Some(r) = d.r_angle_quantization_rad2 {
                put("R_ANGLE_QUANTIZATION_RAD2", r);
            }
            put("GM_COUNT", c.gauss_markov.len() as f64);
            for (i, (gc, gd)) in c.gauss_markov.iter().zip(&d.gauss_markov).enumerate() {
                put(&format!("GM{i}_SIGMA_RAD_PER_S"), gc.sigma_rad_per_s);
                put(&format!("GM{i}_TAU_C_S"), gc.tau_c_s);
                put(&format!("GM{i}_Q_RAD2_PER_S3"), gc.q_rad2_per_s3);
                put(&format!("GM{i}_PHI"), gd.phi);
                put(&format!("GM{i}_Q_RAD2_PER_S2"), gd.q_rad2_per_s2);
            }
        }
        if let Some(b) = &a.initial_bias {
            let _ = writeln!(
                h,
                "/* initial bias 1 sigma from {} at {} degC: P0_bias = sigma^2 */",
                b.source, b.temp_c
            );
            let _ = writeln!(
                h,
                "static const double GYRO_{axis}_P0_BIAS_SIGMA_RAD_PER_S = {:e};",
                b.sigma_rad_per_s
            );
        }
        let _ = writeln!(h);
    }
    let _ = writeln!(h, "#endif /* GYROCAL_FILTER_PARAMS_H */");
    h
}

/// The same parameters as YAML (every key of the JSON, in its order).
pub fn to_yaml(p: &FilterParams) -> String {
    let v = serde_json::to_value(p).unwrap_or_default();
    let mut out =
        String::from("# Attitude-filter gyro noise parameters from gyrocal (SI units: rad, s)\n");
    yaml(&v, 0, &mut out);
    out
}

fn yaml(v: &serde_json::Value, indent: usize, out: &mut String) {
    use serde_json::Value;
    let pad = " ".repeat(indent);
    match v {
        Value::Object(m) => {
            for (k, x) in m {
                match x {
                    Value::Object(o) if !o.is_empty() => {
                        out.push_str(&format!("{pad}{k}:\n"));
                        yaml(x, indent + 2, out);
                    }
                    Value::Array(a) if !a.is_empty() => {
                        out.push_str(&format!("{pad}{k}:\n"));
                        yaml(x, indent + 2, out);
                    }
                    _ => out.push_str(&format!("{pad}{k}: {}\n", scalar(x))),
                }
            }
        }
        Value::Array(a) => {
            for x in a {
                match x {
                    Value::Object(_) | Value::Array(_) => {
                        let mut inner = String::new();
                        yaml(x, indent + 2, &mut inner);
                        let body = inner.trim_start();
                        out.push_str(&format!("{pad}- {body}"));
                    }
                    _ => out.push_str(&format!("{pad}- {}\n", scalar(x))),
                }
            }
        }
        _ => out.push_str(&format!("{pad}{}\n", scalar(v))),
    }
}

fn scalar(v: &serde_json::Value) -> String {
    match v {
        serde_json::Value::Null => "null".into(),
        serde_json::Value::String(s) => serde_json::to_string(s).unwrap_or_default(),
        serde_json::Value::Array(_) => "[]".into(),
        serde_json::Value::Object(_) => "{}".into(),
        other => other.to_string(),
    }
}

fn c_name(column: &str) -> String {
    let base = column.strip_suffix("_dps").unwrap_or(column);
    let mut s: String = base
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() {
                c.to_ascii_uppercase()
            } else {
                '_'
            }
        })
        .collect();
    if s.is_empty() || s.starts_with(|c: char| c.is_ascii_digit()) {
        s.insert(0, 'S');
    }
    s
}

fn wrap(text: &str, width: usize) -> Vec<String> {
    let mut lines = vec![String::new()];
    for w in text.replace("*/", "* /").split_whitespace() {
        let last = lines.last_mut().expect("one line");
        if !last.is_empty() && last.len() + 1 + w.len() > width {
            lines.push(w.to_string());
        } else {
            if !last.is_empty() {
                last.push(' ');
            }
            last.push_str(w);
        }
    }
    lines
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Farrenkopf's Q against direct integration of the two-state model:
    /// `Q = ∫₀^Δt Φ(s) G Qc Gᵀ Φ(s)ᵀ ds`, Φ(s) = [[1, s], [0, 1]] for θ̇ = β + η_v.
    #[test]
    fn discrete_q_is_the_integral_of_the_two_state_model() {
        let c = Continuous {
            sigma_v_rad_per_sqrt_s: 3e-4,
            sigma_u_rad_per_s_per_sqrt_s: 2e-5,
            sigma_u_upper_bound_rad_per_s_per_sqrt_s: None,
            gauss_markov: vec![],
            quantization_rad: None,
        };
        for dt in [0.01, 0.1, 1.0, 10.0] {
            let d = discrete(&c, dt);
            let (sv2, su2) = (9e-8, 4e-10);
            let n = 20_000;
            let (mut q11, mut q12, mut q22) = (0.0, 0.0, 0.0);
            for i in 0..n {
                let s = (i as f64 + 0.5) * dt / n as f64;
                let h = dt / n as f64;
                q11 += (sv2 + s * s * su2) * h;
                q12 += s * su2 * h;
                q22 += su2 * h;
            }
            assert!((d.q_angle_rad2 / q11 - 1.0).abs() < 1e-8, "{dt}");
            assert!((d.q_angle_bias_rad2_per_s / q12 - 1.0).abs() < 1e-8, "{dt}");
            assert!((d.q_bias_rad2_per_s2 / q22 - 1.0).abs() < 1e-8, "{dt}");
            assert_eq!(d.q_angle_bias_mekf_rad2_per_s, -d.q_angle_bias_rad2_per_s);
        }
    }

    #[test]
    fn gauss_markov_discrete_keeps_its_stationary_variance() {
        // b_{k+1} = φ b_k + w_k keeps Var b = σ² when q_d = σ²(1 − φ²)
        let c = Continuous {
            sigma_v_rad_per_sqrt_s: 1e-4,
            sigma_u_rad_per_s_per_sqrt_s: 0.0,
            sigma_u_upper_bound_rad_per_s_per_sqrt_s: None,
            gauss_markov: vec![GmContinuous {
                sigma_rad_per_s: 2e-3,
                tau_c_s: 30.0,
                q_rad2_per_s3: 2.0 * 4e-6 / 30.0,
                source: "fitted",
            }],
            quantization_rad: None,
        };
        let d = discrete(&c, 0.5);
        let g = &d.gauss_markov[0];
        let var = g.phi * g.phi * 4e-6 + g.q_rad2_per_s2;
        assert!((var / 4e-6 - 1.0).abs() < 1e-12);
        // and for small Δt, q_d → q Δt
        let d = discrete(&c, 1e-4);
        assert!(
            (d.gauss_markov[0].q_rad2_per_s2 / (c.gauss_markov[0].q_rad2_per_s3 * 1e-4) - 1.0)
                .abs()
                < 1e-4
        );
    }

    #[test]
    fn peak_of_the_gauss_markov_allan_deviation() {
        let (x, g) = gauss_markov_peak();
        assert!((x - 1.893).abs() < 2e-3, "{x}");
        assert!((g.sqrt() - 0.6174).abs() < 1e-3, "{}", g.sqrt());
    }
}
