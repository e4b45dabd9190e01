"""Deviations updated sample by sample (allantools 2024.6 ``realtime``; Dobrogowski &
Kasznia 2007), kept by gyrocal-stats."""
from gyrocal import _native


class dev_realtime(object):
    """Common part of the running deviations: ``add_phase``, ``add_frequency``,
    ``taus()``, ``devs()``, and the attributes ``x``, ``afs``, ``dev``, ``tau0``."""

    _kind = None

    def __init__(self, afs=[1], tau0=1.0, auto_afs=False, pts_per_decade=4):
        self.tau0 = tau0
        self.auto_afs = auto_afs
        self._rt = _native.Realtime(self._kind, [int(a) for a in afs], float(tau0),
                                    int(pts_per_decade) if auto_afs else None)

    def add_phase(self, xnew):
        self._rt.add_phase(float(xnew))

    def add_frequency(self, f):
        self._rt.add_frequency(float(f))

    @property
    def x(self):
        return list(self._rt.phase())

    @property
    def afs(self):
        return self._rt.factors().astype(int)

    @property
    def dev(self):
        return self._rt.devs()

    def taus(self):
        return _native.scale(self._rt.factors(), float(self.tau0))

    def devs(self):
        return self._rt.devs()


class oadev_realtime(dev_realtime):
    """Overlapping Allan deviation, updated per sample (Dobrogowski 2007 eq. 9)."""
    _kind = "oadev"


class ohdev_realtime(dev_realtime):
    """Overlapping Hadamard deviation, updated per sample."""
    _kind = "ohdev"


class tdev_realtime(dev_realtime):
    """Time deviation, updated per sample (Dobrogowski 2007 eq. 12)."""
    _kind = "tdev"

    def mdev(self):
        """The modified Allan deviation at the same factors, √3·TDEV/τ."""
        return _native.tdev_to_mdev(self._rt.devs(), self._rt.factors(), float(self.tau0))
