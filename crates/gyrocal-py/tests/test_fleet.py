"""gyrocal.fleet: many logs on the local cores and on a Dask LocalCluster, the same table
as gyrocal fleet --logs, a planted outlier found, a bad log named."""
import json
import os
import subprocess

import numpy as np
import pytest

import gyrocal
from test_native import gyrocal_binary

RATE_HZ = 10.0
N_LOGS = 50
NOISY = "sn007"  # twice the others' white noise


def write_logs(d):
    rng = np.random.default_rng(5)
    paths = []
    n = 6000
    t = np.arange(n) / RATE_HZ
    for i in range(N_LOGS):
        name = f"sn{i:03d}"
        sigma = 0.02 * (2.0 if name == NOISY else 1.0)
        rates = sigma * rng.standard_normal((n, 3)) + np.cumsum(
            2e-5 * rng.standard_normal((n, 3)), axis=0)
        p = d / f"{name}.csv"
        with open(p, "w") as f:
            f.write("time_s,gx_dps,gy_dps,gz_dps\n")
            for k in range(n):
                f.write(f"{t[k]:.1f},{rates[k, 0]:.6f},{rates[k, 1]:.6f},{rates[k, 2]:.6f}\n")
        paths.append(p)
    bad = d / "broken.csv"
    bad.write_text("time_s,gx_dps,gy_dps,gz_dps\n0,1,1,1\n0.1,abc,1,1\n")
    return paths + [bad]


@pytest.fixture(scope="module")
def logs(tmp_path_factory):
    return write_logs(tmp_path_factory.mktemp("fleet"))


@pytest.fixture(scope="module")
def serial(logs):
    return gyrocal.fleet(logs)


def test_serial_flags_the_planted_unit_and_names_the_bad_log(serial):
    assert serial["format"] == "gyrocal-fleet"
    assert len(serial["units"]) == N_LOGS
    assert [f["unit"] for f in serial["failed"]] == ["broken"]
    assert "broken.csv:3" in serial["failed"][0]["error"]
    arw = {(o["unit"], o["axis"]) for o in serial["outliers"]
           if o["metric"] == "arw_deg_per_sqrt_h"}
    assert arw == {(NOISY, "x"), (NOISY, "y"), (NOISY, "z")}


def test_the_same_table_as_the_command_line(logs, serial, tmp_path):
    exe = gyrocal_binary()
    if exe is None:
        pytest.skip("no gyrocal binary (set GYROCAL_BIN or cargo build --release)")
    out = tmp_path / "out"
    r = subprocess.run([exe, "fleet", "--out", str(out), "--logs"] + [str(p) for p in logs],
                       capture_output=True, text=True)
    assert r.returncode == 1 and "unit 'broken'" in r.stderr
    cli = json.loads((out / "fleet.json").read_text())
    for k in ("units", "rows", "spread", "outliers", "outlier_rule"):
        assert cli[k] == serial[k], k


def test_a_dask_local_cluster_gives_the_serial_result(logs, serial):
    distributed = pytest.importorskip("dask.distributed")
    with distributed.LocalCluster(n_workers=2, threads_per_worker=1,
                                  dashboard_address=None) as cluster:
        with distributed.Client(cluster) as client:
            got = gyrocal.fleet(logs, client=client)
    assert got == serial
