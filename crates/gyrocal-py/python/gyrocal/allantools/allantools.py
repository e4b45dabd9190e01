"""allantools 2024.6's statistics, with its names, signatures and return tuples, computed
by gyrocal's Rust code.

Every function returns what allantools returns: ``(taus, devs, errs, ns)`` as NumPy
arrays, with the same τ selection (``tau_generator``), the same number of terms ``n`` and
the same "simple" error ``dev/sqrt(n)``. Where allantools has a known defect gyrocal does
the right thing and says so in the function's docstring (``gradev``'s interval).
"""
import numpy as np

from gyrocal import _native

__version__ = "2024.06"  # the allantools release whose API this module follows

# ---------------------------------------------------------------------------------------
# input handling (no arithmetic here: every number comes from gyrocal._native)


def _f64(data):
    """A contiguous float64 view of ``data`` (no copy when it already is one)."""
    return np.ascontiguousarray(np.asarray(data, dtype=np.float64).ravel())


def _taus_arg(taus):
    """allantools' τ argument as the native layer takes it: a keyword or seconds."""
    if taus is None:
        return "octave"
    if isinstance(taus, str):
        return taus
    if isinstance(taus, (list, tuple)) and len(taus) == 0:
        return "octave"
    return _f64(taus)


def _check_rate(rate):
    if rate == 0:
        raise RuntimeError("Warning! rate==0")


def input_to_phase(data, rate, data_type):
    """Take either phase or frequency as input and return phase."""
    if data_type == "phase":
        return _f64(data)
    elif data_type == "freq":
        return frequency2phase(data, rate)
    raise Exception("unknown data_type: " + data_type)


def _dev(stat, data, rate, data_type, taus):
    _check_rate(rate)
    phase = input_to_phase(data, rate, data_type)
    out = _native.deviation(stat, phase, float(rate), _taus_arg(taus))
    if len(out[0]) == 0:
        print("remove_small_ns() nothing remains!?")
        raise UserWarning
    return out


# ---------------------------------------------------------------------------------------
# the statistics


def adev(data, rate=1.0, data_type="phase", taus=None):
    """Allan deviation, non-overlapping (NIST SP 1065 eq. 7)."""
    return _dev("adev", data, rate, data_type, taus)


def oadev(data, rate=1.0, data_type="phase", taus=None):
    """Overlapping Allan deviation (NIST SP 1065 eq. 11)."""
    return _dev("oadev", data, rate, data_type, taus)


def mdev(data, rate=1.0, data_type="phase", taus=None):
    """Modified Allan deviation (NIST SP 1065 eq. 14)."""
    return _dev("mdev", data, rate, data_type, taus)


def tdev(data, rate=1.0, data_type="phase", taus=None):
    """Time deviation, τ·MDEV/√3 (NIST SP 1065 eq. 15)."""
    return _dev("tdev", data, rate, data_type, taus)


def pdev(data, rate=1.0, data_type="phase", taus=None):
    """Parabolic deviation (Vernotte et al. 2015); OADEV at m = 1."""
    return _dev("pdev", data, rate, data_type, taus)


def hdev(data, rate=1.0, data_type="phase", taus=None):
    """Hadamard deviation, non-overlapping (NIST SP 1065 eq. 17)."""
    return _dev("hdev", data, rate, data_type, taus)


def ohdev(data, rate=1.0, data_type="phase", taus=None):
    """Overlapping Hadamard deviation (NIST SP 1065 eq. 18)."""
    return _dev("ohdev", data, rate, data_type, taus)


def totdev(data, rate=1.0, data_type="phase", taus=None):
    """Total deviation (NIST SP 1065 eq. 25)."""
    return _dev("totdev", data, rate, data_type, taus)


def mtotdev(data, rate=1.0, data_type="phase", taus=None):
    """Modified total deviation (NIST SP 1065 eq. 27); m ≤ N/3. O(N) per τ."""
    return _dev("mtotdev", data, rate, data_type, taus)


def ttotdev(data, rate=1.0, data_type="phase", taus=None):
    """Time total deviation, τ·MTOTDEV/√3 (NIST SP 1065 eq. 28)."""
    return _dev("ttotdev", data, rate, data_type, taus)


def htotdev(data, rate=1.0, data_type="phase", taus=None):
    """Hadamard total deviation (NIST SP 1065 eq. 29); OHDEV at m = 1; no bias correction.
    τ is drawn from the frequency series, as allantools."""
    return _dev("htotdev", data, rate, data_type, taus)


def theo1(data, rate=1.0, data_type="phase", taus=None):
    """Theo1 (NIST SP 1065 eq. 30), even m only, reported at τ = m·τ0 as allantools
    (gyrocal's own ``allan`` reports Stable32's 0.75·m·τ0)."""
    return _dev("theo1", data, rate, data_type, taus)


def mtie(data, rate=1.0, data_type="phase", taus=None):
    """Maximum time interval error (NIST SP 1065 eq. 31)."""
    return _dev("mtie", data, rate, data_type, taus)


def tierms(data, rate=1.0, data_type="phase", taus=None):
    """RMS time interval error (NIST SP 1065 eq. 32); its error column is 0, as allantools."""
    return _dev("tierms", data, rate, data_type, taus)


def mtie_phase_fast(phase, rate=1.0, data_type="phase", taus=None):
    """MTIE at windows of 2, 4, 8, … points (allantools' binary-decomposition variant):
    returns τ in samples (1, 2, 4, …) as allantools does, errors 0."""
    return _native.mtie_fast(input_to_phase(phase, rate, data_type))


def calc_hdev_phase(phase, rate, mj, stride):
    """One Hadamard deviation: (dev, dev/sqrt(n), n); stride m for HDEV, 1 for OHDEV."""
    stat = "hdev" if int(stride) == int(mj) and int(mj) > 1 else "ohdev"
    t, d, e, n = _native.deviation(stat, _f64(phase), float(rate), _f64([mj / rate]))
    if len(d) == 0:
        return 0.0, 0.0, 0
    return d[0], e[0], n[0]


def calc_mtotdev_phase(phase, rate, m):
    """One modified total deviation: (dev, dev/sqrt(n), n)."""
    t, d, e, n = _native.deviation("mtotdev", _f64(phase), float(rate), _f64([m / rate]))
    if len(d) == 0:
        return 0.0, 0.0, 0
    return d[0], e[0], n[0]


def calc_htotdev_freq(freq, m):
    """One Hadamard total deviation of frequency data at rate 1: (dev, dev/sqrt(n), n)."""
    phase = frequency2phase(freq, 1.0)
    t, d, e, n = _native.deviation("htotdev", phase, 1.0, _f64([float(m)]))
    if len(d) == 0:
        return 0.0, 0.0, 0
    return d[0], e[0], n[0]


def gcodev(data_1, data_2, rate=1.0, data_type="phase", taus=None):
    """Groslambert covariance deviation of two series against a common reference
    (Vernotte et al. 2016): ``sqrt(|cov|)`` as allantools (the sign of the covariance is in
    ``gyrocal.allantools.gcodev_covariance``)."""
    _check_rate(rate)
    x1 = input_to_phase(data_1, rate, data_type)
    x2 = input_to_phase(data_2, rate, data_type)
    t, d, e, n, _cov = _native.gcodev(x1, x2, float(rate), _taus_arg(taus))
    return t, d, e, n


def gcodev_covariance(data_1, data_2, rate=1.0, data_type="phase", taus=None):
    """The signed Groslambert covariance (rate units²) behind ``gcodev``: (taus, cov)."""
    x1 = input_to_phase(data_1, rate, data_type)
    x2 = input_to_phase(data_2, rate, data_type)
    t, _d, _e, _n, cov = _native.gcodev(x1, x2, float(rate), _taus_arg(taus))
    return t, cov


def gradev(data, rate=1.0, data_type="phase", taus=None, ci=0.9, noisetype='wp'):
    """Gap-resistant overlapping Allan deviation (Sesia & Tavella 2008): NaN points are
    skipped. Returns ``(taus, devs, [ci_low, ci_high], ns)``.

    The interval is the chi-square interval at confidence ``ci`` on the "simple" EDF for
    ``noisetype`` ('wp' white PM, 'wf' white FM, 'fp' α = −2 as allantools maps it; other
    values: N − 1 degrees of freedom). allantools 2024.6 passes EDF and confidence to its
    ``confidence_interval`` in swapped order and returns NaN bounds; gyrocal returns the
    interval the documentation describes."""
    if data_type == "freq":
        print("Warning : phase data is preferred as input to gradev()")
    _check_rate(rate)
    phase = input_to_phase(data, rate, data_type)
    alpha = {"wp": 2, "wf": 0, "fp": -2}.get(noisetype)
    t, d, lo, hi, n = _native.gradev(phase, float(rate), _taus_arg(taus), float(ci), alpha)
    return t, d, [lo, hi], n


def psd2allan(S_y, f=1.0, kind='adev', base=2):
    """ADEV (kind 'a…') or MDEV ('m…') from a one-sided PSD of fractional frequency
    (allantools 2024.6; Benkler et al. 2015). ``f``: the frequency vector or its step."""
    if not isinstance(S_y, np.ndarray):
        raise ValueError(np.ndarray)
    if isinstance(f, np.ndarray):
        df = float(f[1] - f[0])
    elif np.isscalar(f):
        df = float(f)
    else:
        raise ValueError(np.ndarray, float, int)
    return _native.psd2allan(_f64(S_y), df, str(kind), float(base))


# ---------------------------------------------------------------------------------------
# helpers


def tau_generator(data, rate, taus=None, v=False, even=False, maximum_m=-1):
    """allantools' τ pre-processing: ``(data, m, taus)`` with m = round(τ·rate) sorted,
    unique, 0 < m < len(data), m ≤ maximum_m, even m only with ``even``."""
    _check_rate(rate)
    data = np.asarray(data)
    mm = None if maximum_m == -1 else float(maximum_m)
    m, taus2 = _native.tau_generator(len(data), float(rate), _taus_arg(taus), bool(even), mm)
    if v:
        print("tau_generator: ", m)
    if len(m) == 0:
        print("Warning: sanity-check on tau failed!")
        print("   len(data)=", len(data), " rate=", rate, "taus= ", taus)
    return data, m, taus2


def tau_reduction(ms, rate, n_per_decade):
    """At most ``n_per_decade`` factors per decade of an "all" factor list: (ms, taus)."""
    return _native.tau_reduction([int(m) for m in ms], float(rate), float(n_per_decade))


def remove_small_ns(taus, devs, deverrs, ns):
    """Drops the points with n ≤ 1 (allantools' helper; selection only)."""
    ns = np.asarray(ns)
    keep = ns > 1
    o_taus = np.asarray(taus)[keep]
    o_devs = np.asarray(devs)[keep]
    if isinstance(deverrs, list):
        assert len(deverrs) < 3
        o_deverrs = [np.asarray(deverrs[0])[keep], np.asarray(deverrs[1])[keep]]
    else:
        o_deverrs = np.asarray(deverrs)[keep]
    if len(o_devs) == 0:
        print("remove_small_ns() nothing remains!?")
        raise UserWarning
    return o_taus, o_devs, o_deverrs, ns[keep]


def trim_data(x):
    """Drops leading and trailing NaNs (selection only)."""
    x = np.asarray(x)
    ok = np.flatnonzero(~np.isnan(x))
    if len(ok) == 0:
        raise IndexError("trim_data: every value is NaN")
    return x[ok[0]:ok[-1] + 1]


def three_cornered_hat_phase(phasedata_ab, phasedata_bc, phasedata_ca, rate, taus,
                             function):
    """Three-cornered hat: clock A's deviation from the three pairwise phase records."""
    (tau_ab, dev_ab, err_ab, ns_ab) = function(phasedata_ab, data_type='phase',
                                               rate=rate, taus=taus)
    (tau_bc, dev_bc, err_bc, ns_bc) = function(phasedata_bc, data_type='phase',
                                               rate=rate, taus=taus)
    (tau_ca, dev_ca, err_ca, ns_ca) = function(phasedata_ca, data_type='phase',
                                               rate=rate, taus=taus)
    dev_a = _native.three_cornered_hat(list(dev_ab), list(dev_bc), list(dev_ca))
    err_a = list(_native.deviation_errors(dev_a, _f64(ns_ab)))
    return tau_ab, dev_a, err_a, ns_ab


# ---------------------------------------------------------------------------------------
# conversions


def frequency2phase(freqdata, rate):
    """Fractional frequency to phase: ``[0, cumsum(y − mean y)/rate]`` (NaN ends trimmed)."""
    return _native.frequency_to_phase(_f64(trim_data(_f64(freqdata))), float(rate))


def phase2frequency(phase, rate):
    """Phase to fractional frequency: ``rate·diff(x)``."""
    return _native.phase_to_frequency(_f64(phase), float(rate))


def phase2radians(phasedata, v0):
    """Phase in seconds to radians at nominal frequency ``v0`` (Hz): ``2π·v0·x``."""
    return _native.phase_to_radians(_f64(phasedata), float(v0))


def frequency2fractional(frequency, mean_frequency=-1):
    """Frequency in Hz to fractional frequency ``(f − μ)/μ`` (μ: the mean by default)."""
    mu = None if mean_frequency == -1 else float(mean_frequency)
    return list(_native.fractional(_f64(frequency), mu))


def _native_bounds(devs, errs):
    """``dev ∓ err/2`` (the bounds allantools' ``Dataset.write_results`` prints)."""
    return _native.half_error_bounds(_f64(devs), _f64(errs))


def _native_factors(taus):
    """Averaging factors ``τ/τ_first`` of a τ list."""
    return _native.factors_of(_f64(taus))
