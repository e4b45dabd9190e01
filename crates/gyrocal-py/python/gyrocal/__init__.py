"""gyrocal for Python: Allan-family statistics with confidence intervals, the IEEE-952 gyro
noise terms with standard errors, session files and temperature calibration — the numbers
of the ``gyrocal`` command line, from the same Rust code.

    import numpy as np, gyrocal
    rate_dps = np.load("gx.npy")                       # a static gyro log, deg/s
    r = gyrocal.allan(rate_dps, rate=100.0)            # OADEV at octave τ, 68.3 % intervals
    r.tau, r.dev, r.ci_low, r.ci_high, r.alpha, r.edf
    terms = gyrocal.noise(rate_dps, rate=100.0)        # N, B, K, … with standard errors
    terms["arw_deg_per_sqrt_h"]

``gyrocal.allantools`` is a drop-in for allantools 2024.6. Bad input raises ``ValueError``
with the message the command line prints.
"""
import json
import os
import warnings

import numpy as np

from . import _native

__version__ = _native.__version__
#: Stable32's default confidence level (one sigma).
DEFAULT_CI = _native.DEFAULT_CI
#: The statistics, in ``gyrocal allan --stat`` order.
STATISTICS = tuple(name for name, _title, _time in _native.statistics())

__all__ = ["allan", "noise", "noise_file", "read", "fit", "apply", "AllanResult", "Session", "STATISTICS",
           "DEFAULT_CI", "allantools"]


def _f64(data, what="data"):
    a = np.asarray(data, dtype=np.float64)
    if a.ndim != 1:
        raise ValueError(f"{what}: expected a 1-D series, got shape {a.shape}")
    return np.ascontiguousarray(a)


def _taus(taus):
    if isinstance(taus, str):
        return taus
    return _f64(taus, "taus")


class AllanResult:
    """One statistic at each τ: ``tau`` (s), ``dev`` (the input's units; time-domain
    statistics in its phase units), ``ci_low``/``ci_high`` (NaN where no interval exists),
    ``n`` (number of terms), ``alpha`` (noise type: 2 white PM … −4 RR FM; NaN where not
    identified), ``edf`` (equivalent degrees of freedom), ``m`` (averaging factor)."""

    _fields = ("tau", "dev", "ci_low", "ci_high", "n", "alpha", "edf", "m")

    def __init__(self, stat, rate, ci, arrays):
        self.stat = stat
        self.rate = rate
        self.ci = ci
        for k in self._fields:
            setattr(self, k, arrays[k])

    def __len__(self):
        return len(self.tau)

    def __repr__(self):
        return f"AllanResult(stat={self.stat!r}, points={len(self)}, ci={self.ci})"

    def to_dict(self):
        """The result as a dict of lists (JSON-ready; NaN where no value)."""
        d = {"stat": self.stat, "rate_hz": self.rate, "ci_level": self.ci}
        d.update({k: getattr(self, k).tolist() for k in self._fields})
        return d

    def plot(self, ax=None, label=None, **kwargs):
        """A log-log plot with the interval as error bars (needs matplotlib). Returns the
        axes."""
        try:
            import matplotlib.pyplot as plt
        except ImportError as e:
            raise RuntimeError("gyrocal.AllanResult.plot needs matplotlib "
                               "(pip install matplotlib)") from e
        if ax is None:
            _fig, ax = plt.subplots()
        has = ~np.isnan(self.ci_low) & ~np.isnan(self.ci_high)
        lower = np.where(has, self.dev - np.where(has, self.ci_low, 0), 0)
        upper = np.where(has, np.where(has, self.ci_high, 0) - self.dev, 0)
        ax.errorbar(self.tau, self.dev, yerr=[lower, upper], fmt="o-", capsize=2,
                    label=label or self.stat, **kwargs)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel("τ (s)")
        ax.set_ylabel(self.stat)
        ax.grid(True, which="both", alpha=0.3)
        return ax


def allan(data, rate, stat="oadev", taus="octave", data_type="freq", ci=DEFAULT_CI,
          allow_gaps=False):
    """Computes ``stat`` (one of ``STATISTICS``) on ``data`` sampled at ``rate`` Hz.

    ``data_type``: "freq" for rate samples (a gyro's deg/s; integrated to angle), "phase"
    for angle (or clock phase) samples. ``taus``: "octave", "decade", "all", "log10" or a
    list of τ in seconds. Noise is identified at each τ (lag-1 ACF, else B1/R(n)) and the
    EDF (Greenhall; SP 1065 tables for the total family and Theo1) gives the chi-square
    interval at confidence ``ci``. Theo1 is reported at τ = 0.75·m·τ0 (Stable32).

    A NaN or infinity raises ValueError naming the sample; with ``allow_gaps=True`` NaN
    marks a missing sample and ADEV/OADEV are the gap-tolerant estimates (allantools'
    gradev) with the noise type and interval from the longest unbroken stretch: the rule of
    ``gyrocal allan --allow-gaps`` and ``gyrocal noise``."""
    if stat not in STATISTICS:
        raise ValueError(f"unknown statistic '{stat}' (expected one of: "
                         + ", ".join(STATISTICS) + ")")
    if data_type not in ("freq", "phase"):
        raise ValueError(f"data_type: '{data_type}' is neither 'freq' nor 'phase'")
    arrays = _native.analyze(stat, _f64(data), float(rate), _taus(taus), float(ci),
                             data_type == "phase", bool(allow_gaps))
    return AllanResult(stat, float(rate), float(ci), arrays)


def noise(data, rate, ci=DEFAULT_CI, estimator="allan", column="rate_dps"):
    """The IEEE-952 noise terms of a static rate log in deg/s at ``rate`` Hz, as
    ``gyrocal noise --json`` gives them for one series: quantization, angle random walk
    (deg/√h), bias instability (deg/h), rate random walk, rate ramp, each with ``_stderr``
    and the 68 % / 95 % intervals ``_ci68``, ``_ci95``, the Gauss–Markov terms, the fit
    range and the recommended averaging window. ``estimator``: ``"allan"`` (the default)
    or ``"gmwm"`` (``gyrocal noise --estimator``). The Allan points come as NumPy arrays
    under ``"allan"``; ``column`` names the series in the record."""
    rec = json.loads(_native.noise_terms(_f64(data), float(rate), float(ci),
                                         column=str(column), estimator=estimator))
    rec["allan"] = {k: np.array([np.nan if v is None else v for v in vals], dtype=float)
                    for k, vals in rec["allan"].items()}
    return rec


def noise_file(path, columns=None, rate=None, allow_gaps=False, estimator="allan",
               bias_window_s=None):
    """``gyrocal noise --json`` of a log file, as a dict: every axis' record under
    ``"series"``, the temperature summary under ``"temperature"`` (with its drift warning)
    and the other keys of the noise file; the warnings (missing samples, an implausibly low
    white noise, the reader's) under ``"warnings"``. A file too large to hold is read one
    axis at a time, as on the command line."""
    text, warnings = _native.noise_file(str(path), columns, rate, bool(allow_gaps),
                                        estimator, bias_window_s)
    out = json.loads(text)
    out["warnings"] = list(warnings)
    return out


def _plain(v):
    """A noise record with NumPy arrays turned back into JSON values (NaN as null)."""
    if isinstance(v, dict):
        return {k: _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if isinstance(v, np.ndarray):
        return [None if not np.isfinite(x) else float(x) for x in v.tolist()]
    if isinstance(v, float) and not np.isfinite(v):
        return None
    return v


def filter_params(noise_record, rate_hz=None, board_window=None):
    """Attitude-filter parameters (the Farrenkopf model of an MEKF) of a noise record, as
    ``gyrocal export --noise noise.json --format filter-json`` gives them: per axis the
    continuous ``sigma_v_rad_per_sqrt_s`` and ``sigma_u_rad_per_s_per_sqrt_s``, the
    Gauss–Markov states, the discrete process noise at ``1/rate_hz`` (the filter's rate;
    default the log's) and the overbound. ``noise_record`` is what :func:`noise` returns,
    or a whole ``gyrocal noise --json`` file loaded with ``json.load``."""
    text = json.dumps(_plain(noise_record))
    return json.loads(_native.filter_params_json(
        text, None if rate_hz is None else float(rate_hz),
        None if board_window is None else int(board_window)))


class Session:
    """A session file as ``gyrocal`` reads it: ``rate_hz``, ``columns`` (names),
    ``values`` (rows × columns, deg/s), ``temp_c`` (°C per row, or None), ``warnings``."""

    def __init__(self, rate_hz, columns, values, temp_c, warnings):
        self.rate_hz = rate_hz
        self.columns = columns
        self.values = values
        self.temp_c = temp_c
        self.warnings = warnings

    def __getitem__(self, column):
        return self.values[:, self.columns.index(column)]

    def __repr__(self):
        return (f"Session(rate_hz={self.rate_hz}, columns={self.columns}, "
                f"rows={self.values.shape[0]})")


def read(path, columns=None, rate=None, allow_gaps=False):
    """Reads a session CSV (``time_s, gx_dps, gy_dps, gz_dps[, temp_c]``), a plain text
    column or an ``.npy`` (``rate`` needed) with the command line's readers and checks:
    a malformed file raises ``ValueError`` naming file, line and column."""
    return Session(*_native.read(str(path), columns, rate, bool(allow_gaps)))


def fit(manifest, method="joint"):
    """``gyrocal fit`` of a campaign manifest (TOML): the calibration as a dict (the
    ``cal.json`` contract). ``method``: "joint" (default), "lab" (the lab procedure's
    method) or "bias-only"."""
    text, warnings = _native.fit(str(manifest), method)
    cal = json.loads(text)
    cal["_warnings"] = warnings
    return cal


def apply(cal, rate_dps, temp_c=None, stderr=False, rate_hz=None):
    """Applies a calibration (a dict from :func:`fit`, a ``cal.json`` path or its text) to
    rates (rows × 3, deg/s) at temperatures ``temp_c`` (°C per row): calibrated deg/s,
    S(T)·measured − B(T). A calibration with a thermal-hysteresis term (``cal.json``'s
    ``temp_rate_window_s``) also subtracts h·dT/dt, the temperature's rate of change from
    the rows in order, which needs their sample rate ``rate_hz``. Outside the calibrated range the file's extrapolation applies
    (``linear``: the tangent at the range's end for its margin, then held; ``clamp``: held);
    a ``UserWarning`` counts the samples extrapolated and held. With ``stderr=True``:
    ``(calibrated, sigma)``, ``sigma`` each calibrated rate's 1σ uncertainty in deg/s (the
    coefficients' covariance and the calibration's model error at that temperature and
    rate), as ``gyrocal apply --stderr`` writes it."""
    if isinstance(cal, dict):
        text = json.dumps({k: v for k, v in cal.items() if k != "_warnings"})
        what = "calibration"
    elif isinstance(cal, str) and cal.lstrip().startswith("{"):
        text, what = cal, "calibration"
    else:
        with open(cal) as f:
            text, what = f.read(), str(cal)
    r = np.ascontiguousarray(np.asarray(rate_dps, dtype=np.float64))
    if r.ndim != 2:
        raise ValueError(f"rate_dps: expected rows × 3, got shape {r.shape}")
    t = None if temp_c is None else _f64(temp_c, "temp_c")
    out, sigma, notes = _native.apply(text, r, t, what, stderr,
                                      None if rate_hz is None else float(rate_hz))
    for n in notes:
        warnings.warn(n, stacklevel=2)
    return (out, sigma) if stderr else out


def _unit_names(paths):
    """Each log's unit name, as ``gyrocal fleet --logs`` names them: its file's stem, or
    its folder's where stems repeat."""
    return _native.unit_names([str(p) for p in paths])


def _fleet_unit(path):
    """One log's noise records, or why it failed: a Dask task never raises, so one bad
    file does not lose the others."""
    try:
        s = read(path)
        recs = [json.dumps(_plain(noise(s.values[:, k], s.rate_hz, column=c)))
                for k, c in enumerate(s.columns)]
        return True, recs
    except Exception as e:  # noqa: BLE001 - reported by name with its message
        return False, f"{path}: {e}"


def fleet(paths, client=None, ref_temp_c=25.0, bias_window_s=None, spec=None):
    """Characterizes many logs (one unit each) and summarizes them as ``gyrocal fleet``
    does: the table per unit and axis (``rows``), the fleet's median and spread, the
    outliers by the robust rule stated in ``outlier_rule``, and with ``spec`` (the text of
    a requirements TOML) pass/fail per unit. With a ``dask.distributed.Client`` (a
    ``LocalCluster``'s or a scheduler's) each log's :func:`noise` runs as a Dask task;
    without one, on the local cores. A log that fails is named in ``failed`` (with its
    error) and the others still come back."""
    paths = [str(p) for p in paths]
    if client is None:
        from concurrent.futures import ThreadPoolExecutor
        with ThreadPoolExecutor(max_workers=os.cpu_count() or 1) as ex:
            results = list(ex.map(_fleet_unit, paths))
    else:
        results = client.gather(client.map(_fleet_unit, paths, pure=False))
    units, failed = [], []
    for name, (ok, payload) in zip(_unit_names(paths), results):
        if ok:
            units.append((name, payload, None))
        else:
            failed.append((name, payload))
    return json.loads(_native.fleet_summary(
        units, failed, float(ref_temp_c),
        None if bias_window_s is None else float(bias_window_s), spec))


from . import allantools  # noqa: E402,F401
