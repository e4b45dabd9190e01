"""Runs allantools 2024.6's own test suite against gyrocal: ``import allantools`` (and its
submodules) resolve to ``gyrocal.allantools``. Copied beside the suite's ``tests/`` by
``scripts/python.sh``; nothing of allantools' code is imported. No test is skipped here
(the one skip in the run is allantools' own, in ``ocxo/test_ocxo.py``)."""
import sys

import gyrocal.allantools as shim

for name in ["allantools", "allantools.allantools", "allantools.ci", "allantools.dataset",
             "allantools.mask", "allantools.noise", "allantools.realtime", "allantools.plot",
             "allantools.noise_kasdin"]:
    sub = name.split(".", 1)[1] if "." in name else None
    sys.modules[name] = getattr(shim, sub) if sub else shim
assert sys.modules["allantools"].__name__ == "gyrocal.allantools"


def pytest_report_header(config):
    return f"allantools resolved to {sys.modules['allantools'].__file__}"
