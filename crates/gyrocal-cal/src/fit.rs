//! The two fits: the lab procedure, exactly, and the joint weighted least squares.

use crate::error::{OptionConflict, Shortfall};
use crate::linalg::{congruence, mat_vec, ols_line, spd_inverse, unscale_matrix};
use crate::manifest::{mean, CalError, Session};
use gyrocal_model::{AxisCal, Calibration, Extrapolation, Poly, MAX_COEFFS};
use serde::{Deserialize, Serialize};

/// Axis names.
pub const AXES: [&str; 3] = ["x", "y", "z"];

/// A new temperature group starts where a session's mean temperature is more than this
/// from the group's first session (°C), as the lab procedure groups "25 °C" and "40 °C" sessions.
pub const GROUP_TOLERANCE_C: f64 = 2.5;

/// Highest polynomial order tried by cross-validation.
pub const MAX_CV_ORDER: usize = 3;

/// How the calibration was fitted (cal.json's `method`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The lab procedure's Excel steps, reproduced exactly (`lab` in cal.json).
    #[serde(rename = "lab")]
    LabProcedure,
    /// Joint weighted least squares over all samples.
    Joint,
    /// B(T) alone, by the joint fit, with S(T) given (1, or an earlier calibration's):
    /// static sessions and temperature ramps without a rate table.
    #[serde(rename = "bias-only")]
    BiasOnly,
}

impl std::str::FromStr for Method {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "lab" => Ok(Method::LabProcedure),
            "joint" => Ok(Method::Joint),
            "bias-only" => Ok(Method::BiasOnly),
            _ => Err(format!(
                "unknown method '{s}': use joint, lab (the lab procedure's) or bias-only"
            )),
        }
    }
}

impl Method {
    /// Name as in cal.json and on the command line.
    pub fn name(self) -> &'static str {
        match self {
            Method::LabProcedure => "lab",
            Method::Joint => "joint",
            Method::BiasOnly => "bias-only",
        }
    }

    /// Name as the report and the summaries say it.
    pub fn title(self) -> &'static str {
        match self {
            Method::LabProcedure => "the lab procedure (two-point slope per temperature)",
            Method::Joint => "joint weighted least squares",
            Method::BiasOnly => "bias only: B(T) by joint weighted least squares, S(T) given",
        }
    }
}

/// Structure of the model (cal.json's `model`; a file without it is diagonal).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Model {
    /// One sensitivity per axis (the lab procedure's model).
    #[default]
    Diagonal,
    /// A full 3×3 scale matrix: S(T) on the diagonal plus constant cross-axis terms
    /// (misalignment, cross-coupling), as imu_tk; needs rotations about each axis.
    Matrix,
}

impl std::str::FromStr for Model {
    type Err = String;
    fn from_str(s: &str) -> Result<Self, String> {
        match s {
            "diagonal" => Ok(Model::Diagonal),
            "matrix" => Ok(Model::Matrix),
            _ => Err(format!("unknown model '{s}': use diagonal or matrix")),
        }
    }
}

impl Model {
    /// Name as in cal.json.
    pub fn name(self) -> &'static str {
        match self {
            Model::Diagonal => "diagonal",
            Model::Matrix => "matrix",
        }
    }
}

/// One axis of a fitted calibration: `calibrated = S(T)·measured − B(T)`.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct AxisFit {
    /// S(T), ascending powers of temp_c.
    pub sensitivity: Vec<f64>,
    /// B(T) in deg/s, ascending powers of temp_c.
    pub bias_dps: Vec<f64>,
    /// Standard errors of `sensitivity`.
    pub sensitivity_stderr: Vec<f64>,
    /// Standard errors of `bias_dps`, deg/s.
    pub bias_stderr_dps: Vec<f64>,
    /// Cross-axis coefficients on the measured x, y, z (own entry 0); zeros without
    /// `--model matrix`.
    pub cross: Vec<f64>,
    /// Their standard errors.
    pub cross_stderr: Vec<f64>,
    /// Covariance of (sensitivity…, bias…, cross…), for bands on plots.
    #[serde(skip)]
    pub cov: Vec<Vec<f64>>,
    /// The scatter of a session's bias about B(T) that the sessions show beyond their own
    /// noise (the random effect τ of the joint fit), deg/s; NaN where not estimated.
    pub session_scatter_dps: f64,
    /// The thermal-hysteresis term, if fitted: `B(T, Ṫ) = B(T) + h·Ṫ` with `Ṫ` from the
    /// [`gyrocal_model::TempRate`] over `window_s` (its coefficient last in `cov`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rate_term: Option<RateFit>,
}

/// A fitted thermal-hysteresis term of one axis.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct RateFit {
    /// The temperature-rate window, s (one of [`crate::manifest::RATE_WINDOWS_S`]).
    pub window_s: f64,
    /// `h`, deg/s per °C/min.
    pub bias_dps_per_c_per_min: f64,
    /// Its standard error.
    pub stderr: f64,
}

impl AxisFit {
    /// As the shared model type (the same evaluation as the MCU).
    pub fn model(&self) -> AxisCal {
        let mut cross = [0.0; 3];
        for (c, v) in cross.iter_mut().zip(&self.cross) {
            *c = *v;
        }
        AxisCal {
            sensitivity: Poly::new(&self.sensitivity).unwrap_or(Poly::constant(1.0)),
            bias_dps: Poly::new(&self.bias_dps).unwrap_or(Poly::constant(0.0)),
            cross,
        }
    }

    /// The covariance of (sensitivity…, bias…) alone, for cal.json; `None` without one
    /// or where it is not finite.
    pub fn sb_covariance(&self) -> Option<Vec<Vec<f64>>> {
        let p = self.sensitivity.len() + self.bias_dps.len();
        if self.cov.len() < p {
            return None;
        }
        let c: Vec<Vec<f64>> = self.cov[..p].iter().map(|r| r[..p].to_vec()).collect();
        c.iter().flatten().all(|v| v.is_finite()).then_some(c)
    }

    /// Standard error of S(T) at `t` (from the covariance).
    pub fn sensitivity_se_at(&self, t: f64) -> f64 {
        let p = self.sensitivity.len();
        let g: Vec<f64> = (0..p).map(|k| t.powi(k as i32)).collect();
        quad(&self.cov, &g, 0).sqrt()
    }

    /// Standard error of the calibrated rate `S(t)·m − B(t)` from the coefficient
    /// covariance (deg/s): gradient `[t^j·m …, −t^j …]`.
    pub fn prediction_se(&self, measured_dps: f64, t: f64) -> f64 {
        let mut g: Vec<f64> = (0..self.sensitivity.len())
            .map(|k| t.powi(k as i32) * measured_dps)
            .collect();
        g.extend((0..self.bias_dps.len()).map(|k| -t.powi(k as i32)));
        quad(&self.cov, &g, 0).sqrt()
    }

    /// Standard error of B(T) at `t`, deg/s.
    pub fn bias_se_at(&self, t: f64) -> f64 {
        let p = self.bias_dps.len();
        let g: Vec<f64> = (0..p).map(|k| t.powi(k as i32)).collect();
        quad(&self.cov, &g, self.sensitivity.len()).sqrt()
    }
}

fn quad(cov: &[Vec<f64>], g: &[f64], off: usize) -> f64 {
    if cov.len() < off + g.len() {
        return 0.0;
    }
    let mut s = 0.0;
    for i in 0..g.len() {
        for j in 0..g.len() {
            s += g[i] * cov[off + i][off + j] * g[j];
        }
    }
    s.max(0.0)
}

/// Sessions grouped by temperature: indices into `sessions`, groups in increasing
/// temperature, sessions inside by increasing mean temperature.
pub fn temperature_groups(sessions: &[Session]) -> Vec<Vec<usize>> {
    let mut order: Vec<usize> = (0..sessions.len()).collect();
    let means: Vec<f64> = sessions.iter().map(Session::mean_temp_c).collect();
    order.sort_by(|&a, &b| means[a].total_cmp(&means[b]));
    let mut groups: Vec<Vec<usize>> = Vec::new();
    for i in order {
        match groups.last_mut() {
            Some(g) if (means[i] - means[g[0]]).abs() <= GROUP_TOLERANCE_C => g.push(i),
            _ => groups.push(vec![i]),
        }
    }
    groups
}

/// The lab procedure's slope for one axis and group: OLS of true rate on measured rate over all
/// samples of the group's static sessions and rotations about `axis` at a known rate; with
/// the group's temperature, the mean temp_c over those samples. `None` if the group lacks
/// either kind. (Turns by a known angle have no rate to regress on.)
pub fn lab_group_slope(sessions: &[Session], group: &[usize], axis: usize) -> Option<(f64, f64)> {
    let members: Vec<&Session> = group.iter().map(|&i| &sessions[i]).collect();
    let at_rate = |s: &Session| s.rotates_about(axis) && !s.is_turn();
    let has_static = members.iter().any(|s| s.is_static());
    let has_rot = members.iter().any(|s| at_rate(s));
    if !(has_static && has_rot) {
        return None;
    }
    let (mut x, mut y, mut t) = (Vec::new(), Vec::new(), Vec::new());
    for s in members.iter().filter(|s| s.is_static() || at_rate(s)) {
        x.extend_from_slice(&s.rate_dps[axis]);
        y.extend(std::iter::repeat_n(s.true_rate_dps()[axis], s.len()));
        t.extend_from_slice(&s.temp_c);
    }
    let (slope, _) = ols_line(&x, &y)?;
    Some((mean(&t), slope))
}

/// The lab procedure for one axis (see the crate docs): S(T) the OLS line through the
/// groups' (temperature, slope); Bias(T) the OLS line through each static session's
/// (mean temp_c, mean measured rate). Returns the fit and the per-group slopes.
pub fn fit_lab_axis(
    sessions: &[Session],
    groups: &[Vec<usize>],
    axis: usize,
) -> Result<(AxisFit, Vec<(f64, f64)>), CalError> {
    let slopes: Vec<(f64, f64)> = groups
        .iter()
        .filter_map(|g| lab_group_slope(sessions, g, axis))
        .collect();
    let name = AXES[axis];
    if slopes.len() < 2 {
        return Err(Shortfall::LabSlopeTemperatures {
            axis: name,
            found: slopes.len(),
        }
        .into());
    }
    let (ts, ss): (Vec<f64>, Vec<f64>) = slopes.iter().cloned().unzip();
    let (s1, s0) = ols_line(&ts, &ss)
        .ok_or_else(|| CalError::from(Shortfall::LabSlopeTemperaturesEqual { axis: name }))?;
    let statics: Vec<&Session> = sessions.iter().filter(|s| s.is_static()).collect();
    let bt: Vec<f64> = statics.iter().map(|s| s.mean_temp_c()).collect();
    let bm: Vec<f64> = statics.iter().map(|s| mean(&s.rate_dps[axis])).collect();
    let (b1, b0) = ols_line(&bt, &bm).ok_or_else(|| {
        CalError::from(Shortfall::LabBiasTemperatures {
            found: statics.len(),
        })
    })?;
    Ok((
        AxisFit {
            sensitivity: vec![s0, s1],
            bias_dps: vec![b0, b1],
            sensitivity_stderr: line_stderr(&ts, &ss, s1, s0),
            bias_stderr_dps: line_stderr(&bt, &bm, b1, b0),
            cross: vec![0.0; 3],
            cross_stderr: vec![0.0; 3],
            cov: Vec::new(),
            session_scatter_dps: f64::NAN,
            rate_term: None,
        },
        slopes,
    ))
}

/// Standard errors of an OLS line's [intercept, slope] (NaN with two points: no residual
/// degrees of freedom).
fn line_stderr(x: &[f64], y: &[f64], slope: f64, intercept: f64) -> Vec<f64> {
    let n = x.len();
    if n <= 2 {
        return vec![f64::NAN, f64::NAN];
    }
    let mx = mean(x);
    let sxx: f64 = x.iter().map(|v| (v - mx).powi(2)).sum();
    let rss: f64 = x
        .iter()
        .zip(y)
        .map(|(a, b)| (b - slope * a - intercept).powi(2))
        .sum();
    let s2 = rss / (n - 2) as f64;
    vec![
        (s2 * (1.0 / n as f64 + mx * mx / sxx)).sqrt(),
        (s2 / sxx).sqrt(),
    ]
}

/// Orders of one axis's polynomials, and whether cross-axis terms are fitted.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct Orders {
    /// Order of S(T).
    pub sensitivity: usize,
    /// Order of B(T).
    pub bias: usize,
    /// Constant cross-axis coefficients on the other two measured axes (`--model matrix`).
    pub cross: bool,
    /// S(T) given, not fitted (a bias-only calibration): only B(T) is fitted.
    #[serde(skip)]
    pub fixed_sensitivity: Option<Poly>,
    /// A thermal-hysteresis term `h·Ṫ` in the bias, `Ṫ` over the window of this index of
    /// [`crate::manifest::RATE_WINDOWS_S`].
    #[serde(skip)]
    pub rate_window: Option<usize>,
}

impl Orders {
    /// Orders of a fit of S(T) and B(T).
    pub fn new(sensitivity: usize, bias: usize, cross: bool, fixed: Option<Poly>) -> Orders {
        Orders {
            sensitivity,
            bias,
            cross,
            fixed_sensitivity: fixed,
            rate_window: None,
        }
    }
}

/// Temperature centring and scale of the joint fit's basis, `u = (T − tc)/ts`.
const TEMP_SCALE_C: f64 = 20.0;

/// What the joint fit of one axis can support with these sessions: (groups with rotations
/// about the axis, all groups).
pub fn support(
    sessions: &[Session],
    groups: &[Vec<usize>],
    subset: &[usize],
    axis: usize,
) -> (usize, usize) {
    let in_subset = |i: &usize| subset.contains(i);
    let rot = groups
        .iter()
        .filter(|g| {
            g.iter()
                .filter(|i| in_subset(i))
                .any(|&i| sessions[i].rotates_about(axis))
        })
        .count();
    let all = groups.iter().filter(|g| g.iter().any(in_subset)).count();
    (rot, all)
}

/// Joint least squares for one axis over the sessions `subset`:
/// `true = Σ_j s_j u^j · m − Σ_j b_j u^j`, `u = (T − tc)/ts`, every sample with its own
/// temperature.
///
/// Samples within a session are not independent: bias instability and rate random walk
/// give each session its own slowly varying offset. The error model is therefore a random
/// effect: residual = session offset (variance τ²) + white noise (variance σ_g² in session
/// g). Each session enters through its mean equation, `mean(x)ᵀβ = mean(y)`, weighted by
/// the inverse variance of its mean, `1/(σ_g²/n_g + τ²)`: regressing sample by sample
/// would also fit the within-session scatter of the noisy measured rate, an
/// errors-in-variables regression that shrinks S towards zero (by σ_m²/m̄² of each
/// session: 2 % for six static poses beside one hand turn). σ_g² is the within-session
/// residual variance (sample by sample), τ² the
/// method-of-moments estimate from the session mean residuals (G − p degrees of freedom),
/// iterated. The covariance is the sandwich `A⁻¹ [Σ_g w_g² (σ_g² Σxxᵀ + τ² ΣxΣxᵀ)] A⁻¹`
/// with `A = Σ_g w_g Σxxᵀ`: an offset that a high-leverage session (one of two rotations
/// setting S) cannot reveal in its own residual still widens the errors. Coefficients are
/// returned in ascending powers of T.
///
/// A turn by a known angle θ over n samples (duration D) is one equation, its mean:
/// `mean(S(T)·m − B(T)) = θ/D`, since only the integral of the rate is known. Its σ_g² is
/// the pooled white-noise variance of the other sessions plus `n (u_θ/D)²` for the angle's
/// own uncertainty u_θ, so its mean has the variance of an integrated angle. In the
/// diagonal model a turn enters only the axes it turns about: on the others it would say
/// no more than a static session and carry the turn's misalignment into their bias.
///
/// With `orders.fixed_sensitivity` S(T) is given and only B(T) is fitted: each sample's
/// target becomes `true − S(T)·m`.
pub fn fit_joint_axis(
    sessions: &[Session],
    subset: &[usize],
    axis: usize,
    orders: Orders,
) -> Result<AxisFit, CalError> {
    let fixed = orders.fixed_sensitivity;
    let ps = if fixed.is_some() {
        0
    } else {
        orders.sensitivity + 1
    };
    let pb = orders.bias + 1;
    // a cross-axis term on axis j is fitted only where a rotation about j alone shows it
    let others: Vec<usize> = [(axis + 1) % 3, (axis + 2) % 3]
        .into_iter()
        .filter(|&j| orders.cross && subset.iter().any(|&i| sessions[i].rotates_about_only(j)))
        .collect();
    let pc = others.len();
    let pr = usize::from(orders.rate_window.is_some());
    let p = ps + pb + pc + pr;
    if orders.sensitivity + 1 > MAX_COEFFS || pb > MAX_COEFFS {
        return Err(OptionConflict::OrderAboveMax {
            max: MAX_COEFFS - 1,
        }
        .into());
    }
    let subset: Vec<usize> = subset
        .iter()
        .copied()
        .filter(|&i| !sessions[i].is_turn() || orders.cross || sessions[i].rotates_about(axis))
        .collect();
    let (tsum, tn) = subset.iter().fold((0.0, 0usize), |(s, n), &i| {
        (
            s + sessions[i].temp_c.iter().sum::<f64>(),
            n + sessions[i].len(),
        )
    });
    let tc = tsum / tn.max(1) as f64;
    let feats = |m3: [f64; 3], t: f64, rate_c_per_min: f64, out: &mut [f64]| {
        let m = m3[axis];
        for (k, &j) in others.iter().enumerate() {
            out[ps + pb + k] = m3[j];
        }
        if pr == 1 {
            out[ps + pb + pc] = -rate_c_per_min;
        }
        let u = (t - tc) / TEMP_SCALE_C;
        let mut up = 1.0;
        for j in 0..ps.max(pb) {
            if j < ps {
                out[j] = up * m;
            }
            if j < pb {
                out[ps + j] = -up;
            }
            up *= u;
        }
    };
    // per-session sufficient statistics: Σxxᵀ, Σx, Σxy, Σy, Σy², n; the normal equations
    // use each session's mean equation (sxx = n x̄x̄ᵀ, …), the within-session variance the
    // sample-by-sample sums (wxx, wxy, wyy)
    struct Stats {
        sxx: Vec<Vec<f64>>,
        sx: Vec<f64>,
        sxy: Vec<f64>,
        sy: f64,
        syy: f64,
        wxx: Vec<Vec<f64>>,
        wxy: Vec<f64>,
        wyy: f64,
        n: f64,
        /// A turn: only the mean is an observation; its per-sample variance is set, not
        /// estimated.
        turn: Option<f64>,
    }
    let mut x = vec![0.0; p];
    let stats: Vec<Stats> = subset
        .iter()
        .map(|&i| {
            let s = &sessions[i];
            let y_true = s.true_rate_dps()[axis];
            let mut st = Stats {
                sxx: vec![vec![0.0; p]; p],
                sx: vec![0.0; p],
                sxy: vec![0.0; p],
                sy: 0.0,
                syy: 0.0,
                wxx: Vec::new(),
                wxy: Vec::new(),
                wyy: 0.0,
                n: s.len() as f64,
                turn: None,
            };
            for k in 0..s.len() {
                let m3 = [s.rate_dps[0][k], s.rate_dps[1][k], s.rate_dps[2][k]];
                let t = s.temp_c[k];
                let rate = orders
                    .rate_window
                    .map_or(0.0, |w| s.temp_rate_c_per_min[k][w]);
                feats(m3, t, rate, &mut x);
                let y = y_true - fixed.map_or(0.0, |f| f.eval(t) * m3[axis]);
                st.sy += y;
                st.syy += y * y;
                for r in 0..p {
                    st.sx[r] += x[r];
                    st.sxy[r] += x[r] * y;
                    for c in 0..=r {
                        st.sxx[r][c] += x[r] * x[c];
                    }
                }
            }
            for r in 0..p {
                for c in r + 1..p {
                    st.sxx[r][c] = st.sxx[c][r];
                }
            }
            // the mean alone: Σxxᵀ → n x̄x̄ᵀ, Σxy → n x̄ȳ, Σy² → n ȳ²
            let n = st.n;
            st.wxx = st.sxx.clone();
            st.wxy = st.sxy.clone();
            st.wyy = st.syy;
            for r in 0..p {
                for c in 0..p {
                    st.sxx[r][c] = st.sx[r] * st.sx[c] / n;
                }
                st.sxy[r] = st.sx[r] * st.sy / n;
            }
            st.syy = st.sy * st.sy / n;
            if let crate::manifest::Truth::Angle {
                uncertainty_deg, ..
            } = s.truth
            {
                st.turn = Some(n * (uncertainty_deg / s.duration_s()).powi(2));
            }
            st
        })
        .collect();
    let dot = |a: &[f64], b: &[f64]| a.iter().zip(b).map(|(x, y)| x * y).sum::<f64>();
    // residual mean and within-session variance of each session for coefficients β
    let resid = |beta: &[f64]| -> Vec<(f64, f64)> {
        stats
            .iter()
            .map(|st| {
                let mean = (st.sy - dot(&st.sx, beta)) / st.n;
                let ss = st.wyy - 2.0 * dot(&st.wxy, beta) + dot(beta, &mat_vec(&st.wxx, beta)); // Σ r²
                let var = ((ss - st.n * mean * mean) / (st.n - 1.0).max(1.0)).max(0.0);
                (mean, var)
            })
            .collect()
    };
    let g = stats.len();
    let mut sigma2: Vec<f64> = vec![1.0; g];
    let mut tau2 = 0.0f64;
    let mut beta = vec![0.0; p];
    let mut ainv = Vec::new();
    let mut weights = vec![1.0; g];
    for iter in 0..10 {
        let mut a = vec![vec![0.0; p]; p];
        let mut b = vec![0.0; p];
        for (k, st) in stats.iter().enumerate() {
            let w = weights[k];
            for r in 0..p {
                b[r] += w * st.sxy[r];
                for cc in 0..p {
                    a[r][cc] += w * st.sxx[r][cc];
                }
            }
        }
        ainv = spd_inverse(&a).ok_or_else(|| {
            CalError::from(Shortfall::Underdetermined {
                axis: AXES[axis],
                sensitivity_order: fixed.is_none().then_some(orders.sensitivity),
                bias_order: orders.bias,
            })
        })?;
        beta = mat_vec(&ainv, &b);
        let r = resid(&beta);
        for (k, &(_, v)) in r.iter().enumerate() {
            if stats[k].turn.is_none() {
                sigma2[k] = v.max(1e-12);
            }
        }
        // white noise of a turn: the pooled within-session variance of the others
        let (pool, pool_n) = stats
            .iter()
            .zip(&sigma2)
            .filter(|(st, _)| st.turn.is_none())
            .fold((0.0, 0.0), |(a, n), (st, v)| (a + v * st.n, n + st.n));
        for (k, st) in stats.iter().enumerate() {
            if let Some(angle_var) = st.turn {
                sigma2[k] = (if pool_n > 0.0 { pool / pool_n } else { 0.0 } + angle_var).max(1e-12);
            }
        }
        let new_tau2 = if g > p {
            let excess: f64 = r
                .iter()
                .zip(&stats)
                .filter(|(_, st)| st.turn.is_none())
                .map(|(&(m, v), st)| m * m - v / st.n)
                .sum();
            (excess / (g - p) as f64).max(0.0)
        } else {
            0.0
        };
        let converged = iter > 0 && (new_tau2 - tau2).abs() <= 1e-6 * tau2.max(1e-18);
        tau2 = new_tau2;
        for (k, st) in stats.iter().enumerate() {
            weights[k] = 1.0 / (sigma2[k] + st.n * tau2);
        }
        if converged {
            break;
        }
    }
    // sandwich covariance under the random-effect model
    let mut meat = vec![vec![0.0; p]; p];
    for (k, st) in stats.iter().enumerate() {
        let w2 = weights[k] * weights[k];
        for r in 0..p {
            for cc in 0..p {
                meat[r][cc] += w2 * (sigma2[k] * st.sxx[r][cc] + tau2 * st.sx[r] * st.sx[cc]);
            }
        }
    }
    // A⁻¹ is symmetric: A⁻¹ M A⁻¹ = A⁻¹ M (A⁻¹)ᵀ
    let cov = congruence(&ainv, &meat);
    let coef = beta;
    // to ascending powers of T: c = J a, cov_c = J cov Jᵀ (block-diagonal J)
    let js = unscale_matrix(orders.sensitivity, tc, TEMP_SCALE_C);
    let jb = unscale_matrix(orders.bias, tc, TEMP_SCALE_C);
    let mut jfull = vec![vec![0.0; p]; p];
    for r in 0..ps {
        jfull[r][..ps].copy_from_slice(&js[r]);
    }
    for r in 0..pb {
        jfull[ps + r][ps..ps + pb].copy_from_slice(&jb[r]);
    }
    for r in ps + pb..p {
        jfull[r][r] = 1.0;
    }

    let c = mat_vec(&jfull, &coef);
    let cov_c = congruence(&jfull, &cov);
    let se: Vec<f64> = (0..p).map(|i| cov_c[i][i].max(0.0).sqrt()).collect();
    let rate_term = orders.rate_window.map(|w| RateFit {
        window_s: crate::manifest::RATE_WINDOWS_S[w],
        bias_dps_per_c_per_min: c[p - 1],
        stderr: se[p - 1],
    });
    let mut cross = vec![0.0; 3];
    let mut cross_stderr = vec![0.0; 3];
    if orders.cross {
        cross_stderr = (0..3)
            .map(|j| if j == axis { 0.0 } else { f64::NAN })
            .collect();
    }
    for (k, &j) in others.iter().enumerate() {
        cross[j] = c[ps + pb + k];
        cross_stderr[j] = se[ps + pb + k];
    }
    let Some(f) = fixed else {
        return Ok(AxisFit {
            sensitivity: c[..ps].to_vec(),
            bias_dps: c[ps..ps + pb].to_vec(),
            sensitivity_stderr: se[..ps].to_vec(),
            bias_stderr_dps: se[ps..ps + pb].to_vec(),
            cross,
            cross_stderr,
            cov: cov_c,
            session_scatter_dps: tau2.sqrt(),
            rate_term,
        });
    };
    // S(T) given: its coefficients lead the covariance with zero variance here (the
    // caller adds what the source knew of them)
    let fs = f.coeffs().len();
    let mut cov = vec![vec![0.0; fs + p]; fs + p];
    for r in 0..p {
        cov[fs + r][fs..].copy_from_slice(&cov_c[r]);
    }
    Ok(AxisFit {
        sensitivity: f.coeffs().to_vec(),
        bias_dps: c[..pb].to_vec(),
        sensitivity_stderr: vec![f64::NAN; fs],
        bias_stderr_dps: se[..pb].to_vec(),
        cross,
        cross_stderr,
        cov,
        session_scatter_dps: tau2.sqrt(),
        rate_term,
    })
}

/// Calibration error (calibrated − true, deg/s) of every sample of `s` on `axis` with
/// `cal`, its extrapolation policy applied outside its range. A turn by a known angle has
/// no true rate sample by sample: each of its samples carries the turn's mean error,
/// (calibrated angle − true angle) / duration.
pub fn errors(s: &Session, axis: usize, cal: &Calibration) -> Vec<f64> {
    let yt = s.true_rate_dps()[axis];
    let rate = cal.rate_term.map(|r| {
        (
            crate::manifest::nearest_rate_window(r.window_s),
            r.bias_dps_per_c_per_min[axis],
        )
    });
    let e: Vec<f64> = (0..s.len())
        .map(|k| {
            let (p, _) = cal.temp_point(s.temp_c[k]);
            let h = rate.map_or(0.0, |(w, h)| h * s.temp_rate_c_per_min[k][w]);
            cal.axes[axis].apply3_at(
                axis,
                [s.rate_dps[0][k], s.rate_dps[1][k], s.rate_dps[2][k]],
                p,
            ) - h
                - yt
        })
        .collect();
    as_known(s, e)
}

/// One axis's model, clamped to `temp_range_c`, as a calibration for [`errors`] (with the
/// axis's hysteresis term on every axis, if it has one).
pub fn clamped(axis: AxisCal, temp_range_c: [f64; 2]) -> Calibration {
    Calibration {
        temp_range_c,
        extrapolation: Extrapolation::Clamp,
        axes: [axis; 3],
        rate_term: None,
    }
}

impl AxisFit {
    /// This axis's fit, clamped to `temp_range_c`, as a calibration for [`errors`]: its
    /// model on every axis, with its hysteresis term if it has one.
    pub fn clamped(&self, temp_range_c: [f64; 2]) -> Calibration {
        Calibration {
            rate_term: self.rate_term.map(|r| gyrocal_model::RateTerm {
                window_s: r.window_s,
                bias_dps_per_c_per_min: [r.bias_dps_per_c_per_min; 3],
            }),
            ..clamped(self.model(), temp_range_c)
        }
    }
}

/// Errors of `s` sample by sample as its truth knows them: as they are, or for a turn,
/// whose rate is known only on average, the mean error on every sample.
pub(crate) fn as_known(s: &Session, e: Vec<f64>) -> Vec<f64> {
    if s.is_turn() {
        vec![mean(&e); e.len()]
    } else {
        e
    }
}

/// One candidate's leave-one-temperature-out score.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CvCandidate {
    /// Orders tried.
    pub orders: Orders,
    /// RMS over the held-out sessions of their mean calibration error (sample-weighted), deg/s.
    pub rms_dps: f64,
    /// The held-out mean square error beyond what the fold fits' coefficient covariance
    /// and the held-out sessions' own white noise explain (sample-weighted), deg/s²: the
    /// model error cross-validation shows (may be negative: none).
    pub excess_dps2: f64,
    /// Folds (temperatures) that could be held out.
    pub folds: usize,
}

/// The sessions outside temperature group `gi`.
pub fn without_group(groups: &[Vec<usize>], gi: usize) -> Vec<usize> {
    groups
        .iter()
        .enumerate()
        .filter(|(k, _)| *k != gi)
        .flat_map(|(_, g)| g.iter().copied())
        .collect()
}

/// Temperature groups that can be held out while the rest still determines S(T) of order
/// `max.sensitivity` and B(T) of order `max.bias` for `axis`.
pub fn valid_folds(
    sessions: &[Session],
    groups: &[Vec<usize>],
    axis: usize,
    max: Orders,
) -> Vec<usize> {
    (0..groups.len())
        .filter(|&gi| {
            let (rot, all) = support(sessions, groups, &without_group(groups, gi), axis);
            (max.fixed_sensitivity.is_some() || rot > max.sensitivity) && all > max.bias
        })
        .collect()
}

/// Leave-one-temperature-out cross-validation of the joint fit for one axis: each
/// temperature group in `folds` is held out in turn, the model refitted on the rest and
/// the held-out sessions calibrated; the score is the RMS of their mean errors, weighted by
/// their samples. Candidates are compared on the same folds. Beside it, the excess of each
/// held-out mean error's square over its expected variance, `ē² − (gᵀΣ_fold g + s²/n)`
/// (the fold fit's prediction variance at the session's mean rate and temperature, and
/// the variance of the session's mean from its white noise), is the model error.
pub fn cross_validate(
    sessions: &[Session],
    groups: &[Vec<usize>],
    folds: &[usize],
    axis: usize,
    orders: Orders,
    temp_range_c: [f64; 2],
) -> CvCandidate {
    let mut sq = 0.0;
    let mut excess = 0.0;
    let mut n = 0usize;
    let mut done = 0;
    for &gi in folds {
        let g = &groups[gi];
        let train = without_group(groups, gi);
        let Ok(f) = fit_joint_axis(sessions, &train, axis, orders) else {
            continue;
        };
        done += 1;
        // each held-out session by its mean error: the white noise, the same under every
        // model, averages out and the score sees the model's error
        for &i in g {
            let s = &sessions[i];
            let e = errors(s, axis, &f.clamped(temp_range_c));
            let k = e.len().max(1) as f64;
            let m = e.iter().sum::<f64>() / k;
            let white = if s.is_turn() {
                0.0
            } else {
                e.iter().map(|v| (v - m) * (v - m)).sum::<f64>() / (k - 1.0).max(1.0) / k
            };
            let coef = f
                .prediction_se(mean(&s.rate_dps[axis]), s.mean_temp_c())
                .powi(2);
            sq += e.len() as f64 * m * m;
            excess += e.len() as f64 * (m * m - coef - white);
            n += e.len();
        }
    }
    let per = |v: f64| if n > 0 { v / n as f64 } else { f64::NAN };
    CvCandidate {
        orders,
        rms_dps: per(sq).sqrt(),
        excess_dps2: per(excess),
        folds: done,
    }
}
