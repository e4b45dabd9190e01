"""ITU-T TDEV and MTIE masks (allantools 2024.6 ``mask``): τ in s, limits in s."""
from gyrocal import _native


def _at(name, tau):
    return _native.mask(name, [float(tau)])[0]


def prc_tdev(tau):
    """ITU-T G.811 PRC, TDEV."""
    return _at("prc_tdev", tau)


def prc_mtie(tau):
    """ITU-T G.811 PRC, MTIE."""
    return _at("prc_mtie", tau)


def eprtc_tdev(tau):
    """ITU-T G.8272.1 ePRTC, TDEV."""
    return _at("eprtc_tdev", tau)


def eprtc_mtie(tau):
    """ITU-T G.8272.1 ePRTC, MTIE."""
    return _at("eprtc_mtie", tau)


def prtcA_tdev(tau):
    """ITU-T G.8272 PRTC-A, TDEV."""
    return _at("prtcA_tdev", tau)


def prtcB_tdev(tau):
    """ITU-T G.8272 PRTC-B, TDEV."""
    return _at("prtcB_tdev", tau)


def prtcA_mtie(tau):
    """ITU-T G.8272 PRTC-A, MTIE."""
    return _at("prtcA_mtie", tau)


def prtcB_mtie(tau):
    """ITU-T G.8272 PRTC-B, MTIE."""
    return _at("prtcB_mtie", tau)
