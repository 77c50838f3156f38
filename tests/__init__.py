"""The railmodal test suite (a package, so that ``tests._helpers`` imports by name and test
modules of the same name may live in ``unit/`` and ``integration/``)."""
