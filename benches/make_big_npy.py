"""Writes a 1e9-sample int16 .npy (2 GB, white noise of 300 counts rms) in chunks, for the
streaming OADEV measurement in README.md:

    .venv/bin/python benches/make_big_npy.py /tmp/big.npy [N]
    /usr/bin/time -v target/release/gyrocal allan /tmp/big.npy --rate 1000 --json /tmp/big.json
"""
import sys

import numpy as np

path = sys.argv[1]
n = int(float(sys.argv[2])) if len(sys.argv) > 2 else 10**9
header = np.lib.format.header_data_from_array_1_0(np.zeros(1, dtype="<i2"))
header["shape"] = (n,)
rng = np.random.default_rng(3)
with open(path, "wb") as f:
    np.lib.format.write_array_header_1_0(f, header)
    chunk = 10**7
    for start in range(0, n, chunk):
        k = min(chunk, n - start)
        f.write((rng.standard_normal(k) * 300).astype("<i2").tobytes())
