"""Fleet-scale monitoring: batch OMA over many recordings, a results store and trends.

Modules: :mod:`.config` (the ``oma.yaml`` schema), :mod:`.manifest` (which recordings),
:mod:`.windows` (cutting and reading), :mod:`.runner` (local pool or Dask), :mod:`.store`
(SQLite/PostgreSQL catalogue and results), :mod:`.shapes` (Parquet shapes),
:mod:`.tracking` (mode tracks, trends, drift alarms), :mod:`.synthetic` (a fleet of
synthetic recordings with known drifting modes).
"""
