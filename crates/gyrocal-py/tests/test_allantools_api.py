"""gyrocal.allantools against allantools 2024.6 itself, in the same interpreter: every
statistic on seeded data of five noise types (τ and n exact, deviations to 1e-9), the τ
generator, EDFs, intervals, noise identification, the realtime, GCODEV, GRADEV, PSD and
mask functions. Skipped where allantools is not installed."""
import numpy as np
import pytest

import gyrocal.allantools as g

at = pytest.importorskip("allantools")
atci = pytest.importorskip("allantools.ci")

RATE = 10.0
N = 512
rng = np.random.default_rng(20261215)


def flicker(n):
    w = rng.standard_normal(n)
    f = np.fft.rfftfreq(n)
    f[0] = f[1]
    return np.fft.irfft(np.fft.rfft(w) / np.sqrt(f), n)


DATASETS = {
    "white_pm": (rng.standard_normal(N) * 1e-3, "phase"),
    "flicker_pm": (flicker(N) * 1e-3, "phase"),
    "white_fm": (rng.standard_normal(N) * 5e-3 + 0.01, "freq"),
    "flicker_fm": (flicker(N) * 1e-3, "freq"),
    "rw_fm": (np.cumsum(rng.standard_normal(N)) * 1e-4, "freq"),
}
STATS = ["adev", "oadev", "mdev", "tdev", "pdev", "hdev", "ohdev", "totdev", "mtotdev",
         "ttotdev", "htotdev", "theo1", "mtie", "tierms"]


def same(ours, theirs, rel=1e-9):
    t1, d1, e1, n1 = ours
    t2, d2, e2, n2 = theirs
    np.testing.assert_allclose(t1, t2, rtol=1e-12)
    np.testing.assert_array_equal(np.asarray(n1, float), np.asarray(n2, float))
    np.testing.assert_allclose(d1, d2, rtol=rel, atol=0)
    np.testing.assert_allclose(e1, e2, rtol=rel, atol=0)


@pytest.mark.parametrize("stat", STATS)
@pytest.mark.parametrize("name", list(DATASETS))
@pytest.mark.parametrize("taus", ["octave", "decade", "all"])
def test_every_statistic_matches_allantools(stat, name, taus):
    data, dtype = DATASETS[name]
    if taus == "all" and stat in ("theo1", "mtotdev", "ttotdev", "htotdev"):
        data = data[:128]  # allantools' own O(N²) loops
    ours = getattr(g, stat)(data, rate=RATE, data_type=dtype, taus=taus)
    theirs = getattr(at, stat)(data, rate=RATE, data_type=dtype, taus=taus)
    same(ours, theirs)


def test_explicit_taus_round_and_deduplicate_as_allantools():
    data = DATASETS["white_fm"][0]
    taus = [0.05, 0.1, 0.25, 0.35, 0.36, 1.0, 1e9, -1.0]
    for stat in ("oadev", "theo1", "mtotdev", "htotdev"):
        same(getattr(g, stat)(data, rate=RATE, data_type="freq", taus=taus),
             getattr(at, stat)(data, rate=RATE, data_type="freq", taus=taus))


def test_tau_generator_and_reduction():
    d = np.zeros(1000)
    for kw in ["all", "octave", "decade", "log10", None, []]:
        for even in (False, True):
            _, m1, t1 = g.tau_generator(d, 3.0, taus=kw, even=even, maximum_m=300)
            _, m2, t2 = at.tau_generator(d, 3.0, taus=kw, even=even, maximum_m=300)
            np.testing.assert_array_equal(m1, m2)
            np.testing.assert_allclose(t1, t2, rtol=1e-15)
    ms = np.arange(1, 500)
    for n in (2, 5, 10, 50):
        np.testing.assert_array_equal(g.tau_reduction(ms, 2.0, n)[0],
                                      at.tau_reduction(ms, 2.0, n)[0])


def test_rate_zero_raises_as_allantools():
    with pytest.raises(RuntimeError):
        g.adev(np.zeros(10), rate=0.0)


def test_conversions():
    y = rng.standard_normal(100) + 5.0
    y[:3] = np.nan
    y[-2:] = np.nan
    np.testing.assert_allclose(g.frequency2phase(y, 4.0), at.frequency2phase(y, 4.0),
                               rtol=1e-12, atol=1e-14)
    x = rng.standard_normal(50)
    np.testing.assert_allclose(g.phase2frequency(x, 4.0), at.phase2frequency(x, 4.0),
                               rtol=1e-15)
    np.testing.assert_allclose(g.phase2radians(x, 10e6), at.phase2radians(x, 10e6),
                               rtol=1e-15)
    f = 10e6 + rng.standard_normal(50)
    np.testing.assert_allclose(g.frequency2fractional(f), at.frequency2fractional(f),
                               rtol=1e-9)
    np.testing.assert_allclose(g.frequency2fractional(f, 10e6),
                               at.frequency2fractional(f, 10e6), rtol=1e-9)


def test_edfs_and_intervals():
    for alpha in (2, 1, 0, -1, -2):
        for m in (1, 2, 7, 64):
            for N in (100, 1025):
                for d, ov, mod in ((2, False, False), (2, True, False), (2, True, True),
                                   (3, False, False), (3, True, False)):
                    if alpha + 2 * d <= 1 or m * d * 2 > N:
                        continue
                    ours = g.edf_greenhall(alpha, d, m, N, ov, mod)
                    theirs = atci.edf_greenhall(alpha, d, m, N, ov, mod)
                    assert ours == pytest.approx(theirs, rel=1e-9), (alpha, d, m, N, ov, mod)
                # a non-positive EDF is no EDF: gyrocal says NaN where allantools returns it
                for fn in ("edf_totdev", "edf_mtotdev", "edf_simple"):
                    theirs = getattr(atci, fn)(N, m, alpha)
                    theirs = theirs if theirs > 0 else np.nan
                    assert getattr(g, fn)(N, m, alpha) == pytest.approx(
                        theirs, rel=1e-12, nan_ok=True), (fn, N, m, alpha)
    for edf in (1.5, 4.0, 37.2, 1e4):
        for ci in (0.683, 0.9, 0.95, atci.ONE_SIGMA_CI):
            lo1, hi1 = g.confidence_interval(2.0, edf, ci)
            lo2, hi2 = atci.confidence_interval(2.0, edf, ci)
            assert lo1 == pytest.approx(lo2, rel=1e-9)
            assert hi1 == pytest.approx(hi2, rel=1e-9)


@pytest.mark.parametrize("name", list(DATASETS))
def test_noise_identification_and_noise_id_intervals(name):
    data, dtype = DATASETS[name]
    phase = data if dtype == "phase" else at.frequency2phase(data, RATE)
    for af in (1, 2, 4, 8, 16):
        for dmax in (2, 3):
            ours = g.autocorr_noise_id(phase, af, data_type="phase", dmax=dmax)
            theirs = atci.autocorr_noise_id(phase, af, data_type="phase", dmax=dmax)
            assert ours[0] == theirs[0] and ours[2] == theirs[2]
            assert ours[1] == pytest.approx(theirs[1], rel=1e-8, abs=1e-10)
            assert ours[3] == pytest.approx(theirs[3], rel=1e-8, abs=1e-10)
        if dtype == "freq":
            ours = g.autocorr_noise_id(data, af, data_type="freq")
            theirs = atci.autocorr_noise_id(data, af, data_type="freq")
            assert ours[0] == theirs[0]
            assert ours[1] == pytest.approx(theirs[1], rel=1e-8, abs=1e-10)
        for dev_type in ("adev", "oadev", "mdev", "tdev", "hdev", "ohdev"):
            try:
                lo2, hi2 = atci.confidence_interval_noiseID(phase, 1e-3, af, dev_type=dev_type)
            except (NotImplementedError, AssertionError):
                # no EDF there: allantools raises one or the other, depending on the case
                with pytest.raises((NotImplementedError, AssertionError)):
                    g.confidence_interval_noiseID(phase, 1e-3, af, dev_type=dev_type)
                continue
            lo1, hi1 = g.confidence_interval_noiseID(phase, 1e-3, af, dev_type=dev_type)
            assert lo1 == pytest.approx(lo2, rel=1e-9)
            assert hi1 == pytest.approx(hi2, rel=1e-9)
    with pytest.raises(NotImplementedError):
        g.autocorr_noise_id(phase[:20], 1)


def test_realtime_matches_allantools():
    x = np.cumsum(rng.standard_normal(300))
    for kind in ("oadev_realtime", "ohdev_realtime", "tdev_realtime"):
        for kwargs in ({"afs": [1, 3, 10], "tau0": 0.5}, {"tau0": 2.0, "auto_afs": True}):
            ours = getattr(g.realtime, kind)(**kwargs)
            theirs = getattr(at.realtime, kind)(**kwargs)
            for v in x:
                ours.add_phase(v)
                theirs.add_phase(v)
            np.testing.assert_array_equal(ours.taus(), theirs.taus())
            np.testing.assert_allclose(ours.devs(), theirs.devs(), rtol=1e-9)
        ours = getattr(g.realtime, kind)(afs=[1, 2])
        theirs = getattr(at.realtime, kind)(afs=[1, 2])
        for v in np.diff(x)[:50]:
            ours.add_frequency(v)
            theirs.add_frequency(v)
        np.testing.assert_allclose(ours.dev, theirs.dev, rtol=1e-9)
    t1 = g.realtime.tdev_realtime(afs=[1, 4])
    t2 = at.realtime.tdev_realtime(afs=[1, 4])
    for v in x:
        t1.add_phase(v)
        t2.add_phase(v)
    np.testing.assert_allclose(t1.mdev(), t2.mdev(), rtol=1e-9)


def test_gcodev_gradev_mtie_fast_three_cornered_hat():
    a, b, c = (np.cumsum(rng.standard_normal(400)) * 1e-9 for _ in range(3))
    same(g.gcodev(a - c, b - c, rate=2.0), at.gcodev(a - c, b - c, rate=2.0))
    x = np.cumsum(rng.standard_normal(500))
    xg = x.copy()
    xg[100:140] = np.nan
    for data in (x, xg):
        t1, d1, (lo, hi), n1 = g.gradev(data, rate=1.0, taus="octave")
        t2, d2, _e2, n2 = at.gradev(data, rate=1.0, taus="octave")
        np.testing.assert_allclose(t1, t2)
        np.testing.assert_allclose(d1, d2, rtol=1e-9)
        np.testing.assert_array_equal(n1, n2)
        assert np.all(lo < d1) and np.all(hi > d1)
    same(g.mtie_phase_fast(x[:300]), at.mtie_phase_fast(x[:300]))
    ours = g.three_cornered_hat_phase(a - b, b - c, c - a, 1.0, "octave", g.oadev)
    theirs = at.three_cornered_hat_phase(a - b, b - c, c - a, 1.0, "octave", at.oadev)
    np.testing.assert_allclose(ours[1], theirs[1], rtol=1e-9)
    np.testing.assert_allclose(ours[2], theirs[2], rtol=1e-9)


def test_psd2allan_and_masks():
    f = np.arange(2001.0)
    for s in (1e-24 * np.ones(f.size), 1e-24 * f**2, 1e-20 / np.maximum(f, 1.0)):
        for kind in ("adev", "mdev"):
            for base in (2, 10, 1):
                t1, d1 = g.psd2allan(s, f, kind=kind, base=base)
                t2, d2 = at.psd2allan(s, f, kind=kind, base=base)
                np.testing.assert_allclose(t1, t2, rtol=1e-12)
                np.testing.assert_allclose(d1, d2, rtol=1e-6)
    for name in ("prc_tdev", "prc_mtie", "eprtc_tdev", "eprtc_mtie", "prtcA_tdev",
                 "prtcB_tdev", "prtcA_mtie", "prtcB_mtie"):
        for tau in (0.5, 1, 50, 54.5, 100, 273, 400, 500, 999, 1000, 3e4, 3e5, 4e5, 1e6):
            assert getattr(g.mask, name)(tau) == pytest.approx(
                getattr(at.mask, name)(tau), rel=1e-12), (name, tau)


def test_dataset_and_remove_small_ns():
    data = DATASETS["white_pm"][0]
    ds = g.Dataset(data=data, rate=RATE)
    r = ds.compute("oadev")
    same((r["taus"], r["stat"], r["stat_err"], r["stat_n"]), at.oadev(data, rate=RATE))
    with pytest.raises(RuntimeError):
        ds.compute("calc_mtotdev_phase")
    with pytest.raises(AttributeError):
        ds.compute("nosuch")


def test_kasdin_noise_closed_forms_and_series():
    for b in (0, -1, -2, -3, -4):
        ours, theirs = g.Noise(nr=1024, qd=2e-10, b=b), at.Noise(nr=1024, qd=2e-10, b=b)
        for tau in (1.0, 3.0, 20.0):
            assert ours.adev(0.5, tau) == pytest.approx(theirs.adev(0.5, tau), rel=1e-12)
            assert ours.mdev(0.5, tau) == pytest.approx(theirs.mdev(0.5, tau), rel=1e-12)
            assert ours.pdev_from_qd(0.5, tau) == pytest.approx(
                theirs.pdev_from_qd(0.5, tau), rel=1e-12)
        ours.generateNoise()
        assert len(ours.time_series) == 1024
    # b = -2 is a random walk of the white noise: its steps have variance qd
    n = g.Noise(nr=2**14, qd=4.0, b=-2)
    n.generateNoise()
    assert np.var(np.diff(n.time_series)) == pytest.approx(4.0, rel=0.05)
