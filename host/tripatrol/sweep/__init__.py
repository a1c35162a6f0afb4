"""Sweeps: a grid of seeded patrol runs farmed out to workers (`tripatrol sweep`).

- spec.py: a TOML SPEC (axes and their values) -> the validated grid of cells;
- cell.py: ``run_cell(params)``, one deterministic seeded run (kernel or emulator)
  -> its metrics;
- engine.py: the one way tripatrol farms out work (in this process, on a dask
  LocalCluster, or on a dask scheduler at tcp://HOST:PORT), used by
  `tripatrol sweep` and `tripatrol experiment paper`;
- results.py: the RESULTS table (.parquet or .csv): its columns, ``read``, and
  the writer that keeps every finished cell through a kill (resume);
- plot.py: the `tripatrol sweep plot` figure.

docs/SWEEPS.md describes the spec, the columns and the schedulers.
"""
