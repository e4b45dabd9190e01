"""A drop-in for allantools 2024.6 (``import gyrocal.allantools as allantools``): its
function names, signatures and return tuples, computed by gyrocal's Rust code."""
__all__ = [
    '__version__', 'adev', 'oadev', 'mdev', 'pdev', 'hdev', 'ohdev', 'calc_hdev_phase',
    'tdev', 'totdev', 'mtotdev', 'calc_mtotdev_phase', 'ttotdev', 'htotdev',
    'calc_htotdev_freq', 'theo1', 'mtie', 'mtie_phase_fast', 'tierms', 'frequency2phase',
    'phase2frequency', 'phase2radians', 'frequency2fractional', 'three_cornered_hat_phase',
    'noise', 'gradev', 'gcodev', 'trim_data', 'edf_simple', 'edf_greenhall', 'edf_totdev',
    'edf_mtotdev', 'confidence_interval', 'confidence_interval_noiseID',
    'autocorr_noise_id', 'Dataset', 'Noise', 'Plot', 'psd2allan', 'tau_generator',
    'tau_reduction',
]

from .allantools import (  # noqa: F401
    __version__, adev, oadev, mdev, pdev, hdev, ohdev, calc_hdev_phase, tdev, totdev,
    mtotdev, calc_mtotdev_phase, ttotdev, htotdev, calc_htotdev_freq, theo1, mtie,
    mtie_phase_fast, tierms, frequency2phase, phase2frequency, phase2radians,
    frequency2fractional, three_cornered_hat_phase, gradev, gcodev, gcodev_covariance,
    trim_data, psd2allan, tau_generator, tau_reduction, remove_small_ns, input_to_phase,
    _native_bounds, _native_factors,
)
from .ci import (  # noqa: F401
    edf_simple, edf_greenhall, edf_totdev, edf_mtotdev, confidence_interval,
    autocorr_noise_id, confidence_interval_noiseID, b1_noise_id, b1_theory,
)
from . import noise  # noqa: F401
from .dataset import Dataset  # noqa: F401
from .plot import Plot  # noqa: F401
from .noise_kasdin import Noise  # noqa: F401
from .realtime import oadev_realtime, ohdev_realtime, tdev_realtime  # noqa: F401
from . import realtime  # noqa: F401
from . import mask  # noqa: F401
from . import allantools  # noqa: F401
from . import ci  # noqa: F401
