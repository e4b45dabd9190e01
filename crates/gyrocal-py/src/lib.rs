//! # gyrocal-py — the native module behind `import gyrocal`
//!
//! Thin PyO3 bindings over the workspace crates: every number Python sees is computed by
//! gyrocal-stats, gyrocal-noise, gyrocal-cal or gyrocal-sim, the same code as the
//! `gyrocal` binary's. The Python package (`python/gyrocal`) adds argument handling,
//! result objects and the allantools-compatible names on top, and no arithmetic.
//!
//! Arrays arrive as contiguous float64 NumPy arrays (read in place, no copy) and leave as
//! NumPy arrays that own the Rust vectors' memory. Long computations release the GIL.
//! Bad input raises `ValueError` with the message the command line prints.

use gyrocal_stats::edf;
use gyrocal_stats::mask::Mask;
use gyrocal_stats::noise_id;
use gyrocal_stats::psd::{psd_to_allan, PsdKind};
use gyrocal_stats::realtime::{Realtime, RealtimeKind};
use gyrocal_stats::{DevPoint, Stat};
use numpy::{IntoPyArray, PyArray1, PyArray2, PyReadonlyArray1, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use std::path::Path;

type Array<'py> = Bound<'py, PyArray1<f64>>;

fn value_error(msg: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(msg.to_string())
}

/// An input error with its remedy in this package's keywords ([`gyrocal_io::Remedy`]).
fn input_error(e: gyrocal_io::InputError) -> PyErr {
    use gyrocal_io::Remedy;
    let keyword = match e.remedy {
        Some(Remedy::SampleRate) => Some("rate=HZ"),
        Some(Remedy::AllowGaps) => Some("allow_gaps=True"),
        Some(Remedy::Column | Remedy::ColumnNames) => Some("columns=[...]"),
        _ => None,
    };
    match keyword {
        Some(k) => value_error(format!("{e} ({k})")),
        None => value_error(e),
    }
}

/// The input array as a slice (the Python layer hands over contiguous float64 arrays).
fn slice<'a>(a: &'a PyReadonlyArray1<'_, f64>, what: &str) -> PyResult<&'a [f64]> {
    a.as_slice()
        .map_err(|_| value_error(format!("{what}: expected a contiguous float64 array")))
}

fn stat_of(name: &str) -> PyResult<Stat> {
    name.parse::<Stat>().map_err(value_error)
}

fn arr(py: Python<'_>, v: Vec<f64>) -> Array<'_> {
    v.into_pyarray(py)
}

fn rate_ok(rate_hz: f64) -> PyResult<()> {
    if rate_hz.is_finite() && rate_hz > 0.0 {
        Ok(())
    } else {
        Err(value_error(format!(
            "rate: {rate_hz} Hz is not a positive, finite sample rate"
        )))
    }
}

/// (m, τ = m/rate) as float arrays, allantools' pair.
fn factors_and_taus<'py>(py: Python<'py>, ms: &[usize], rate: f64) -> (Array<'py>, Array<'py>) {
    (
        arr(py, ms.iter().map(|&m| m as f64).collect()),
        arr(py, ms.iter().map(|&m| m as f64 / rate).collect()),
    )
}

/// Rows of K values as K column arrays.
fn columns<'py, const K: usize>(py: Python<'py>, rows: &[[f64; K]]) -> [Array<'py>; K] {
    std::array::from_fn(|k| arr(py, rows.iter().map(|r| r[k]).collect()))
}

/// A τ request: a keyword ("all", "octave", "decade", "log10") or seconds.
#[derive(FromPyObject)]
enum Taus<'py> {
    Keyword(String),
    Seconds(PyReadonlyArray1<'py, f64>),
}

impl Taus<'_> {
    /// The τ list in seconds for a series of `len` points.
    fn seconds(&self, len: usize, rate_hz: f64) -> PyResult<Vec<f64>> {
        match self {
            Taus::Keyword(k) => gyrocal_stats::keyword_taus(k, len, rate_hz).ok_or_else(|| {
                value_error(format!(
                    "taus: unknown keyword '{k}' (expected all, octave, decade, log10 or a list of seconds)"
                ))
            }),
            Taus::Seconds(a) => Ok(slice(a, "taus")?.to_vec()),
        }
    }
}

/// allantools' `tau_generator`: (m, τ in s) for a series of `len` points.
#[pyfunction]
#[pyo3(signature = (len, rate, taus, even=false, maximum_m=None))]
fn tau_generator<'py>(
    py: Python<'py>,
    len: usize,
    rate: f64,
    taus: Taus<'py>,
    even: bool,
    maximum_m: Option<f64>,
) -> PyResult<(Array<'py>, Array<'py>)> {
    rate_ok(rate)?;
    let ms = gyrocal_stats::factors_of_taus(&taus.seconds(len, rate)?, len, rate, even, maximum_m);
    Ok(factors_and_taus(py, &ms, rate))
}

/// allantools' `tau_reduction`: at most `per_decade` factors per decade.
#[pyfunction]
fn tau_reduction<'py>(
    py: Python<'py>,
    ms: Vec<usize>,
    rate: f64,
    per_decade: f64,
) -> PyResult<(Array<'py>, Array<'py>)> {
    rate_ok(rate)?;
    let kept = gyrocal_stats::reduce_factors(&ms, per_decade);
    Ok(factors_and_taus(py, &kept, rate))
}

/// Rate to phase: `[0, cumsum(y − mean y)·τ0]` (allantools `frequency2phase`).
#[pyfunction]
fn frequency_to_phase<'py>(
    py: Python<'py>,
    freq: PyReadonlyArray1<'py, f64>,
    rate: f64,
) -> PyResult<Array<'py>> {
    rate_ok(rate)?;
    let y = slice(&freq, "data")?;
    Ok(arr(py, py.detach(|| gyrocal_stats::rate_to_phase(y, rate))))
}

/// Phase to rate: `rate·diff(x)` (allantools `phase2frequency`).
#[pyfunction]
fn phase_to_frequency<'py>(
    py: Python<'py>,
    phase: PyReadonlyArray1<'py, f64>,
    rate: f64,
) -> PyResult<Array<'py>> {
    rate_ok(rate)?;
    let x = slice(&phase, "data")?;
    Ok(arr(py, gyrocal_stats::phase_to_rate(x, rate)))
}

/// The allantools error column of one point: `dev/√n`, except TIE rms (0, as allantools)
/// and Theo1 (`dev/√(N−m)`, its number of outer terms).
fn simple_error(stat: Stat, p: &DevPoint, n_phase: usize) -> f64 {
    match stat {
        Stat::Tierms => 0.0,
        Stat::Theo1 => p.dev / ((n_phase - p.m) as f64).sqrt(),
        _ => p.dev / (p.n as f64).sqrt(),
    }
}

/// One statistic with allantools' conventions: (τ, dev, err, n), τ = m·τ0 for every
/// statistic (Theo1 too), points with n < 2 left out.
#[pyfunction]
fn deviation<'py>(
    py: Python<'py>,
    stat: &str,
    phase: PyReadonlyArray1<'py, f64>,
    rate: f64,
    taus: Taus<'py>,
) -> PyResult<(Array<'py>, Array<'py>, Array<'py>, Array<'py>)> {
    rate_ok(rate)?;
    let stat = stat_of(stat)?;
    let x = slice(&phase, "data")?;
    let len = gyrocal_stats::series_len(stat, x.len());
    let ms = gyrocal_stats::stat_factors_of_taus(stat, &taus.seconds(len, rate)?, x.len(), rate);
    let pts = py.detach(|| gyrocal_stats::deviations(stat, x, rate, &ms));
    let rows: Vec<[f64; 4]> = pts
        .iter()
        .map(|p| {
            let err = simple_error(stat, p, x.len());
            [p.m as f64 / rate, p.dev, err, p.n as f64]
        })
        .collect();
    let [t, d, e, n] = columns(py, &rows);
    Ok((t, d, e, n))
}

/// A full analysis (gyrocal's own conventions) of rate (`is_phase` false) or phase data:
/// τ, dev, n, noise α, EDF and the interval. A NaN or infinity is refused, naming the
/// sample, unless `allow_gaps`: then NaN marks missing samples and ADEV/OADEV are the
/// gap-tolerant estimates, without intervals (as `gyrocal allan --allow-gaps`).
#[pyfunction]
#[pyo3(signature = (stat, data, rate, taus, ci, is_phase, allow_gaps=false))]
#[allow(clippy::too_many_arguments)]
fn analyze<'py>(
    py: Python<'py>,
    stat: &str,
    data: PyReadonlyArray1<'py, f64>,
    rate: f64,
    taus: Taus<'py>,
    ci: f64,
    is_phase: bool,
    allow_gaps: bool,
) -> PyResult<Bound<'py, pyo3::types::PyDict>> {
    rate_ok(rate)?;
    if !(ci > 0.0 && ci < 1.0) {
        return Err(value_error(format!(
            "ci: {ci} is not a confidence level between 0 and 1"
        )));
    }
    let stat = stat_of(stat)?;
    let x = slice(&data, "data")?;
    let data = if is_phase {
        gyrocal_stats::SeriesData::Phase(std::borrow::Cow::Borrowed(x))
    } else {
        gyrocal_stats::SeriesData::Rate(std::borrow::Cow::Borrowed(x))
    };
    let n_phase = data.phase_points();
    let len = gyrocal_stats::series_len(stat, n_phase);
    let ms = gyrocal_stats::stat_factors_of_taus(stat, &taus.seconds(len, rate)?, n_phase, rate);
    let spec = gyrocal_stats::SeriesSpec {
        stat,
        rate_hz: rate,
        ci_level: ci,
        allow_gaps,
    };
    let rows = py
        .detach(|| gyrocal_stats::analyze_series(data, &spec, &ms))
        .map_err(|e| match e {
            gyrocal_stats::SeriesError::Missing { .. } => value_error(format!(
                "data: {e}; pass allow_gaps=True for the gap-tolerant ADEV/OADEV"
            )),
            gyrocal_stats::SeriesError::NoGapEstimator { .. } => {
                value_error(format!("allow_gaps: {e}"))
            }
            e => value_error(format!("data: {e}")),
        })?
        .rows;
    let nan = |v: Option<f64>| v.unwrap_or(f64::NAN);
    let d = pyo3::types::PyDict::new(py);
    d.set_item("m", arr(py, rows.iter().map(|r| r.m as f64).collect()))?;
    d.set_item("tau", arr(py, rows.iter().map(|r| r.tau_s).collect()))?;
    d.set_item("dev", arr(py, rows.iter().map(|r| r.dev).collect()))?;
    d.set_item("n", arr(py, rows.iter().map(|r| r.n as f64).collect()))?;
    d.set_item(
        "alpha",
        arr(
            py,
            rows.iter()
                .map(|r| nan(r.noise.map(|n| f64::from(n.alpha))))
                .collect(),
        ),
    )?;
    d.set_item("edf", arr(py, rows.iter().map(|r| nan(r.edf)).collect()))?;
    d.set_item(
        "ci_low",
        arr(py, rows.iter().map(|r| nan(r.ci_low)).collect()),
    )?;
    d.set_item(
        "ci_high",
        arr(py, rows.iter().map(|r| nan(r.ci_high)).collect()),
    )?;
    Ok(d)
}

/// MTIE at τ = 2^k·τ0 (allantools `mtie_phase_fast`: the series cut to 2^K points, windows of
/// 2^(k+1) points): (τ in samples, dev, 0, n).
#[pyfunction]
fn mtie_fast<'py>(
    py: Python<'py>,
    phase: PyReadonlyArray1<'py, f64>,
) -> PyResult<(Array<'py>, Array<'py>, Array<'py>, Array<'py>)> {
    let x = slice(&phase, "data")?;
    if x.len() < 2 {
        return Err(value_error("data: MTIE needs at least 2 phase points"));
    }
    let k_max = x.len().ilog2();
    let x = &x[..1usize << k_max];
    let mut taus = Vec::new();
    let mut devs = Vec::new();
    let mut ns = Vec::new();
    for k in 0..k_max {
        let window = 1usize << (k + 1);
        if x.len() + 1 < window + 2 {
            break; // one window left: n < 2, left out as every statistic's
        }
        let (dev, _) = gyrocal_stats::mtie(x, window - 1);
        taus.push((1u64 << k) as f64);
        devs.push(dev);
        ns.push((x.len() - window + 1) as f64);
    }
    let zeros = vec![0.0; taus.len()];
    Ok((arr(py, taus), arr(py, devs), arr(py, zeros), arr(py, ns)))
}

/// GCODEV (Groslambert covariance) of two phase series: (τ, dev, err, n, covariance).
#[pyfunction]
#[allow(clippy::type_complexity)]
fn gcodev<'py>(
    py: Python<'py>,
    phase_1: PyReadonlyArray1<'py, f64>,
    phase_2: PyReadonlyArray1<'py, f64>,
    rate: f64,
    taus: Taus<'py>,
) -> PyResult<(Array<'py>, Array<'py>, Array<'py>, Array<'py>, Array<'py>)> {
    rate_ok(rate)?;
    let (x1, x2) = (slice(&phase_1, "data_1")?, slice(&phase_2, "data_2")?);
    let len = x1.len().min(x2.len());
    let ms = gyrocal_stats::factors_of_taus(&taus.seconds(len, rate)?, len, rate, false, None);
    let rows: Vec<[f64; 5]> = ms
        .into_iter()
        .filter_map(|m| {
            let (dev, cov, n) = gyrocal_stats::groslambert(x1, x2, 1.0 / rate, m);
            (n >= 2).then(|| [m as f64 / rate, dev, dev / (n as f64).sqrt(), n as f64, cov])
        })
        .collect();
    let [a, b, c, d, e] = columns(py, &rows);
    Ok((a, b, c, d, e))
}

/// Gap-resistant OADEV (allantools `gradev`): NaN phase points are skipped; the interval is
/// the chi-square one on the "simple" EDF (SP 1065, Stable32) for noise `alpha` (None: N−1
/// degrees of freedom) over the N valid points. (τ, dev, ci_low, ci_high, n).
#[pyfunction]
#[pyo3(signature = (phase, rate, taus, ci, alpha=None))]
#[allow(clippy::type_complexity)]
fn gradev<'py>(
    py: Python<'py>,
    phase: PyReadonlyArray1<'py, f64>,
    rate: f64,
    taus: Taus<'py>,
    ci: f64,
    alpha: Option<i32>,
) -> PyResult<(Array<'py>, Array<'py>, Array<'py>, Array<'py>, Array<'py>)> {
    rate_ok(rate)?;
    let x = slice(&phase, "data")?;
    let ms =
        gyrocal_stats::factors_of_taus(&taus.seconds(x.len(), rate)?, x.len(), rate, false, None);
    let valid = x.iter().filter(|v| !v.is_nan()).count();
    let rows: Vec<[f64; 5]> = ms
        .into_iter()
        .filter_map(|m| {
            let (dev, n) = gyrocal_stats::allan(x, 1.0 / rate, m, 1);
            (n >= 2).then(|| {
                let e = edf::simple(alpha, m, valid);
                let (lo, hi) = gyrocal_stats::confidence_interval(dev, e, ci);
                [m as f64 / rate, dev, lo, hi, n as f64]
            })
        })
        .collect();
    let [a, b, c, d, e] = columns(py, &rows);
    Ok((a, b, c, d, e))
}

/// ADEV or MDEV from a one-sided rate PSD at frequencies k·df: (τ, dev).
#[pyfunction]
fn psd2allan<'py>(
    py: Python<'py>,
    s_y: PyReadonlyArray1<'py, f64>,
    df: f64,
    kind: &str,
    base: f64,
) -> PyResult<(Array<'py>, Array<'py>)> {
    let s = slice(&s_y, "S_y")?;
    let kind = match kind.chars().next().map(|c| c.to_ascii_lowercase()) {
        Some('a') => PsdKind::Adev,
        Some('m') => PsdKind::Mdev,
        _ => {
            return Err(value_error(format!(
                "kind: '{kind}' is neither adev nor mdev"
            )))
        }
    };
    if s.len() < 4 {
        return Err(value_error("S_y: at least 4 PSD values are needed"));
    }
    if !(df > 0.0 && df.is_finite()) {
        return Err(value_error(format!(
            "f: frequency step {df} is not positive"
        )));
    }
    let (t, d) = py.detach(|| psd_to_allan(s, df, kind, base));
    Ok((arr(py, t), arr(py, d)))
}

/// An EDF as Python sees it: NaN where the formula gives no positive, finite number.
fn edf_value(v: Option<f64>) -> f64 {
    v.filter(|e| e.is_finite() && *e > 0.0).unwrap_or(f64::NAN)
}

/// Greenhall–Riley EDF (allantools `edf_greenhall`); NaN where undefined.
#[pyfunction]
fn edf_greenhall(alpha: i32, d: u32, m: usize, n: usize, overlapping: bool, modified: bool) -> f64 {
    edf_value(edf::greenhall(alpha, d, m, n, overlapping, modified))
}

/// TOTDEV EDF with allantools' convention: SP 1065 Table 7 for α = 0, −1, −2, the simple
/// EDF otherwise.
#[pyfunction]
fn edf_totdev(n: usize, m: usize, alpha: i32) -> f64 {
    match alpha {
        -2..=0 => edf_value(edf::totdev(alpha, m, n)),
        _ => edf_value(Some(edf::simple(Some(alpha), m, n))),
    }
}

/// MTOTDEV EDF, SP 1065 Table 8; NaN outside α = 2 … −2.
#[pyfunction]
fn edf_mtotdev(n: usize, m: usize, alpha: i32) -> f64 {
    edf_value(edf::mtotdev(alpha, m, n))
}

/// The simple EDF (allantools `edf_simple`).
#[pyfunction]
#[pyo3(signature = (n, m, alpha=None))]
fn edf_simple(n: usize, m: usize, alpha: Option<i32>) -> f64 {
    edf_value(Some(edf::simple(alpha, m, n)))
}

/// gyrocal's EDF for `stat`; NaN where undefined.
#[pyfunction]
fn edf_of(stat: &str, alpha: i32, m: usize, n: usize) -> PyResult<f64> {
    Ok(edf_value(edf::edf(stat_of(stat)?, alpha, m, n)))
}

/// Chi-square interval (SP 1065 eq. 45): (low, high).
#[pyfunction]
fn confidence_interval(dev: f64, edf: f64, ci: f64) -> (f64, f64) {
    gyrocal_stats::confidence_interval(dev, edf, ci)
}

/// Lag-1 ACF noise identification: (α int, α, d, ρ), or None below 30 points.
#[pyfunction]
fn autocorr_noise_id(
    py: Python<'_>,
    data: PyReadonlyArray1<'_, f64>,
    af: usize,
    phase: bool,
    dmin: u32,
    dmax: u32,
) -> PyResult<Option<(i32, f64, u32, f64)>> {
    let x = slice(&data, "data")?;
    Ok(py
        .detach(|| noise_id::acf_detail(x, af, phase, dmin, dmax))
        .map(|a| (a.alpha, a.alpha_float, a.d, a.rho)))
}

/// B1 (with R(n)) noise identification on phase data: α, or None with under 4 averages.
#[pyfunction]
fn b1_noise_id(phase: PyReadonlyArray1<'_, f64>, af: usize, rate: f64) -> PyResult<Option<i32>> {
    rate_ok(rate)?;
    let x = slice(&phase, "data")?;
    Ok(noise_id::b1_noise_id(x, 1.0 / rate, af.max(1)).map(|n| n.alpha))
}

/// Noise identification as gyrocal does it (ACF with ≥ 30 points, else B1/R(n)):
/// (α, method name) or None.
#[pyfunction]
fn identify_noise(
    phase: PyReadonlyArray1<'_, f64>,
    rate: f64,
    af: usize,
    dmax: u32,
) -> PyResult<Option<(i32, String)>> {
    rate_ok(rate)?;
    let x = slice(&phase, "data")?;
    Ok(noise_id::identify(x, 1.0 / rate, af.max(1), dmax)
        .map(|n| (n.alpha, format!("{:?}", n.method).to_lowercase())))
}

/// Barnes' theoretical B1 ratio (SP 1065 Table 4).
#[pyfunction]
fn b1_theory(n: f64, mu: i32) -> f64 {
    noise_id::b1_theory(n, mu)
}

/// An ITU-T mask (`prc_tdev`, …) at each τ in seconds.
#[pyfunction]
fn mask<'py>(py: Python<'py>, name: &str, taus: Vec<f64>) -> PyResult<Array<'py>> {
    let m = Mask::from_name(name).ok_or_else(|| value_error(format!("unknown mask '{name}'")))?;
    Ok(arr(py, taus.iter().map(|&t| m.limit_s(t)).collect()))
}

/// The three-cornered hat (SP 1065 §4.5, allantools `three_cornered_hat_phase`): clock A's
/// deviation `sqrt(max(0, (σ²_AB + σ²_CA − σ²_BC)/2))`.
#[pyfunction]
fn three_cornered_hat<'py>(
    py: Python<'py>,
    dev_ab: Vec<f64>,
    dev_bc: Vec<f64>,
    dev_ca: Vec<f64>,
) -> PyResult<Array<'py>> {
    if dev_ab.len() != dev_bc.len() || dev_ab.len() != dev_ca.len() {
        return Err(value_error(
            "three_cornered_hat: the three deviation lists differ in length",
        ));
    }
    let a = dev_ab
        .iter()
        .zip(&dev_bc)
        .zip(&dev_ca)
        .map(|((ab, bc), ca)| (0.5 * (ab * ab + ca * ca - bc * bc)).max(0.0).sqrt())
        .collect();
    Ok(arr(py, a))
}

/// A deviation updated one sample at a time (allantools `realtime`).
#[pyclass(name = "Realtime", module = "gyrocal._native")]
struct PyRealtime(Realtime);

#[pymethods]
impl PyRealtime {
    #[new]
    #[pyo3(signature = (kind, afs, tau0, auto_per_decade=None))]
    fn new(
        kind: &str,
        afs: Vec<usize>,
        tau0: f64,
        auto_per_decade: Option<usize>,
    ) -> PyResult<Self> {
        let kind = match kind {
            "oadev" => RealtimeKind::Oadev,
            "ohdev" => RealtimeKind::Ohdev,
            "tdev" => RealtimeKind::Tdev,
            _ => return Err(value_error(format!("unknown realtime statistic '{kind}'"))),
        };
        Ok(PyRealtime(Realtime::new(kind, &afs, tau0, auto_per_decade)))
    }

    fn add_phase(&mut self, x: f64) {
        self.0.add_phase(x);
    }

    fn add_frequency(&mut self, y: f64) {
        self.0.add_frequency(y);
    }

    fn extend_phase(&mut self, xs: PyReadonlyArray1<'_, f64>) -> PyResult<()> {
        for &x in slice(&xs, "data")? {
            self.0.add_phase(x);
        }
        Ok(())
    }

    fn factors<'py>(&self, py: Python<'py>) -> Array<'py> {
        arr(py, self.0.factors().iter().map(|&a| a as f64).collect())
    }

    fn devs<'py>(&self, py: Python<'py>) -> Array<'py> {
        arr(py, self.0.devs().to_vec())
    }

    fn phase<'py>(&self, py: Python<'py>) -> Array<'py> {
        arr(py, self.0.phase().to_vec())
    }
}

/// `dev/√n` per point (allantools' simple error column).
#[pyfunction]
fn deviation_errors<'py>(
    py: Python<'py>,
    devs: PyReadonlyArray1<'py, f64>,
    ns: PyReadonlyArray1<'py, f64>,
) -> PyResult<Array<'py>> {
    let (d, n) = (slice(&devs, "devs")?, slice(&ns, "ns")?);
    Ok(arr(
        py,
        d.iter().zip(n).map(|(d, n)| d / n.sqrt()).collect(),
    ))
}

/// `dev ∓ err/2` per point: (low, high).
#[pyfunction]
fn half_error_bounds<'py>(
    py: Python<'py>,
    devs: PyReadonlyArray1<'py, f64>,
    errs: PyReadonlyArray1<'py, f64>,
) -> PyResult<(Array<'py>, Array<'py>)> {
    let (d, e) = (slice(&devs, "devs")?, slice(&errs, "errs")?);
    let lo = d.iter().zip(e).map(|(d, e)| d - e / 2.0).collect();
    let hi = d.iter().zip(e).map(|(d, e)| d + e / 2.0).collect();
    Ok((arr(py, lo), arr(py, hi)))
}

/// Averaging factors `round(τ/τ_first)` of a τ list.
#[pyfunction]
fn factors_of<'py>(py: Python<'py>, taus: PyReadonlyArray1<'py, f64>) -> PyResult<Array<'py>> {
    let t = slice(&taus, "taus")?;
    let first = t.first().copied().unwrap_or(1.0);
    Ok(arr(py, t.iter().map(|v| (v / first).round()).collect()))
}

/// `x·k` per sample.
#[pyfunction]
fn scale<'py>(py: Python<'py>, x: PyReadonlyArray1<'py, f64>, k: f64) -> PyResult<Array<'py>> {
    Ok(arr(py, slice(&x, "data")?.iter().map(|v| v * k).collect()))
}

/// Phase in seconds to radians at nominal frequency `v0` Hz: `2π·v0·x`.
#[pyfunction]
fn phase_to_radians<'py>(
    py: Python<'py>,
    x: PyReadonlyArray1<'py, f64>,
    v0: f64,
) -> PyResult<Array<'py>> {
    scale(py, x, 2.0 * std::f64::consts::PI * v0)
}

/// Frequency in Hz to fractional frequency `(f − μ)/μ`, μ the mean unless given.
#[pyfunction]
#[pyo3(signature = (f, mean=None))]
fn fractional<'py>(
    py: Python<'py>,
    f: PyReadonlyArray1<'py, f64>,
    mean: Option<f64>,
) -> PyResult<Array<'py>> {
    let v = slice(&f, "frequency")?;
    let mu = mean.unwrap_or_else(|| gyrocal_stats::mean(v));
    Ok(arr(py, v.iter().map(|x| (x - mu) / mu).collect()))
}

/// MDEV from TDEV at factors `afs`: `√3·TDEV/(af·τ0)` (SP 1065 eq. 15 inverted).
#[pyfunction]
fn tdev_to_mdev<'py>(
    py: Python<'py>,
    tdev: PyReadonlyArray1<'py, f64>,
    afs: PyReadonlyArray1<'py, f64>,
    tau0: f64,
) -> PyResult<Array<'py>> {
    let (t, a) = (slice(&tdev, "tdev")?, slice(&afs, "afs")?);
    Ok(arr(
        py,
        t.iter()
            .zip(a)
            .map(|(t, a)| t * 3f64.sqrt() / (a * tau0))
            .collect(),
    ))
}

fn normals(n: usize, sigma: f64, seed: u64) -> Vec<f64> {
    let mut rng = gyrocal_sim::Rng::new(seed);
    let mut v = vec![0.0; n];
    rng.fill_normal_ziggurat(&mut v);
    for x in &mut v {
        *x *= sigma;
    }
    v
}

/// White noise of one-sided PSD `b0` at `fs` Hz: N(0, b0·fs/2) (allantools `noise.white`).
#[pyfunction]
fn white<'py>(py: Python<'py>, n: usize, b0: f64, fs: f64, seed: u64) -> Array<'py> {
    arr(py, normals(n, (b0 * fs / 2.0).sqrt(), seed))
}

/// Random-walk noise of PSD `b_minus2/f²`: the running sum of white noise of PSD
/// `4π²·b_minus2`, divided by `fs` (allantools `noise.brown`).
#[pyfunction]
fn brown<'py>(py: Python<'py>, n: usize, b_minus2: f64, fs: f64, seed: u64) -> Array<'py> {
    let pi2 = std::f64::consts::PI.powi(2);
    let w = normals(n, (b_minus2 * 4.0 * pi2 * fs / 2.0).sqrt(), seed);
    let mut acc = 0.0;
    arr(
        py,
        w.iter()
            .map(|v| {
                acc += v;
                acc / fs
            })
            .collect(),
    )
}

/// Violet noise of PSD `b2·f²`: `fs`·the differences of white noise of PSD `b2/(2π)²`
/// (allantools `noise.violet`).
#[pyfunction]
fn violet<'py>(py: Python<'py>, n: usize, b2: f64, fs: f64, seed: u64) -> Array<'py> {
    let pi2 = std::f64::consts::PI.powi(2);
    let w = normals(n + 1, (b2 / (4.0 * pi2) * fs / 2.0).sqrt(), seed);
    arr(py, w.windows(2).map(|p| fs * (p[1] - p[0])).collect())
}

/// Pink (flicker) noise, the Voss–McCartney sum of `depth` random rows (allantools
/// `noise.pink`).
#[pyfunction]
fn pink<'py>(py: Python<'py>, n: usize, depth: usize, seed: u64) -> Array<'py> {
    arr(py, gyrocal_sim::voss_pink(n, depth.max(1), seed))
}

/// Kasdin & Walter power-law noise: `nr` samples of S_x ∝ f^b from white noise of variance
/// `qd` (allantools `Noise.generateNoise`).
#[pyfunction]
fn kasdin<'py>(py: Python<'py>, nr: usize, qd: f64, b: f64, seed: u64) -> Array<'py> {
    arr(py, gyrocal_sim::kasdin_power_law(nr, qd, b, seed))
}

/// The closed forms of Kasdin & Walter noise (allantools `Noise`): `what` is one of
/// phase_psd, frequency_psd, c_avar, c_mvar, adev_prefactor, mdev_prefactor,
/// pdev_prefactor, adev, mdev; NaN where the exponent b has no closed form.
#[pyfunction]
fn kasdin_theory(what: &str, qd: f64, b: i32, tau0: f64, tau: f64) -> PyResult<f64> {
    let t = gyrocal_sim::KasdinTheory { qd, b };
    let v = match what {
        "phase_psd" => Some(t.phase_psd(tau0)),
        "frequency_psd" => Some(t.frequency_psd(tau0)),
        "c_avar" => t.c_avar(),
        "c_mvar" => t.c_mvar(),
        "adev_prefactor" => t.adev_prefactor(tau0, tau),
        "mdev_prefactor" => t.mdev_prefactor(tau0),
        "pdev_prefactor" => t.pdev_prefactor(tau0),
        "adev" => t.adev(tau0, tau),
        "mdev" => t.mdev(tau0, tau),
        _ => return Err(value_error(format!("unknown Kasdin quantity '{what}'"))),
    };
    Ok(v.unwrap_or(f64::NAN))
}

/// The IEEE-952 noise terms of a rate series (deg/s at `rate` Hz): the record of
/// `gyrocal noise --json` for one series, as JSON text.
#[pyfunction]
#[pyo3(signature = (rate_dps, rate, ci=gyrocal_stats::DEFAULT_CI_LEVEL, column="rate_dps", estimator="allan"))]
fn noise_terms(
    py: Python<'_>,
    rate_dps: PyReadonlyArray1<'_, f64>,
    rate: f64,
    ci: f64,
    column: &str,
    estimator: &str,
) -> PyResult<String> {
    rate_ok(rate)?;
    let y = slice(&rate_dps, "data")?;
    let settings = gyrocal_noise::Settings {
        ci_level: ci,
        estimator: estimator.parse().map_err(value_error)?,
        ..gyrocal_noise::Settings::default()
    };
    let (rows, fit) = py
        .detach(|| gyrocal_noise::characterize_with(y.to_vec(), rate, &settings))
        .map_err(value_error)?;
    let rec = gyrocal_noise::record::series_out(column, y.len(), rate, &rows, &fit);
    serde_json::to_string(&rec).map_err(value_error)
}

/// `gyrocal noise --json` of a log file: the whole noise file as JSON text (every axis,
/// the temperature summary), and the warnings.
#[pyfunction]
#[pyo3(signature = (path, columns=None, rate=None, allow_gaps=false, estimator="allan", bias_window_s=None))]
fn noise_file(
    py: Python<'_>,
    path: &str,
    columns: Option<Vec<String>>,
    rate: Option<f64>,
    allow_gaps: bool,
    estimator: &str,
    bias_window_s: Option<f64>,
) -> PyResult<(String, Vec<String>)> {
    let opts = gyrocal_noise::log::LogOptions {
        read: gyrocal_io::ReadOptions {
            columns: columns.unwrap_or_default(),
            rate_hz: rate,
            allow_gaps,
            allow_time_gaps: true,
            ..gyrocal_io::ReadOptions::default()
        },
        settings: gyrocal_noise::Settings {
            estimator: estimator.parse().map_err(value_error)?,
            bias_window_s,
            ..gyrocal_noise::Settings::default()
        },
        ..gyrocal_noise::log::LogOptions::default()
    };
    let log = py
        .detach(|| gyrocal_noise::log::characterize_log(Path::new(path), &opts, &|_| {}))
        .map_err(|e| match e {
            gyrocal_noise::log::LogError::Input(e) => input_error(e),
            e => value_error(format!("{path}: {e}")),
        })?;
    let file = gyrocal_noise::record::NoiseFile::of_log(path, &log, &opts);
    let text = serde_json::to_string(&file).map_err(value_error)?;
    Ok((text, log.warnings.iter().map(|w| w.to_string()).collect()))
}

/// The unit names `gyrocal fleet --logs` gives raw logs: each file's stem, or where stems
/// repeat each folder's name.
#[pyfunction]
fn unit_names(paths: Vec<std::path::PathBuf>) -> Vec<String> {
    gyrocal_fleet::unit_names(&paths)
}

/// Attitude-filter parameters (`gyrocal export --format filter-json`) of noise records
/// given as JSON text: a whole `gyrocal noise --json` file or one series record.
#[pyfunction]
#[pyo3(signature = (record_json, rate_hz=None, board_window=None))]
fn filter_params_json(
    record_json: &str,
    rate_hz: Option<f64>,
    board_window: Option<usize>,
) -> PyResult<String> {
    let series = gyrocal_noise::record::parse_records(record_json).map_err(value_error)?;
    let rate = rate_hz.unwrap_or_else(|| series.first().map_or(f64::NAN, |s| s.rate_hz));
    let p =
        gyrocal_noise::filter::filter_params(&series, rate, board_window).map_err(value_error)?;
    serde_json::to_string(&p).map_err(value_error)
}

/// A session file (CSV, text or .npy) read as `gyrocal` reads it: (rate in Hz, column
/// names, values as a 2-D array of rows × columns, temperature in °C or None, warnings).
#[pyfunction]
#[pyo3(signature = (path, columns=None, rate=None, allow_gaps=false))]
#[allow(clippy::type_complexity)]
fn read<'py>(
    py: Python<'py>,
    path: &str,
    columns: Option<Vec<String>>,
    rate: Option<f64>,
    allow_gaps: bool,
) -> PyResult<(
    f64,
    Vec<String>,
    Bound<'py, PyArray2<f64>>,
    Option<Array<'py>>,
    Vec<String>,
)> {
    let opts = gyrocal_io::ReadOptions {
        columns: columns.unwrap_or_default(),
        rate_hz: rate,
        allow_time_gaps: allow_gaps,
        ..gyrocal_io::ReadOptions::default()
    };
    let ds = py
        .detach(|| gyrocal_io::read(Path::new(path), &opts))
        .map_err(input_error)?;
    let names: Vec<String> = ds.series.iter().map(|s| s.column.clone()).collect();
    let rows = ds.series.first().map_or(0, |s| s.values.len());
    let mut flat = Vec::with_capacity(rows * ds.series.len());
    for i in 0..rows {
        for s in &ds.series {
            flat.push(s.values[i]);
        }
    }
    let table = numpy::ndarray::Array2::from_shape_vec((rows, ds.series.len()), flat)
        .map_err(value_error)?
        .into_pyarray(py);
    let temp = ds.temp_c.map(|t| arr(py, t));
    Ok((ds.rate_hz, names, table, temp, ds.warnings))
}

/// `gyrocal fit` of a campaign manifest: the calibration file as JSON text, and warnings.
#[pyfunction]
#[pyo3(signature = (manifest, method="joint"))]
fn fit(py: Python<'_>, manifest: &str, method: &str) -> PyResult<(String, Vec<String>)> {
    let method: gyrocal_cal::Method = method.parse().map_err(value_error)?;
    let r = py
        .detach(|| -> Result<_, gyrocal_cal::CalError> {
            let m = gyrocal_cal::Manifest::load(Path::new(manifest))?;
            let sessions = gyrocal_cal::load_sessions(&m)?;
            let opts = gyrocal_cal::FitOptions {
                method,
                ..gyrocal_cal::FitOptions::default()
            };
            gyrocal_cal::calibrate(&m, &sessions, &opts)
        })
        .map_err(value_error)?;
    let text = serde_json::to_string_pretty(&r.file).map_err(value_error)?;
    Ok((text, r.warnings))
}

/// A calibration (JSON text of `gyrocal fit`) applied to rates (rows × 3, deg/s) at
/// temperatures (°C, one per row; None for a one-temperature calibration):
/// (calibrated rates, their 1σ uncertainty (deg/s) when `stderr` and the file has a
/// covariance, warnings counting the samples extrapolated or held outside the range).
#[pyfunction]
#[pyo3(signature = (cal_json, rate_dps, temp_c=None, what="calibration", stderr=false, rate_hz=None))]
#[allow(clippy::type_complexity)]
fn apply<'py>(
    py: Python<'py>,
    cal_json: &str,
    rate_dps: PyReadonlyArray2<'py, f64>,
    temp_c: Option<PyReadonlyArray1<'py, f64>>,
    what: &str,
    stderr: bool,
    rate_hz: Option<f64>,
) -> PyResult<(
    Bound<'py, PyArray2<f64>>,
    Option<Bound<'py, PyArray2<f64>>>,
    Vec<String>,
)> {
    let cal = gyrocal_cal::CalFile::parse(cal_json, what).map_err(value_error)?;
    let mut applier = cal.applier().map_err(value_error)?;
    if let Some(r) = rate_hz {
        applier.set_rate_hz(r);
    }
    let rates = rate_dps.as_array();
    if rates.ncols() != 3 {
        return Err(value_error(format!(
            "rate_dps: {} columns, the calibration needs three (x, y, z)",
            rates.ncols()
        )));
    }
    let temps = match &temp_c {
        Some(t) => Some(slice(t, "temp_c")?),
        None => None,
    };
    if let Some(t) = temps {
        if t.len() != rates.nrows() {
            return Err(value_error(format!(
                "temp_c: {} temperatures for {} rows",
                t.len(),
                rates.nrows()
            )));
        }
    }
    if stderr && cal.axes.values().any(|a| a.covariance.is_none()) {
        return Err(value_error(format!(
            "{what}: stderr needs the coefficients' covariance, which this calibration does not have (method {}); fit with method=\"joint\"",
            cal.title()
        )));
    }
    let mut out = numpy::ndarray::Array2::<f64>::zeros((rates.nrows(), 3));
    let mut sigma = stderr.then(|| numpy::ndarray::Array2::<f64>::zeros((rates.nrows(), 3)));
    for (i, row) in rates.rows().into_iter().enumerate() {
        let m = [row[0], row[1], row[2]];
        let t = temps.map(|t| t[i]);
        if let Some(sg) = sigma.as_mut() {
            let v = applier.sigma_dps(m, t).unwrap_or([f64::NAN; 3]);
            for k in 0..3 {
                sg[(i, k)] = v[k];
            }
        }
        let r = applier.row(m, t).map_err(|e| match e {
            gyrocal_cal::ApplyError::TempNotANumber => {
                value_error(format!("temp_c: row {i} is not a number"))
            }
            e @ gyrocal_cal::ApplyError::NoSampleRate => value_error(format!("{e}: give rate_hz")),
            e => value_error(format!("temp_c: {e}")),
        })?;
        for k in 0..3 {
            out[(i, k)] = r[k];
        }
    }
    Ok((
        out.into_pyarray(py),
        sigma.map(|s| s.into_pyarray(py)),
        applier.warnings(),
    ))
}

/// The fleet table of units given as data (`gyrocal fleet`'s JSON as text): `units` is a
/// list of (name, series record JSON texts, cal.json text or None), `failed` a list of
/// (name, message) for the units whose task failed; with the requirements' TOML text
/// `spec`, pass/fail per unit.
#[pyfunction]
#[pyo3(signature = (units, failed, ref_temp_c=25.0, bias_window_s=None, spec=None))]
fn fleet_summary(
    py: Python<'_>,
    units: Vec<(String, Vec<String>, Option<String>)>,
    failed: Vec<(String, String)>,
    ref_temp_c: f64,
    bias_window_s: Option<f64>,
    spec: Option<&str>,
) -> PyResult<String> {
    let spec = spec
        .map(gyrocal_report::Requirements::from_toml)
        .transpose()
        .map_err(|e| value_error(format!("spec: {e}")))?;
    py.detach(|| {
        let mut results: Vec<_> = units
            .iter()
            .map(|(n, r, c)| gyrocal_fleet::unit_from_records(n, r, c.as_deref()))
            .collect();
        results.extend(
            failed
                .iter()
                .map(|(n, m)| Err(gyrocal_fleet::failed_unit(n, m))),
        );
        let (units, failed) = gyrocal_fleet::dedupe(results);
        let s = gyrocal_fleet::summarize(&units, &failed, ref_temp_c, bias_window_s, spec.as_ref());
        let mut v = serde_json::to_value(&s).map_err(value_error)?;
        v["failed"] = failed
            .iter()
            .map(|e| serde_json::json!({"unit": e.unit, "error": e.to_string()}))
            .collect();
        Ok(v.to_string())
    })
}

/// The statistics gyrocal computes: (name, title, time-domain) in `--stat` order.
#[pyfunction]
fn statistics() -> Vec<(&'static str, &'static str, bool)> {
    Stat::ALL
        .iter()
        .map(|s| (s.name(), s.spec().title, s.is_time_domain()))
        .collect()
}

#[pymodule]
fn _native(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add("DEFAULT_CI", gyrocal_stats::DEFAULT_CI_LEVEL)?;
    m.add_class::<PyRealtime>()?;
    for f in [
        wrap_pyfunction!(tau_generator, m)?,
        wrap_pyfunction!(tau_reduction, m)?,
        wrap_pyfunction!(frequency_to_phase, m)?,
        wrap_pyfunction!(phase_to_frequency, m)?,
        wrap_pyfunction!(deviation, m)?,
        wrap_pyfunction!(analyze, m)?,
        wrap_pyfunction!(mtie_fast, m)?,
        wrap_pyfunction!(gcodev, m)?,
        wrap_pyfunction!(gradev, m)?,
        wrap_pyfunction!(psd2allan, m)?,
        wrap_pyfunction!(edf_greenhall, m)?,
        wrap_pyfunction!(edf_totdev, m)?,
        wrap_pyfunction!(edf_mtotdev, m)?,
        wrap_pyfunction!(edf_simple, m)?,
        wrap_pyfunction!(edf_of, m)?,
        wrap_pyfunction!(confidence_interval, m)?,
        wrap_pyfunction!(autocorr_noise_id, m)?,
        wrap_pyfunction!(b1_noise_id, m)?,
        wrap_pyfunction!(identify_noise, m)?,
        wrap_pyfunction!(b1_theory, m)?,
        wrap_pyfunction!(mask, m)?,
        wrap_pyfunction!(three_cornered_hat, m)?,
        wrap_pyfunction!(white, m)?,
        wrap_pyfunction!(brown, m)?,
        wrap_pyfunction!(violet, m)?,
        wrap_pyfunction!(deviation_errors, m)?,
        wrap_pyfunction!(half_error_bounds, m)?,
        wrap_pyfunction!(factors_of, m)?,
        wrap_pyfunction!(scale, m)?,
        wrap_pyfunction!(phase_to_radians, m)?,
        wrap_pyfunction!(fractional, m)?,
        wrap_pyfunction!(tdev_to_mdev, m)?,
        wrap_pyfunction!(pink, m)?,
        wrap_pyfunction!(kasdin, m)?,
        wrap_pyfunction!(kasdin_theory, m)?,
        wrap_pyfunction!(noise_terms, m)?,
        wrap_pyfunction!(noise_file, m)?,
        wrap_pyfunction!(unit_names, m)?,
        wrap_pyfunction!(filter_params_json, m)?,
        wrap_pyfunction!(read, m)?,
        wrap_pyfunction!(fit, m)?,
        wrap_pyfunction!(apply, m)?,
        wrap_pyfunction!(fleet_summary, m)?,
        wrap_pyfunction!(statistics, m)?,
    ] {
        m.add_function(f)?;
    }
    Ok(())
}
