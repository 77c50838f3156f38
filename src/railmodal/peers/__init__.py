"""Drivers of peer tools used to cross-check railmodal (not part of the numerical core).

These modules run external programs (subprocesses, scratch folders) and are imported only
by cross-check tests and benchmarks: :mod:`~railmodal.peers.calculix` writes a CalculiX
frequency deck for a railmodal mesh, runs ``ccx`` and reads its eigenfrequencies.
"""
