"""allantools 2024.6 as an oracle for gyrocal-stats.

Generates seeded data sets of each power-law noise type, runs every allantools statistic
on them (octave taus) and the allantools noise-ID confidence intervals, and prints one
JSON document to the path given as its argument (allantools prints warnings on stdout). The Rust test `allantools_oracle.rs` compares gyrocal with it.
"""
import json
import sys

import numpy as np
import allantools as at
from allantools import ci as atci

N = 512
RATE = 10.0
rng = np.random.default_rng(20261214)


def flicker(n):
    # 1/f noise by FFT shaping of white noise
    w = rng.standard_normal(n)
    f = np.fft.rfftfreq(n)
    f[0] = f[1]
    return np.fft.irfft(np.fft.rfft(w) / np.sqrt(f), n)


datasets = {
    # name: (data, data_type)
    "white_pm": (rng.standard_normal(N) * 1e-3, "phase"),
    "flicker_pm": (flicker(N) * 1e-3, "phase"),
    "white_fm": (rng.standard_normal(N) * 5e-3 + 0.01, "freq"),
    "flicker_fm": (flicker(N) * 1e-3, "freq"),
    "rw_fm": (np.cumsum(rng.standard_normal(N)) * 1e-4, "freq"),
}

STATS = ["adev", "oadev", "mdev", "tdev", "pdev", "hdev", "ohdev", "totdev", "mtotdev",
         "ttotdev", "htotdev", "theo1", "mtie", "tierms"]
CI_STATS = {"adev", "oadev", "mdev", "tdev", "hdev", "ohdev"}

out = {"rate_hz": RATE, "datasets": {}}
for name, (data, dtype) in datasets.items():
    entry = {"data_type": dtype, "data": data.tolist(), "stats": {}}
    phase = data if dtype == "phase" else at.frequency2phase(data, RATE)
    for st in STATS:
        fn = getattr(at, st)
        taus, devs, errs, ns = fn(data, rate=RATE, data_type=dtype, taus="octave")
        res = {"tau_s": list(map(float, taus)), "dev": list(map(float, devs)),
               "n": [int(v) for v in ns]}
        if st in CI_STATS:
            lo, hi, alpha = [], [], []
            for tau, dev in zip(taus, devs):
                af = int(round(tau * RATE))
                try:
                    a = atci.autocorr_noise_id(phase, af, data_type="phase",
                                                dmax=3 if st in ("hdev", "ohdev") else 2)[0]
                    l, h = atci.confidence_interval_noiseID(phase, dev, af, dev_type=st,
                                                            data_type="phase")
                    lo.append(float(l)); hi.append(float(h)); alpha.append(int(a))
                except (NotImplementedError, AssertionError, ValueError):
                    lo.append(None); hi.append(None); alpha.append(None)
            res.update({"ci_low": lo, "ci_high": hi, "alpha": alpha})
        entry["stats"][st] = res
    out["datasets"][name] = entry
with open(sys.argv[1], "w") as fh:
    json.dump(out, fh)
