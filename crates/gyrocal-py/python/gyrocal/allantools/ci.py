"""allantools 2024.6's confidence intervals, EDF and noise identification (its ``ci``
module), computed by gyrocal-stats."""
import numpy as np

from gyrocal import _native
from .allantools import _f64

ONE_SIGMA_CI = 0.68268949213708585  # erf(1/sqrt(2))


def confidence_interval(dev, edf, ci=ONE_SIGMA_CI):
    """Chi-square interval ``(dev_min, dev_max)`` on a deviation with ``edf`` degrees of
    freedom at confidence ``ci`` (NIST SP 1065 eq. 45)."""
    return _native.confidence_interval(float(dev), float(edf), float(ci))


def autocorr_noise_id(x, af, data_type="phase", dmin=0, dmax=2):
    """Lag-1 autocorrelation noise identification (Riley & Greenhall 2004):
    ``(alpha_int, alpha, d, rho)``. Raises NotImplementedError below 30 points, as
    allantools."""
    if data_type not in ("phase", "freq"):
        raise ValueError("unknown data_type: " + str(data_type))
    r = _native.autocorr_noise_id(_f64(x), int(af), data_type == "phase", int(dmin), int(dmax))
    if r is None:
        print("autocorr_noise_id() Don't know how to do noise-ID for time-series length < 30")
        raise NotImplementedError
    return r


def b1_noise_id(x, af, rate):
    """B1 bias-ratio noise identification with R(n) for the phase noises (Howe et al. 2000;
    SP 1065 §5.6) on phase data: the integer α, or None with fewer than 4 averages."""
    return _native.b1_noise_id(_f64(x), int(af), float(rate))


def b1_theory(N, mu):
    """Barnes' expected B1 ratio for N averages and Allan-variance τ exponent mu."""
    return _native.b1_theory(float(N), int(mu))


_DEV_EDF = {
    "adev": (2, False, False),
    "oadev": (2, True, False),
    "mdev": (2, True, True),
    "tdev": (2, True, True),
    "hdev": (3, False, False),
    "ohdev": (3, True, False),
}


def confidence_interval_noiseID(x, dev, af, dev_type="adev", data_type="phase",
                                ci=ONE_SIGMA_CI):
    """Interval on ``dev`` at averaging factor ``af``: the noise identified by lag-1 ACF,
    the Greenhall EDF of ``dev_type`` (adev, oadev, mdev, tdev, hdev, ohdev), the
    chi-square bounds."""
    if dev_type not in _DEV_EDF:
        raise NotImplementedError
    d, overlapping, modified = _DEV_EDF[dev_type]
    alpha_int = autocorr_noise_id(x, int(af), data_type=data_type, dmin=0, dmax=d)[0]
    edf = edf_greenhall(alpha=alpha_int, d=d, m=af, N=len(x), overlapping=overlapping,
                        modified=modified)
    return confidence_interval(dev, edf, ci)


def edf_greenhall(alpha, d, m, N, overlapping=False, modified=False, verbose=False):
    """Greenhall & Riley's EDF of a d-th difference variance (Greenhall 2004); NaN where
    undefined (α + 2d ≤ 1)."""
    edf = _native.edf_greenhall(int(alpha), int(d), int(m), int(N), bool(overlapping),
                                bool(modified))
    if np.isnan(edf):
        # allantools' exceptions where the algorithm has no answer
        assert alpha + 2 * d > 1.0
        raise NotImplementedError
    return edf


def edf_totdev(N, m, alpha):
    """TOTDEV EDF: NIST SP 1065 Table 7 for α = 0, −1, −2, else the simple EDF."""
    return _native.edf_totdev(int(N), int(m), int(alpha))


def edf_mtotdev(N, m, alpha):
    """MTOTDEV EDF, NIST SP 1065 Table 8 (α = 2 … −2)."""
    assert alpha in [2, 1, 0, -1, -2]
    return _native.edf_mtotdev(int(N), int(m), int(alpha))


def edf_simple(N, m, alpha):
    """Stable32's simple EDF approximations; N − 1 for an unknown noise type."""
    a = int(alpha) if alpha in (2, 1, 0, -1, -2) else None
    if a is None:
        print("Noise type not recognized. Defaulting to N - 1 degrees of freedom.")
    return _native.edf_simple(int(N), int(m), a)
