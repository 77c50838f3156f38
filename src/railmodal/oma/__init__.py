"""Operational modal analysis: PolyMAX, SSI-cov, FDD/EFDD, stabilization and selection.

Entry point: :func:`railmodal.oma.analysis.operational_modal_analysis`. Modules:
``polymax`` (pLSCF poles for all orders), ``ssi`` (covariance-driven SSI), ``fdd`` (FDD and
EFDD), ``poles`` (the common pole container), ``stabilization`` (diagram), ``selection``
(clustering, harmonics, manual picking), ``shapes`` (LSFD, MPC/MPD/complexity),
``compare`` (pairing across conditions), ``synthetic`` (exact discrete-time test data).
"""
