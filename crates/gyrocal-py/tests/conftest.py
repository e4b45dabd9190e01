"""The package's tests run against the installed wheel (scripts/python.sh) or a
``maturin develop`` build; the allantools suite's shim in ``allantools_suite/`` is not a
test directory of its own."""
collect_ignore = ["allantools_suite"]
