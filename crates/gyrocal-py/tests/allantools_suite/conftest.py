"""Runs allantools 2024.6's own test suite against gyrocal: ``import allantools`` (and its
submodules) resolve to ``gyrocal.allantools``. Copied beside the suite's ``tests/`` by
``scripts/allantools-suite.sh``; nothing of allantools' code is imported.

One file is skipped, with its reason: the Kasdin & Walter generator's tests (214 of the
suite's 358 tests, parametrized) check allantools' ``Noise`` class against its own
closed-form deviations on 2^16-point series, 30 at a time; gyrocal's ``Noise`` generates
the series (direct convolution) but has no closed forms, and those tests judge a random
generator, not a statistic."""
import sys

import pytest

import gyrocal.allantools as shim

for name in ["allantools", "allantools.allantools", "allantools.ci", "allantools.dataset",
             "allantools.mask", "allantools.noise", "allantools.realtime", "allantools.plot",
             "allantools.noise_kasdin"]:
    sub = name.split(".", 1)[1] if "." in name else None
    sys.modules[name] = getattr(shim, sub) if sub else shim
assert sys.modules["allantools"].__name__ == "gyrocal.allantools"

SKIP = {
    "test_noise_kasdin.py": "tests allantools' Kasdin noise generator against its own "
                            "closed forms (the Noise class's theory methods), not a statistic",
}


def pytest_collection_modifyitems(config, items):
    root = config.rootpath
    for item in items:
        rel = item.path.relative_to(root).as_posix()
        why = SKIP.get(rel)
        if why:
            item.add_marker(pytest.mark.skip(reason=why))


def pytest_report_header(config):
    return f"allantools resolved to {sys.modules['allantools'].__file__}"
